/* test_unimorph_from_rest.c — the dynamic beam models switched on from an
 * exact rest state (no current before the step, the straight strip, the
 * default slack wire sigma0 = 0 of `smalab simulate`): the steps before the
 * switch-on need no Newton iteration, and the first one after it must still
 * converge. Checked against the static BVP at the steady state's tension and
 * the wire-length closure, for the unimorph and the series actuators. */
#include "beam_internal.h"
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define L_M 0.1
#define STEP_FROM_ZERO "step:floor=0,peak=0.198,start=0.5,width=30"

/* r(z) = (z0^3 + z0 - c, z1 - 2 z0): the root z0 = 2, z1 = 4 for c = 10.
 * A non-finite iterate aborts the solve (KINSOL would otherwise keep
 * stepping along a NaN direction). */
static int cubic(const double *z, double *r, void *user)
{
    if (!isfinite(z[0]) || !isfinite(z[1]))
        return -1;
    double c = *(const double *)user;
    r[0] = z[0] * z[0] * z[0] + z[0] - c;
    r[1] = z[1] - 2.0 * z[0];
    return 0;
}

/* A solver that keeps its Jacobian between solves, first handed a system
 * already at rest (KINSOL returns at the initial guess and forms no
 * Jacobian), then a load: the second solve must form one. */
static void test_newton_after_rest(void)
{
    double c = 0.0, z[2] = {0.0, 0.0};
    beam_newton nw;
    if (!check_true("beam_newton created", beam_newton_create(&nw, 2, cubic, &c, 1) == 0))
        return;
    check_true("at rest: converged", beam_newton_solve(&nw, z, 1e-12) == 0);
    check_true("at rest: no iteration", nw.iterations == 0);
    c = 10.0;
    check_true("loaded after rest: converged", beam_newton_solve(&nw, z, 1e-12) == 0);
    check_near("loaded after rest: z0 (root of z^3 + z = 10)", z[0], 2.0, 1e-10);
    check_near("loaded after rest: z1 = 2 z0", z[1], 4.0, 1e-10);
    c = 30.0; /* the Jacobian now kept: z0 = 3 */
    check_true("reused Jacobian: converged", beam_newton_solve(&nw, z, 1e-12) == 0);
    check_near("reused Jacobian: z0 (root of z^3 + z = 30)", z[0], 3.0, 1e-10);
    beam_newton_destroy(&nw);
}

/* Simulates `a` with `smalab simulate`'s options (sigma0 from the prestrain:
 * 0 for the default 4.25 % < eps_tr, M_fab 0) under STEP_FROM_ZERO. */
static model_unimorph_result *from_zero(const core_actuator *a, const double *times, size_t n)
{
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, STEP_FROM_ZERO, &err);
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    model_unimorph_result *res = NULL;
    if (model_unimorph_simulate(a, &d, times, n, &o, &res, &err))
        printf("     %s\n", err.message);
    return res;
}

/* The wire's strain (3.1) and total tension from an SMA state. */
static double tension(const core_actuator *a, double sigma, double xi, double *eps)
{
    model_sma_params sp;
    model_sma_params_init(&sp, &a->sma, 21.0);
    *eps = a->sma.eps_tr * xi + sigma / model_sma_modulus(&sp, xi);
    double dw = a->sma.diameter_m * (1 - a->sma.nu_P * *eps);
    return a->sma.wires * sigma * M_PI * dw * dw / 4;
}

/* The state at time index 0 is the exact rest state: the straight strip,
 * the ambient temperature, no stress. */
static void check_rest(const char *what, const model_unimorph_result *r)
{
    char name[160];
    snprintf(name, sizeof name, "%s: tip before the step at rest (mm)", what);
    check_below(name, hypot(r->tip_x_mm[0] - L_M * 1e3, r->tip_y_mm[0]), 1e-9);
    snprintf(name, sizeof name, "%s: T before the step (C)", what);
    check_near(name, r->sma->temperature_C[0], 21.0, 1e-9);
    snprintf(name, sizeof name, "%s: sigma before the step (slack, MPa)", what);
    check_near(name, r->sma->stress_Pa[0] * 1e-6, 0.0, 1e-9);
}

/* The steady state (time index 1) against the static BVP `l` at the
 * state's tension: the largest marker distance (mm); and the closure of the
 * wire: the strain of the BVP's wire length, l0 = l_run(straight)/(1 + eps0)
 * with eps0 = eps_tr xi(0) (slack), against the state's strain (3.1). */
