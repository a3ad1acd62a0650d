/* The length theory of a linear wire (model-equations.md §4.4). */
#include "sensing.h"

#include <math.h>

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
