#!/usr/bin/env bash
# Runs every test: installs what is missing, builds with warnings as errors, runs the whole
# suite, then builds core/ and its tests with AddressSanitizer and UndefinedBehaviorSanitizer
# and runs them again. Exits non-zero on any failure or sanitizer report.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash tools/install-deps.sh
jobs=$(nproc)

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSKEL_WERROR=ON
cmake --build build/release -j "$jobs"
ctest --test-dir build/release --output-on-failure -j "$jobs"

cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DSKEL_CORE_ONLY=ON \
      -DSKEL_SANITIZE=ON -DSKEL_WERROR=ON
cmake --build build/sanitize -j "$jobs"
ASAN_OPTIONS=abort_on_error=1:detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/sanitize --output-on-failure -j "$jobs"
echo "all tests passed (release and sanitizer builds)"
