#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Campaign throughput: runs per hour of `irtrack campaign` with 1 and 2
# workers (--threads; each run single-threaded) and, when mpirun is there,
# with 2 MPI ranks of 1 worker each, and the speed-up from 1 to 2 (issue 6
# asks for >= 1.8x). A run is one seed through the whole pipeline with both
# methods. Run it on an idle machine.
#
#   bench/campaign_bench.sh [BUILD_DIR] [SCENARIO] [RUNS]
#   (defaults: build, tests/data/campaign/short.yaml, 8: with 4 runs,
#   2 per worker, one slow run skews the speed-up; 1.60x with 4, 2.06x with 8)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
scenario=${2:-tests/data/campaign/short.yaml}
runs=${3:-8}
irtrack=$build/apps/irtrack
[ -x "$irtrack" ] || { echo "campaign_bench: no $irtrack (build first)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Prints the wall seconds of a campaign of $runs runs.
campaign_seconds() {
  local name=$1; shift
  local start end
  start=$(date +%s%N)
  "$@" "$irtrack" campaign "$scenario" --runs "$runs" --out "$tmp/$name" --quiet "${extra[@]}" >/dev/null
  end=$(date +%s%N)
  awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", (b - a) / 1e9 }'
}
per_hour() { awk -v n="$runs" -v s="$1" 'BEGIN { printf "%.0f", 3600 * n / s }'; }

echo "campaign_bench: $scenario, $runs runs (2 methods each), $(nproc) cores"
extra=(--threads 1); t1=$(campaign_seconds w1)
echo "  1 worker : $t1 s, $(per_hour "$t1") runs/hour"
extra=(--threads 2); t2=$(campaign_seconds w2)
echo "  2 workers: $t2 s, $(per_hour "$t2") runs/hour"
awk -v a="$t1" -v b="$t2" 'BEGIN { printf "  speed-up 1 -> 2 workers: %.2fx (goal >= 1.8x)\n", a / b }'
if command -v mpirun >/dev/null 2>&1; then
  extra=(--threads 1)
  tm=$(campaign_seconds mpi mpirun --allow-run-as-root --oversubscribe -np 2)
  echo "  mpirun -np 2 (1 worker each): $tm s, $(per_hour "$tm") runs/hour"
  awk -v a="$t1" -v b="$tm" 'BEGIN { printf "  speed-up 1 worker -> 2 ranks: %.2fx\n", a / b }'
  cmp -s "$tmp/w1/runs.csv" "$tmp/mpi/runs.csv" && echo "  runs.csv: identical for 1 worker, 2 workers and 2 ranks" ||
    echo "  runs.csv: MPI DIFFERS from 1 worker" >&2
fi
cmp -s "$tmp/w1/runs.csv" "$tmp/w2/runs.csv" || echo "  runs.csv: 2 workers DIFFER from 1" >&2
