#!/usr/bin/env bash
# Builds in release mode and runs every benchmark (bench/*/bench_*). Each
# prints ratios against a baseline measured in the same run, and peak memory.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"${JOBS:-2}"
shopt -s nullglob
for b in build/bench/*/bench_*; do
  [ -x "$b" ] || continue
  echo "== $(basename "$b")"
  "$b"
done
