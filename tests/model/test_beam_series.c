/* test_beam_series.c — seed ch. 4 extensions (spec §4.1-4.3): varying
 * section, series unimorphs with the SMA on opposite sides, tip payloads. */
#include "check.h"
#include "heat_step.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define L_M 0.1
#define E_B 200e9
#define W0 12.7e-3
#define T0 0.102e-3

static double uniform_EJ(void)
{
    return model_beam_EJ(E_B, W0, T0);
}

static void grid(double *s, int n)
{
    for (int j = 0; j < n; j++)
        s[j] = L_M * j / (n - 1);
}

/* A constant profile gives exactly the uniform result (BVP and rod). */
static void test_constant_profile(void)
{
    core_profile_point prof[2] = {{0, W0, T0}, {L_M, W0, T0}};
    double EJ = uniform_EJ(), s[11], x0[11], y0[11], x1[11], y1[11];
    grid(s, 11);
    model_bvp_load load;
    memset(&load, 0, sizeof load);
    load.tip_moment_Nm = 1.0 * EJ / L_M;
    load.tip_force_N[1] = 2.0 * EJ / (L_M * L_M);
    core_error err;
    core_error_clear(&err);
    model_beam_bvp_solve(L_M, EJ, &load, 0, 11, s, x0, y0, NULL, NULL, &err);
    load.profile = prof;
    load.n_profile = 2;
    load.modulus_Pa = E_B;
    model_beam_bvp_solve(L_M, EJ, &load, 0, 11, s, x1, y1, NULL, NULL, &err);
    double worst = 0;
    for (int j = 0; j < 11; j++)
        worst = fmax(worst, hypot(x1[j] - x0[j], y1[j] - y0[j]));
    check_below("constant profile = uniform (BVP), max |dr|/L", worst / L_M, 1e-12);

    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    model_cosserat_params pu, pp;
    model_cosserat_params_from_actuator(&pu, &a);
    a.profile = prof;
    a.n_profile = 2;
    model_cosserat_params_from_layout(&pp, &a);
    a.profile = NULL;
    a.n_profile = 0;
    model_cosserat *ru = model_cosserat_create(&pu, 0.05, &err);
    model_cosserat *rp = model_cosserat_create(&pp, 0.05, &err);
    double f[2] = {0, load.tip_force_N[1]};
    model_cosserat_solve_static(ru, f, load.tip_moment_Nm, &err);
    model_cosserat_solve_static(rp, f, load.tip_moment_Nm, &err);
    worst = 0;
    for (int j = 0; j < 11; j++) {
        double xa, ya, xb, yb;
        model_cosserat_point(ru, s[j], &xa, &ya, NULL);
        model_cosserat_point(rp, s[j], &xb, &yb, NULL);
        worst = fmax(worst, hypot(xa - xb, ya - yb));
    }
    check_below("constant profile = uniform (rod), max |dr|/L", worst / L_M, 1e-12);
    model_cosserat_destroy(ru);
    model_cosserat_destroy(rp);
    core_actuator_free(&a);
}

/* Width tapering linearly to half at the tip: EJ(s) = EJ0 (1 - s/2L).
 * Pure moment: theta(s) = M int ds/EJ = -(2 L M/EJ0) ln(1 - s/2L) (spec
 * §4.2 closed form), x, y by Simpson; then a tip force, the rod's static
 * solve (N = 101) against a fine-grid BVP (8000 RK4 steps). */
