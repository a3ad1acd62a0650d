#!/usr/bin/env bash
# The libFuzzer targets (tests/fuzz), bounded by time or by executions:
#   bash scripts/fuzz.sh                      # 60 s per target
#   bash scripts/fuzz.sh --seconds 30         # what scripts/test.sh runs (FUZZ_SECONDS)
#   bash scripts/fuzz.sh --execs 10000000     # the long mode: 1e7 executions per target
#   bash scripts/fuzz.sh --execs 1000000 fuzz_dlog fuzz_manifest   # some targets only
# Each target runs from its seeds (tests/fuzz/seeds/NAME) and a corpus kept in
# build-fuzz/corpus/NAME; a crash leaves build-fuzz/crashes/NAME/crash-* and
# makes the script exit 1. One summary line per target: executions, exec/s,
# seconds, crashes.
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-2}
seconds=60
execs=
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --execs) execs=$2; shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    fuzz_*) targets+=("$1"); shift ;;
    *) echo "fuzz.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMALAB_FUZZ=ON >/dev/null
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cmake --build build-fuzz --target help | sed -n 's/^\.\.\. \(fuzz_[a-z0-9_]*\).*/\1/p')
fi
cmake --build build-fuzz -j"$JOBS" --target "${targets[@]}"

if [ -n "$execs" ]; then bound=(-runs="$execs"); else bound=(-max_total_time="$seconds"); fi
failed=0
for name in "${targets[@]}"; do
  corpus=build-fuzz/corpus/$name
  crashes=build-fuzz/crashes/$name
  mkdir -p "$corpus" "$crashes"
  seeds=tests/fuzz/seeds/${name#fuzz_}
  [ -d "$seeds" ] || seeds=
  log=build-fuzz/$name.log
  start=$(date +%s.%N)
  rc=0
  # UBSan stops at the first report, so undefined behaviour is a crash, not a log line
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp \
    "build-fuzz/tests/fuzz/$name" "${bound[@]}" \
    -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$crashes/" "$corpus" $seeds \
    >"$log" 2>&1 || rc=$?
  end=$(date +%s.%N)
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  n_crash=$(find "$crashes" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
  awk -v n="$name" -v r="${runs:-0}" -v a="$start" -v b="$end" -v c="$n_crash" -v rc="$rc" \
    'BEGIN { t = b - a; printf "%-22s %12d execs %9.0f exec/s %8.1f s  %d crash(es)  exit %d\n", n, r, (t > 0 ? r / t : 0), t, c, rc }'
  [ "$rc" -eq 0 ] && [ "$n_crash" -eq 0 ] || failed=1
done
[ "$failed" -eq 0 ] || { echo "fuzz.sh: a target failed; see build-fuzz/<target>.log and build-fuzz/crashes/" >&2; exit 1; }
