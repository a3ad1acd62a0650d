#!/usr/bin/env bash
# bench_sensing_heldout (issue 16): self-sensing on waveforms it was not trained on.
# Renders step, sine and trapezoid recordings of one unimorph whose physics is NOT
# the nominal actuator.yaml (smalab sample --as-built), trains `smalab sensing
# train` (hybrid: physics features + residual regressors, leave-one-waveform-out),
# and compares, in the same run and on the same frames, with scikit-learn's
# RandomForestRegressor (defaults) on plain lagged current/voltage features.
# Goals per held-out waveform: tip RMSE <= 2.0 mm, max frame error <= 4x that RMSE,
# RMSE <= 0.5x scikit-learn's. Then `sensing predict --stream` of a forest trained
# with --physics off on the step recording's log resampled to 1 kHz: CPU per sample
# and the latency distribution (goal <= 1 ms per sample on one core); then the
# same for the saved hybrid model and the observer.
# Environment: AS_BUILT (the perturbation), SELECT (worst, pooled or max: sensing
# train --select; default worst), FIT (sensing train --fit: on, the default here, fits
# the actuator to each fold's training recordings; off: the nominal actuator.yaml),
# SAMPLE_ARGS (rendering size; default small, for a shared machine).
set -euo pipefail
SMALAB=@PROJECT_BINARY_DIR@/smalab
SKLEARN=@CMAKE_CURRENT_SOURCE_DIR@/sklearn_lagged.py
AS_BUILT=${AS_BUILT:-offset_mm=x1.05,sma.convection_scale=1.2,fabrication_bend_deg=4}
SAMPLE_ARGS=${SAMPLE_ARGS:---duration 12 --fps 25 --size 320x256}
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
for w in step sine trapezoid; do
  # shellcheck disable=SC2086
  "$SMALAB" sample "unimorph-$w" -o "$W/$w" $SAMPLE_ARGS --as-built "$AS_BUILT" >/dev/null 2>&1
done
echo "as built: $AS_BUILT ($SAMPLE_ARGS)"
start=$(date +%s.%N)
"$SMALAB" sensing train "$W/step" "$W/sine" "$W/trapezoid" -o "$W/model" --select "${SELECT:-worst}" \
  --fit "${FIT:-on}" 2>/dev/null >"$W/train.txt"
end=$(date +%s.%N)
sed -n '/^fit /p; /^ranking/,$p' "$W/train.txt"
alg=$(sed -n 's/^saved \([a-z]*\) model.*/\1/p' "$W/train.txt")
awk -v a="$start" -v b="$end" 'BEGIN {printf "sensing train (track + sync + fits + 7 algorithms x 3 folds): %.1f s wall\n", b - a}'
PY=""
for p in python3 /usr/bin/python3; do
  if "$p" -c 'import sklearn' 2>/dev/null; then PY=$p; break; fi
done
if [ -n "$PY" ]; then
  "$PY" "$SKLEARN" "step=$W/step/out" "sine=$W/sine/out" "trapezoid=$W/trapezoid/out" >"$W/sk.txt"
else
  echo "scikit-learn not installed (apt-get install python3-sklearn): no baseline"
  : >"$W/sk.txt"
fi
printf '%-10s %9s %9s %9s %9s %10s %8s  %s\n' held-out "RMSE mm" "max mm" "max/RMSE" "skl RMSE" "ours/skl" frames goals
fail=0
for w in step sine trapezoid; do
  read -r rmse maxe frames < <(awk -F, -v a="$alg" -v w="$w" '$1==a && $2==w {print $3, $7, $6}' "$W/model/sensing_cv.csv")
  skl=$(awk -v w="$w" '$2==w {print $3}' "$W/sk.txt")
  ratio=$(awk -v m="$maxe" -v r="$rmse" 'BEGIN {printf "%.2f", m / r}')
  vs=$( [ -n "$skl" ] && awk -v o="$rmse" -v s="$skl" 'BEGIN {printf "%.3f", o / s}' || echo NaN)
  ok=$(awk -v r="$rmse" -v q="$ratio" -v v="$vs" 'BEGIN {
    printf "%s %s %s", (r <= 2.0 ? "rmse:met" : "rmse:NOT"), (q <= 4 ? "max:met" : "max:NOT"),
           (v == "NaN" ? "skl:-" : (v <= 0.5 ? "skl:met" : "skl:NOT"))}')
  case $ok in *NOT*) fail=1 ;; esac
  printf '%-10s %9.3f %9.3f %9s %9s %10s %8s  %s (%s)\n' "$w" "$rmse" "$maxe" "$ratio" "${skl:-NaN}" "$vs" "$frames" "$ok" "$alg"