static void test_tapered(void)
{
    core_profile_point prof[2] = {{0, W0, T0}, {L_M, W0 / 2, T0}};
    double EJ0 = uniform_EJ(), M = 0.8 * EJ0 / L_M, s[11], x[11], y[11];
    grid(s, 11);
    model_bvp_load load;
    memset(&load, 0, sizeof load);
    load.tip_moment_Nm = M;
    load.profile = prof;
    load.n_profile = 2;
    load.modulus_Pa = E_B;
    core_error err;
    core_error_clear(&err);
    model_beam_bvp_solve(L_M, EJ0, &load, 0, 11, s, x, y, NULL, NULL, &err);
    double worst = 0;
    for (int j = 1; j < 11; j++) {
        int n = 20000;
        double h = s[j] / n, xs = 0, ys = 0;
        for (int i = 0; i <= n; i++) {
            double si = i * h, th = -2 * L_M * M / EJ0 * log(1 - si / (2 * L_M));
            double wgt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
            xs += wgt * cos(th);
            ys += wgt * sin(th);
        }
        worst = fmax(worst, hypot(x[j] - xs * h / 3, y[j] - ys * h / 3));
    }
    check_below("tapered, pure moment: BVP vs closed form, max |dr|/L", worst / L_M, 1e-6);

    load.tip_force_N[1] = 1.5 * EJ0 / (L_M * L_M);
    double xf[11], yf[11];
    model_beam_bvp_solve(L_M, EJ0, &load, 8000, 11, s, xf, yf, NULL, NULL, &err);
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    model_cosserat_params p;
    a.profile = prof;
    a.n_profile = 2;
    model_cosserat_params_from_layout(&p, &a);
    a.profile = NULL;
    a.n_profile = 0;
    model_cosserat *r = model_cosserat_create(&p, 0.05, &err);
    check_true("tapered rod static", model_cosserat_solve_static(r, load.tip_force_N, M, &err) == 0);
    worst = 0;
    for (int j = 0; j < 11; j++) {
        double xr, yr;
        model_cosserat_point(r, s[j], &xr, &yr, NULL);
        worst = fmax(worst, hypot(xr - xf[j], yr - yf[j]));
    }
    check_below("tapered, moment + force: rod (N=101) vs fine-grid BVP, max |dr|/L", worst / L_M,
                1e-4);
    model_cosserat_destroy(r);
    core_actuator_free(&a);
}

/* Two equal segments with the wire on opposite sides: an S, tip angle 0,
 * and segment by segment the arcs of curvature +-T h/EJ. */
static void test_series_static(void)
{
    core_segment seg[2] = {{L_M / 2, 1.0e-3, +1}, {L_M / 2, 1.0e-3, -1}};
    double EJ = uniform_EJ(), T = 0.6 * EJ / (L_M * 1.0e-3), kappa = T * 1.0e-3 / EJ;
    double s[11], x[11], y[11], th[11];
    grid(s, 11);
    model_bvp_load load;
    memset(&load, 0, sizeof load);
    load.wire_tension_N = T;
    load.segments = seg;
    load.n_segments = 2;
    model_bvp_solution sol;
    core_error err;
    core_error_clear(&err);
    check_true("series BVP", model_beam_bvp_solve(L_M, EJ, &load, 0, 11, s, x, y, th, &sol,
                                                  &err) == 0);
    check_near("series tip angle (rad)", sol.tip_theta_rad, 0.0, 1e-9);
    double xm, ym, thm, worst = 0;
    model_beam_arc(kappa, L_M / 2, &xm, &ym, &thm);
    for (int j = 0; j < 11; j++) {
        double xa, ya;
        if (s[j] <= L_M / 2) {
            model_beam_arc(kappa, s[j], &xa, &ya, NULL);
        } else { /* the mirrored arc from the junction, rotated by thm */
            double xl, yl;
            model_beam_arc(-kappa, s[j] - L_M / 2, &xl, &yl, NULL);
            xa = xm + xl * cos(thm) - yl * sin(thm);
            ya = ym + xl * sin(thm) + yl * cos(thm);
        }
        worst = fmax(worst, hypot(x[j] - xa, y[j] - ya));
    }
    check_below("series S-shape vs arcs segment by segment, max |dr|/L", worst / L_M, 1e-6);
    check_true("S: the junction is the steepest point", th[5] > th[2] && th[5] > th[8]);
}

/* A payload at the tip of a beam with no SMA, gravity normal to the beam,
 * a weightless beam: the rod's static solve against Mattiasson (1981) (see
 * test_beam_static.c for the table and its check against the elastica). */
static void test_payload_table(void)
{
    static const double table[4][3] = {
        {1, 0.30172, 0.05643}, {2, 0.49346, 0.16064}, {5, 0.71379, 0.38763},
        {10, 0.81061, 0.55500}};
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    for (int i = 0; i < 4; i++) {
        model_cosserat_params p;
        model_cosserat_params_from_actuator(&p, &a);
        p.rhoA_kg_m = 0.0;
        p.gravity_m_s2[1] = 9.81;
        p.payload_kg = table[i][0] * p.EJ_Nm2 / (L_M * L_M * 9.81);
        core_error err;
        core_error_clear(&err);
        model_cosserat *r = model_cosserat_create(&p, 0.05, &err);
        double zero[2] = {0, 0}, x, y;
        int rc = model_cosserat_solve_static(r, zero, 0, &err);
        model_cosserat_point(r, L_M, &x, &y, NULL);
        char name[96];
        snprintf(name, sizeof name, "payload PL2/EI=%g: rod static ran", table[i][0]);
        if (!check_true(name, rc == 0))
            printf("     %s\n", err.message);
        snprintf(name, sizeof name, "payload PL2/EI=%g: dv/L vs table", table[i][0]);
        check_near(name, y / L_M, table[i][1], 1e-4);
        snprintf(name, sizeof name, "payload PL2/EI=%g: dh/L vs table", table[i][0]);
        check_near(name, 1 - x / L_M, table[i][2], 1e-4);
        model_cosserat_destroy(r);
    }
    core_actuator_free(&a);
}