static void check_steady(const char *what, const core_actuator *a,
                         const model_unimorph_result *r, model_bvp_load l, double tol_mm)
{
    size_t n = r->n_markers;
    double eps0, eps;
    tension(a, r->sma->stress_Pa[0], r->sma->xi[0], &eps0);
    l.wire_tension_N = tension(a, r->sma->stress_Pa[1], r->sma->xi[1], &eps);
    double s[32], x[32], y[32], worst = 0;
    for (size_t j = 0; j < n; j++)
        s[j] = r->marker_s_m[j];
    core_error err;
    core_error_clear(&err);
    model_bvp_solution hot;
    double EJ = model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m);
    char name[160];
    snprintf(name, sizeof name, "%s: BVP solved", what);
    if (!check_true(name, model_beam_bvp_solve(L_M, EJ, &l, 4000, n, s, x, y, NULL, &hot,
                                               &err) == 0)) {
        printf("     %s\n", err.message);
        return;
    }
    for (size_t j = 0; j < n; j++)
        worst = fmax(worst, hypot(r->x_mm[n + j] - x[j] * 1e3, r->y_mm[n + j] - y[j] * 1e3));
    double l0 = L_M / (1 + eps0); /* the straight strip: l_run = L */
    double eps_bvp = (hot.wire_length_m - l0) / l0;
    printf("     %s at %.0f s: T %.1f C, sigma %.1f MPa, tension %.4f N, tip (%.3f, %.3f) mm, "
           "|dr| vs BVP %.2g mm, eps %.6f (BVP %.6f)\n", what, r->time_s[1],
           r->sma->temperature_C[1], r->sma->stress_Pa[1] * 1e-6, l.wire_tension_N,
           r->tip_x_mm[1], r->tip_y_mm[1], worst, eps, eps_bvp);
    snprintf(name, sizeof name, "%s: heated, the wire is taut (MPa)", what);
    check_true(name, r->sma->stress_Pa[1] > 50e6);
    snprintf(name, sizeof name, "%s: steady state vs the static BVP (mm)", what);
    check_below(name, worst, tol_mm);
    snprintf(name, sizeof name, "%s: wire strain vs the BVP's wire length", what);
    check_near(name, eps, eps_bvp, 2e-6);
}

/* `smalab simulate uni.yaml --waveform step:floor=0,...` (the default
 * unimorph, h = 0.675 mm). */
static void test_unimorph_from_zero(const double *times)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    model_unimorph_result *r = from_zero(&a, times, 2);
    if (check_true("unimorph from zero current: converged", r != NULL)) {
        check_rest("unimorph", r);
        model_bvp_load l;
        memset(&l, 0, sizeof l);
        l.wire_offset_m = a.offset_m;
        check_steady("unimorph", &a, r, l, 0.02);
    }
    model_unimorph_result_destroy(r);
    core_actuator_free(&a);
}

/* A series S (wire on opposite sides of two 50 mm segments), one
 * continuous wire or one group per segment: the steady S of the
 * section-cut BVP, tip angle 0. */
static void test_series_from_zero(const double *times, core_wiring wiring)
{
    const char *what = wiring == CORE_WIRING_PER_SEGMENT ? "series per_segment" : "series";
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_SERIES);
    core_segment seg[2] = {{L_M / 2, 0.675e-3, +1}, {L_M / 2, 0.675e-3, -1}};
    a.segments = seg;
    a.n_segments = 2;
    a.length_m = L_M;
    a.wiring = wiring;
    model_unimorph_result *r = from_zero(&a, times, 2);
    char name[160];
    snprintf(name, sizeof name, "%s from zero current: converged", what);
    if (check_true(name, r != NULL)) {
        check_rest(what, r);
        snprintf(name, sizeof name, "%s: steady tip angle (deg)", what);
        check_near(name, r->tip_angle_rad[1] * 180 / M_PI, 0.0, 0.05);
        if (r->n_groups == 2) {
            snprintf(name, sizeof name, "%s: the two groups' steady stress (MPa)", what);
            check_near(name, r->group_sma[1]->stress_Pa[1] * 1e-6,
                       r->group_sma[0]->stress_Pa[1] * 1e-6, 0.05);
        }
        model_bvp_load l;
        memset(&l, 0, sizeof l);
        l.segments = seg;
        l.n_segments = 2;
        check_steady(what, &a, r, l, 0.02);
    }
    model_unimorph_result_destroy(r);
    a.segments = NULL;
    a.n_segments = 0;
    core_actuator_free(&a);
}

int main(void)
{
    double times[2] = {0.4, 12.0}; /* at rest before the step; heated to steady state */
    test_newton_after_rest();
    test_unimorph_from_zero(times);
    test_series_from_zero(times, CORE_WIRING_CONTINUOUS);
    test_series_from_zero(times, CORE_WIRING_PER_SEGMENT);
    return check_exit_status();
}
