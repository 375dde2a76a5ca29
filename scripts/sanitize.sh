#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The unit and cli labels under AddressSanitizer + UndefinedBehaviorSanitizer
# (./build-asan; -O1 keeps the build of the Ceres-heavy estimator short).
# Run by .ci/run after scripts/test.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
start=$(date +%s)
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -DNDEBUG" \
  -DIRTRACK_SANITIZE=ON -DIRTRACK_BUILD_BENCH=OFF
cmake --build build-asan -j2
# Any UBSan report is a failure; ASan's leak check stays on (third-party
# caches suppressed: tests/lsan.supp).
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp
ctest --test-dir build-asan -L "unit|cli" -j2 --output-on-failure
echo "sanitize: ASan + UBSan build and unit+cli labels in $(( $(date +%s) - start )) s"
# The libFuzzer targets (fuzz/, label fuzz) are not run here yet: their
# short runs still find inputs that cfitsio takes minutes on (issue 21's
# note); docs/robustness.md has the commands.