/* The dynamic series actuator (one wire, both segments): heated to steady
 * state it bends into the S of the static section-cut BVP at its tension. */
static void test_series_dynamic(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_SERIES);
    core_segment seg[2] = {{L_M / 2, 1.0e-3, +1}, {L_M / 2, 1.0e-3, -1}};
    a.segments = seg;
    a.n_segments = 2;
    a.length_m = L_M;
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=0.5,width=30", &err);
    double times[2] = {0.0, 20.0};
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    o.sigma0_Pa = 10e6; /* N = 101 (default): 0.011 mm from the BVP at N = 51 */
    model_unimorph_result *res = NULL;
    int rc = model_unimorph_simulate(&a, &d, times, 2, &o, &res, &err);
    a.segments = NULL;
    a.n_segments = 0;
    if (!check_true("series simulation ran", rc == 0)) {
        printf("     %s\n", err.message);
        core_actuator_free(&a);
        return;
    }
    check_near("series steady tip angle (deg)", res->tip_angle_rad[1] * 180 / M_PI, 0.0, 0.05);
    /* The wire tension from the SMA state: eps from (3.1), A(eps). */
    model_sma_params sp;
    model_sma_params_init(&sp, &a.sma, 21.0);
    double sigma = res->sma->stress_Pa[1], xi = res->sma->xi[1];
    double eps = a.sma.eps_tr * xi + sigma / model_sma_modulus(&sp, xi);
    double dw = a.sma.diameter_m * (1 - a.sma.nu_P * eps);
    double T = a.sma.wires * sigma * M_PI * dw * dw / 4;
    model_bvp_load load;
    memset(&load, 0, sizeof load);
    load.wire_tension_N = T;
    load.segments = seg;
    load.n_segments = 2;
    size_t n = res->n_markers;
    double s[32], x[32], y[32], worst = 0;
    for (size_t j = 0; j < n; j++)
        s[j] = res->marker_s_m[j];
    model_beam_bvp_solve(L_M, uniform_EJ(), &load, 0, n, s, x, y, NULL, NULL, &err);
    for (size_t j = 0; j < n; j++)
        worst = fmax(worst, hypot(res->x_mm[n + j] - x[j] * 1e3, res->y_mm[n + j] - y[j] * 1e3));
    printf("     series at 20 s: sigma %.1f MPa, T %.3f N, tip (%.2f, %.2f) mm\n", sigma * 1e-6, T,
           res->tip_x_mm[1], res->tip_y_mm[1]);
    check_below("series dynamic steady state vs section-cut BVP (mm)", worst, 0.01);
    model_unimorph_result_destroy(res);
    core_actuator_free(&a);
}


/* A 100 mm series actuator of two segments with wiring: per_segment. */
static model_unimorph_result *run_per_segment(core_segment *seg, const double *times, size_t n)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_SERIES);
    a.segments = seg;
    a.n_segments = 2;
    a.length_m = L_M;
    a.wiring = CORE_WIRING_PER_SEGMENT;
    model_unimorph_result *r = heat_step(&a, times, n, 101);
    a.segments = NULL;
    a.n_segments = 0;
    core_actuator_free(&a);
    return r;
}

/* Two identical segments on opposite sides, one wire group each: the groups'
 * states stay together and the tip comes back parallel to the clamp. */
