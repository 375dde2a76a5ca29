#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs what is missing, builds, and runs the reference scenario (the paper's Table II) end to end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
rm -rf out/paper
./build/apps/irtrack run data/scenarios/paper.yaml --out out/paper
