/* wire_log.c — the sample's power log: the drive current and the wire's
 * total and tap voltages from its resistance along the motion. */
#include "sample_plan.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define LEAD_RESISTANCE_OHM 0.35

/* The beam's tangent angle at arc length s_mm from the marker positions:
 * 0 at the clamp, the tip angle at the tip, and between them the chord
 * through each marker's neighbours (parallel to the tangent for an arc). */
static double beam_angle_at(const samples_plan *p, const samples_traj_state *st, double s_mm)
{
    const size_t m = p->act.n_markers;
    const double *s = p->act.markers_mm;
    double prev_s = 0, prev_a = 0;
    for (size_t j = 0; j < m; j++) {
        double a;
        if (j + 1 == m)
            a = st->tip_angle_rad;
        else if (j == 0)
            a = 0;
        else
            a = atan2(st->my[j + 1] - st->my[j - 1], st->mx[j + 1] - st->mx[j - 1]);
        if (s_mm <= s[j])
            return j == 0 ? a : prev_a + (a - prev_a) * (s_mm - prev_s) / (s[j] - prev_s);
        prev_s = s[j], prev_a = a;
    }
    return prev_a;
}

/* Wire resistances at wave time t: all runs plus leads (total) and per tap
 * segment, R = rho_e l / A_cs with rho_e from (3.14)-(3.16) at the wire's
 * (xi, T). Unimorph: the wire runs at offset h beside the beam, so a
 * segment [s_a, s_b] is (s_b - s_a) - h (theta_b - theta_a) long (the
 * offset-curve form of (2.22)); `wires` runs in series. Linear: taps are
 * material points of the wire, stretched by (1 + eps). The diameter
 * thins with the Poisson ratio. */
static void wire_resistance(const samples_plan *p, double t_w, samples_traj_state *st, double *total_ohm,
                            double *seg_ohm)
{
    const core_sma_params *m = &p->built.sma;
    samples_traj_at(&p->traj, t_w, st);
    double rho = samples_resistivity(m, st->xi, st->temperature_C);
    const double h_mm = p->built.offset_m * 1e3;
    double runs, length_mm, strain;
    if (p->def->linear) {
        strain = st->strain;
        runs = 1;
        length_mm = p->built.wire_length_m * 1e3 * (1 + strain);
    } else {
        double L = p->built.length_m * 1e3;
        runs = m->wires;
        length_mm = L - h_mm * st->tip_angle_rad;
        strain = (1 + m->prestrain) * length_mm / L - 1; /* l0 = L / (1 + eps_pre) */
    }
    double d = m->diameter_m * (1.0 - m->nu_P * strain);
    double area = M_PI * d * d / 4;
    *total_ohm = runs * rho * length_mm * 1e-3 / area + LEAD_RESISTANCE_OHM;
    for (size_t k = 0; k + 1 < p->built.n_taps; k++) {
        double sa = p->built.taps_mm[k], sb = p->built.taps_mm[k + 1], l_mm;
        if (p->def->linear)
            l_mm = (sb - sa) * (1 + strain);
        else
            l_mm = (sb - sa) - h_mm * (beam_angle_at(p, st, sb) - beam_angle_at(p, st, sa));
        seg_ohm[k] = rho * l_mm * 1e-3 / area;
    }
}

int samples_write_power_log(const samples_plan *p, const char *dir, core_error *err)
{
    samples_rng rng;
    samples_rng_seed(&rng, p->o.seed * 31 + 5);
    size_t n_seg = p->act.n_taps > 1 ? p->act.n_taps - 1 : 0;
    if (n_seg > 3)
        n_seg = 3;
    size_t n_cols = 2 + n_seg;
    samples_log_column cols[5] = {{1, 0}, {1, 1}};
    for (size_t k = 0; k < n_seg; k++)
        cols[2 + k] = (samples_log_column){(int)k + 2, 0};
    /* The logger runs from `lead` before the waveform to 1 s past the video. */
    double span = p->lead_s + (p->o.duration_s - p->t_on_s) + 1.0;
    size_t n = (size_t)(span / p->interval_s);
    double *v = malloc(n * n_cols * sizeof *v);
    double *mk = malloc(2 * p->act.n_markers * sizeof *mk);
    samples_traj_state st = {0, 0, 0, 0, 0, mk, mk ? mk + p->act.n_markers : NULL};
    if (!v || !mk) {
        free(v);
        free(mk);
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory for the log");
    }
    for (size_t i = 0; i < n; i++) {
        double t_w = (double)i * p->interval_s - p->lead_s;
        double I = samples_wave_current(&p->wave, t_w);
        double total, seg[3];
        wire_resistance(p, t_w, &st, &total, seg);
        double *row = v + i * n_cols;
        row[0] = I * total + 1e-3 * samples_rng_gauss(&rng);
        row[1] = I + 1.5e-4 * samples_rng_gauss(&rng);
        for (size_t k = 0; k < n_seg; k++)
            row[2 + k] = I * seg[k] + 5e-4 * samples_rng_gauss(&rng);
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, p->log_name);
    int rc = samples_log_write(path, p->o.log, p->interval_s, n, n_cols, cols, v, err);
    free(v);
    free(mk);
    return rc;
}