static void test_per_segment_symmetric(void)
{
    core_segment seg[2] = {{L_M / 2, 1.0e-3, +1}, {L_M / 2, 1.0e-3, -1}};
    double times[4] = {0.0, 1.5, 4.0, 20.0};
    model_unimorph_result *r = run_per_segment(seg, times, 4);
    if (check_true("per-segment symmetric run", r && r->n_groups == 2)) {
        double dT = 0, ds = 0, dth = 0;
        for (size_t k = 0; k < 4; k++) {
            dT = fmax(dT, fabs(r->group_sma[0]->temperature_C[k] - r->group_sma[1]->temperature_C[k]));
            ds = fmax(ds, fabs(r->group_sma[0]->stress_Pa[k] - r->group_sma[1]->stress_Pa[k]));
            dth = fmax(dth, fabs(r->tip_angle_rad[k]));
        }
        printf("     per-segment S at 20 s: T %.2f / %.2f C, sigma %.2f / %.2f MPa, tip angle "
               "%.2e deg, max over the run |dT| %.2e C, |dsigma| %.2e MPa, R %.2f Ohm\n",
               r->group_sma[0]->temperature_C[3], r->group_sma[1]->temperature_C[3],
               r->group_sma[0]->stress_Pa[3] * 1e-6, r->group_sma[1]->stress_Pa[3] * 1e-6,
               r->tip_angle_rad[3] * 180 / M_PI, dT, ds * 1e-6, r->resistance_ohm[3]);
        check_below("per-segment, equal opposite segments: |T1 - T2| over the run (C)", dT, 1e-3);
        check_below("per-segment, equal opposite segments: |sigma1 - sigma2| (MPa)", ds * 1e-6,
                    0.01);
        check_below("per-segment, equal opposite segments: |tip angle| (deg)",
                    dth * 180 / M_PI, 0.05);
        check_true("per-segment: the groups heated and pulled", r->group_sma[1]->stress_Pa[3] > 100e6);
    }
    model_unimorph_result_destroy(r);
}

/* The second segment's wire made ineffective (offset 1e-12 m: no moment, no
 * strain from bending): the first segment's group and shape reproduce a
 * single 50 mm unimorph (same node spacing 1 mm). Without the one-sided angle
 * at the junction node (cosserat_theta_at) they part by 0.024 mm, 0.027 C,
 * 0.3 MPa (halving with ds); with it 0.0005 mm, 0.001 C, 0.006 MPa. */
static void test_per_segment_one_effective(void)
{
    core_actuator b;
    core_segment seg[2] = {{L_M / 2, 1.0e-3, +1}, {L_M / 2, 1e-12, -1}};
    double times[4] = {0.0, 1.5, 4.0, 20.0};
    model_unimorph_result *rs = run_per_segment(seg, times, 4);
    core_actuator_defaults(&b, CORE_ACTUATOR_UNIMORPH);
    b.length_m = L_M / 2;
    b.offset_m = 1.0e-3;
    b.n_markers = 6;
    model_unimorph_result *ru = heat_step(&b, times, 4, 51);
    if (check_true("per-segment vs unimorph runs", rs && ru)) {
        double dr = 0, dT = 0, dsig = 0;
        for (size_t k = 0; k < 4; k++) {
            for (size_t j = 0; j < 6; j++) /* markers 0..50 mm of both */
                dr = fmax(dr, hypot(rs->x_mm[k * rs->n_markers + j] - ru->x_mm[k * 6 + j],
                                    rs->y_mm[k * rs->n_markers + j] - ru->y_mm[k * 6 + j]));
            dT = fmax(dT, fabs(rs->group_sma[0]->temperature_C[k] - ru->sma->temperature_C[k]));
            dsig = fmax(dsig, fabs(rs->group_sma[0]->stress_Pa[k] - ru->sma->stress_Pa[k]));
        }
        printf("     one effective group vs 50 mm unimorph: 20 s marker 5 (%.3f, %.3f) vs "
               "(%.3f, %.3f) mm; max |dr| %.2e mm, |dT| %.2e C, |dsigma| %.2e MPa\n",
               rs->x_mm[3 * rs->n_markers + 5], rs->y_mm[3 * rs->n_markers + 5], ru->x_mm[3 * 6 + 5],
               ru->y_mm[3 * 6 + 5], dr, dT, dsig * 1e-6);
        check_below("per-segment, one effective group = 50 mm unimorph: markers (mm)", dr, 0.002);
        check_below("per-segment, one effective group = 50 mm unimorph: T (C)", dT, 0.005);
        check_below("per-segment, one effective group = 50 mm unimorph: sigma (MPa)", dsig * 1e-6,
                    0.02);
    }
    model_unimorph_result_destroy(rs);
    model_unimorph_result_destroy(ru);
    core_actuator_free(&b);
}

int main(void)
{
    test_constant_profile();
    test_tapered();
    test_series_static();
    test_payload_table();
    test_series_dynamic();
    test_per_segment_symmetric();
    test_per_segment_one_effective();
    return check_exit_status();
}
