#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The whole image-to-impact pipeline (issue 5: under 60 s on 2 cores for the
# reference scenario, memory flat, the estimate under 1 s): `irtrack run` on
# data/scenarios/paper.yaml and on the same world at 2 Hz
# (data/scenarios/smoke.yaml, a fifth of the frames), printing for each the
# frames, the wall time, the estimate time of each method (from report.yaml)
# and the peak resident memory (VmHWM of /proc, sampled every 0.1 s). Memory
# is flat when the peak does not grow with the number of frames: frames are
# streamed from the renderer to the detector and only detections are kept.
# Run it on an idle machine.
#
#   bench/run_bench.sh [BUILD_DIR]   (default: build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
irtrack=$build/apps/irtrack
[ -x "$irtrack" ] || { echo "run_bench: no $irtrack (build first)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf '%-28s %8s %8s %14s %14s %10s\n' scenario frames wall_s est_subpixel_s est_paper_s peak_rss_mb
for scenario in data/scenarios/paper.yaml data/scenarios/smoke.yaml; do
  name=$(basename "$scenario" .yaml)
  start=$(date +%s.%N)
  "$irtrack" run "$scenario" --out "$tmp/$name" --quiet > "$tmp/$name.log" 2>&1 &
  pid=$!
  peak_kb=0
  while kill -0 "$pid" 2> /dev/null; do
    kb=$(awk '/^VmHWM:/ {print $2}' "/proc/$pid/status" 2> /dev/null || true)
    [ -n "$kb" ] && [ "$kb" -gt "$peak_kb" ] && peak_kb=$kb
    sleep 0.1
  done
  status=0
  wait "$pid" || status=$?
  end=$(date +%s.%N)
  if [ "$status" -ne 0 ]; then
    echo "run_bench: irtrack run $scenario exited $status:" >&2
    tail -n 20 "$tmp/$name.log" >&2
    exit 1
  fi
  frames=$(sed -n 's/.*render+detect [0-9.]* s wall for \([0-9]*\) frames.*/\1/p' "$tmp/$name.log")
  est_sub=$(awk '/^estimate_time_s:/ {print $2}' "$tmp/$name/report.yaml")
  est_pap=$(awk '/^estimate_time_s:/ {print $2}' "$tmp/$name/report_paper.yaml")
  awk -v n="$name" -v f="$frames" -v s="$start" -v e="$end" -v a="$est_sub" -v b="$est_pap" -v k="$peak_kb" \
    'BEGIN { printf "%-28s %8s %8.1f %14.3f %14.3f %10.0f\n", n, f, e - s, a, b, k / 1024 }'
done
