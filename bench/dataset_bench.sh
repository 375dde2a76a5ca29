#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Dataset writing speed (issue 24): `irtrack render data/scenarios/paper.yaml
# --frames 1000:1200` (200 frames per camera, 400 in all, midcourse) in each
# format and compression, all cores; prints frames/s and MB per frame.
# frames/s counts the whole command (flight simulation and start-up, ~0.25 s,
# included); "net" leaves out the time of the same command for one frame.
# usage: bench/dataset_bench.sh [BUILD_DIR] [FIRST:LAST]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
frames=${2:-1000:1200}
irtrack=$build/apps/irtrack
scenario=data/scenarios/paper.yaml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
first=${frames%:*}
last=${frames#*:}
count=$(( 2 * (last - first) ))

seconds() {  # wall seconds of a command
  local start end
  start=$(date +%s.%N)
  "$@" > /dev/null
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" 'BEGIN { print b - a }'
}

base=$(seconds "$irtrack" render "$scenario" --out "$tmp/one" --frames "$first:$((first + 1))" --format fits --quiet)
rm -rf "$tmp/one"
printf "%-26s %9s %9s %10s %8s\n" "format" "wall_s" "frames/s" "net fr/s" "MB/frame"
run() {
  local name=$1
  shift
  local s bytes
  s=$(seconds "$irtrack" render "$scenario" --out "$tmp/ds" --frames "$frames" --quiet "$@")
  bytes=$(du -sb --exclude=truth "$tmp/ds"/sat1 "$tmp/ds"/sat2 | awk '{b += $1} END {print b}')
  awk -v n="$name" -v s="$s" -v c="$count" -v b="$base" -v bytes="$bytes" \
    'BEGIN { printf "%-26s %9.2f %9.0f %10.0f %8.3f\n", n, s, c / s, c / (s - b), bytes / c / 1e6 }'
  rm -rf "$tmp/ds"
}
run "png (level 1, default)" --format png
run "png level 0" --format png --png-compression 0
run "png level 2" --format png --png-compression 2
run "fits" --format fits
run "fits rice" --format fits --fits-compression rice
run "hdf5" --format hdf5
if [ "${DATASET_BENCH_SLOW:-0}" = 1 ]; then
  run "png level 6" --format png --png-compression 6
  run "fits gzip" --format fits --fits-compression gzip
fi
echo "start-up and flight for one frame: ${base} s; $(nproc) cores; $(date -u +%F)"
