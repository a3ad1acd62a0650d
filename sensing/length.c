/* The length theory of a linear wire (model-equations.md §4.4). */
#include "internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* l = l_p V_tot / V_p  (§4.4) */
double sensing_wire_length_m(double probe_length_m, double v_total_V, double v_probe_V)
{
    if (!isfinite(probe_length_m) || !isfinite(v_total_V) || !isfinite(v_probe_V) ||
        v_probe_V == 0.0)
        return NAN;
    return probe_length_m * v_total_V / v_probe_V;
}

/* eps = l_p V_tot / (V_p l0) - 1  (§4.4) */
double sensing_wire_strain(double probe_length_m, double v_total_V, double v_probe_V,
                           double l0_m)
{
    if (!(l0_m > 0.0))
        return NAN;
    return sensing_wire_length_m(probe_length_m, v_total_V, v_probe_V) / l0_m - 1.0;
}

/* Independent relative error of one pair's length: (dl_p/l_p)^2 + (dV_p/V_p)^2. */
static double pair_relative_variance(const sensing_probe *p)
{
    double a = p->length_sigma_m / p->length_m, b = p->voltage_sigma_V / p->voltage_V;
    return a * a + b * b;
}

int sensing_length_weighted(const sensing_probe *probes, size_t n_probes, double v_total_V,
                            double v_total_sigma_V, double l0_m, sensing_length_estimate *out,
                            core_error *err)
{
    out->length_m = out->length_sigma_m = out->strain = out->strain_sigma = NAN;
    out->probes_used = 0;
    size_t usable = 0, exact = 0;
    for (size_t j = 0; j < n_probes; j++) {
        if (!isfinite(sensing_wire_length_m(probes[j].length_m, v_total_V, probes[j].voltage_V)))
            continue;
        usable++;
        exact += pair_relative_variance(&probes[j]) == 0.0;
    }
    if (!usable)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "sensing: length theory needs a probe pair with a non-zero, finite "
                              "voltage (got %zu pairs, none usable)", n_probes);
    /* Inverse-variance weights; exact pairs, when present, carry all the weight. */
    double sum_w = 0.0, sum_wl = 0.0;
    for (size_t j = 0; j < n_probes; j++) {
        double l = sensing_wire_length_m(probes[j].length_m, v_total_V, probes[j].voltage_V);
        if (!isfinite(l))
            continue;
        double r2 = pair_relative_variance(&probes[j]);
        double w = exact ? (r2 == 0.0) : 1.0 / r2;
        sum_w += w;
        sum_wl += w * l;
    }
    double l = sum_wl / sum_w;
    double rt = v_total_sigma_V / v_total_V;
    double independent = exact ? 0.0 : 1.0 / sum_w; /* sum_w = sum r_j^-2 */
    out->length_m = l;
    out->length_sigma_m = fabs(l) * sqrt(rt * rt + independent);
    out->probes_used = exact ? exact : usable;
    if (l0_m > 0.0) {
        out->strain = l / l0_m - 1.0;
        out->strain_sigma = out->length_sigma_m / l0_m;
    }
    return 0;
}

/* ------------------------------------------------ linear-recording baseline */

/* Per-frame l^ (m) from the voltage columns total, tap1..; NaN when unusable. */
static int baseline_lengths(const sensing_table *s, const char *path, const double *taps_mm,
                            size_t n_taps, double *length_m, core_error *err)
{
    long c_total = sensing_table_column(s, "total");
    size_t n_probes = n_taps - 1;
    long c_tap[16];
    if (c_total < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: no 'total' voltage column", path);
    for (size_t k = 0; k < n_probes && k < 16; k++) {
        char name[32];
        snprintf(name, sizeof name, "tap%zu", k + 1);
        c_tap[k] = sensing_table_column(s, name);
        if (c_tap[k] < 0)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: no '%s' voltage column for taps_mm[%zu..%zu]", path, name,
                                  k, k + 1);
    }
    if (n_probes > 16)
        n_probes = 16;
    for (size_t r = 0; r < s->n_rows; r++) {
        const double *row = s->values + r * s->n_cols;
        sensing_probe probes[16];
        for (size_t k = 0; k < n_probes; k++) {
            /* A fixed resolution of 1 mV on every voltage: weights ∝ V_p^2. */
            probes[k] = (sensing_probe){(taps_mm[k + 1] - taps_mm[k]) * 1e-3, 0.0,
                                        row[c_tap[k]], 1e-3};
        }
        sensing_length_estimate e;
        core_error ignored;
        core_error_clear(&ignored);
        length_m[r] = sensing_length_weighted(probes, n_probes, row[c_total], 1e-3, 0.0, &e,
                                              &ignored) == 0
                          ? e.length_m
                          : NAN;
    }
    return 0;
}

int sensing_linear_baseline(const char *out_dir, const double *taps_mm, size_t n_taps,
                            sensing_scores *out, core_error *err)
{
    out->tip_rmse_mm = out->angle_rmse_deg = out->config_rmse_mm = NAN;
    out->frames = 0;
    if (n_taps < 2)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "sensing: the length theory needs at least two taps (taps_mm)");
    sensing_measured ms;
    if (sensing_measured_read(out_dir, &ms, err))
        return -1;
    const sensing_table s = ms.signals;
    const sensing_targets t = ms.targets;
    const char *sig = ms.signals_path;
    double *l = malloc((s.n_rows + 1) * sizeof *l);
    long c_frame = sensing_table_column(&s, "frame");
    int rc = !l || c_frame < 0
                 ? core_error_set(err, CORE_EXIT_FAILURE, "%s: no frame column", sig)
                 : baseline_lengths(&s, sig, taps_mm, n_taps, l, err);
    double se = 0.0, l_ref = NAN, x_ref = NAN, y_ref = NAN, cfg_sum = 0.0;
    for (size_t r = 0; !rc && r < s.n_rows; r++) {
        long i = (long)s.values[r * s.n_cols + (size_t)c_frame] - t.frame[0];
        if (i < 0 || (size_t)i >= t.n_frames || !isfinite(l[r]) || !isfinite(t.tip_x_mm[i]) ||
            !isfinite(t.tip_y_mm[i]))
            continue;
        if (isnan(l_ref)) {
            l_ref = l[r], x_ref = t.tip_x_mm[i], y_ref = t.tip_y_mm[i];
        }
        double dx = x_ref + (l[r] - l_ref) * 1e3 - t.tip_x_mm[i], dy = y_ref - t.tip_y_mm[i];
        se += dx * dx + dy * dy;
        cfg_sum += sqrt(dx * dx + dy * dy);
        out->frames++;
    }
    if (!rc && out->frames == 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: no frame with usable voltages and a tracked tip", sig);
    if (!rc) {
        out->tip_rmse_mm = sqrt(se / (double)out->frames);
        out->config_rmse_mm = cfg_sum / (double)out->frames;
    }
    free(l);
    sensing_measured_free(&ms);
    return rc;
}