done
[ "$fail" = 0 ] && echo "all goals met" || echo "some goals NOT met"
echo "every algorithm (held-out: RMSE mm / max mm, max/RMSE, RMSE / sklearn's):"
awk -F, 'FNR == NR {skl[$2] = $3; next}
  FNR > 1 && $2 != "all" {printf "  %-9s %-10s %6.3f / %6.3f  %5.2fx  %6.3f\n", $1, $2, $3, $7, $7 / $3,
                          ($2 in skl) ? $3 / skl[$2] : "NaN"}' FS=' ' "$W/sk.txt" FS=, "$W/model/sensing_cv.csv"

"$SMALAB" sensing train "$W/step" "$W/sine" "$W/trapezoid" -o "$W/plain" --physics off \
  --algorithms forest >/dev/null 2>&1
awk -F, 'NR == 1 {print "time_s,current_A,total,tap1,tap2"; next}
  $3 != "NaN" {n++; t[n] = $2; for (c = 3; c <= 6; c++) v[n, c] = $c}
  END {for (i = 1; i < n; i++) {
         m = int((t[i + 1] - t[i]) * 1000 + 0.5)
         for (s = 0; s < m; s++) { a = s / m; printf "%.6f", t[i] + a * (t[i + 1] - t[i])
           for (c = 3; c <= 6; c++) printf ",%.9g", v[i, c] + a * (v[i + 1, c] - v[i, c])
           printf "\n" } } }' "$W/step/out/signals.csv" >"$W/stream_in.csv"
TIMEFORMAT='%U %S'
cpu=$( { time taskset -c 0 "$SMALAB" sensing predict "$W/plain" --stream <"$W/stream_in.csv" \
         >"$W/stream_out.csv" 2>/dev/null; } 2>&1 )
awk -F, 'NR > 1 {print $8}' "$W/stream_out.csv" | sort -g | awk -v cpu="$cpu" '
  {a[NR] = $1; s += $1}
  END {split(cpu, c, " ")
       printf "stream (forest, 1 kHz input, one core): %d samples, CPU %.1f us/sample (incl. start-up), latency median %.1f us, p99 %.1f us, max %.1f us -> goal 1 ms: %s\n",
              NR, (c[1] + c[2]) * 1e6 / NR, a[int(NR / 2)], a[int(NR * 0.99)], a[NR],
              ((c[1] + c[2]) * 1e6 / NR <= 1000 ? "met (CPU)" : "NOT met")}'


# Hybrid models stream too (the actuator model stepped sample by sample): the
# saved hybrid model and the observer, trained on all three, on the same input.
"$SMALAB" sensing train "$W/step" "$W/sine" "$W/trapezoid" -o "$W/observer" \
  --algorithms observer >/dev/null 2>&1
for m in model observer; do
  cpu=$( { time taskset -c 0 "$SMALAB" sensing predict "$W/$m" --stream <"$W/stream_in.csv" \
           >"$W/stream_$m.csv" 2>/dev/null; } 2>&1 )
  awk -F, 'NR > 1 {print $8}' "$W/stream_$m.csv" | sort -g | awk -v cpu="$cpu" -v m="$m" '
    {a[NR] = $1}
    END {split(cpu, c, " ")
         printf "stream (%s, 1 kHz input, one core): %d samples, CPU %.1f us/sample (incl. start-up and the 5 s pre-roll), latency median %.1f us, p99 %.1f us, max %.1f us -> goal 1 ms: %s\n",
                m, NR, (c[1] + c[2]) * 1e6 / NR, a[int(NR / 2)], a[int(NR * 0.99)], a[NR],
                ((c[1] + c[2]) * 1e6 / NR <= 1000 ? "met (CPU)" : "NOT met")}'
done
