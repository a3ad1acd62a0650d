#!/usr/bin/env bash
# README command (2): install what is needed, build, and run the whole test
# suite: once in a release build, under AddressSanitizer +
# UndefinedBehaviorSanitizer built with GCC and again with clang, then each
# libFuzzer target for a bounded time.
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS=${FUZZ_SECONDS:-30}
JOBS=${JOBS:-2}

bash scripts/setup.sh

echo "== release build + tests"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$JOBS"
ctest --test-dir build -j"$JOBS" --output-on-failure

echo "== AddressSanitizer + UndefinedBehaviorSanitizer build + tests"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMALAB_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$JOBS"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  SMALAB_SANITIZED=1 ctest --test-dir build-asan -j"$JOBS" --output-on-failure

echo "== clang AddressSanitizer + UndefinedBehaviorSanitizer build + tests"
# clang's UBSan checks what GCC's does not (float-cast-overflow is in its
# "undefined" group; implicit conversions are instrumented differently).
CC=clang CXX=clang++ cmake -S . -B build-clang-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMALAB_SANITIZE=ON >/dev/null
cmake --build build-clang-asan -j"$JOBS"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  SMALAB_SANITIZED=1 ctest --test-dir build-clang-asan -j"$JOBS" --output-on-failure

echo "== libFuzzer targets (${FUZZ_SECONDS} s each)"
JOBS=$JOBS bash scripts/fuzz.sh --seconds "$FUZZ_SECONDS"
echo "all test stages passed"
