#!/usr/bin/env bash
# README command (1): install what is needed, build, write the bundled sample
# recording and run the main job on it; lists the output folder at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"${JOBS:-2}"
rm -rf sample-recording
./build/smalab sample unimorph-step -o sample-recording
./build/smalab run sample-recording
ls -l sample-recording/out sample-recording/out/plots 2>/dev/null || ls -l sample-recording/out
