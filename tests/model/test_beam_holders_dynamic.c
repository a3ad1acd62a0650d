/* test_beam_holders_dynamic.c — the dynamic unimorph with its wire held by
 * glued holders (offset h(s) = t(s)/2 + holder height) or by discrete
 * holders, heated to steady state: against the constant-offset run and the
 * static BVP of the same holders at the wire's tension, shape and wire
 * strain (spec §4.1-4.2). The static BVP itself: test_beam_holders.c. */
#include "check.h"
#include "heat_step.h"
#include "holders_bvp.h"
#include "model.h"

#include <math.h>
#include <stdio.h>

/* The wire's total tension from an SMA state: eps from (3.1), A(eps). */
static double tension(const core_actuator *a, double sigma, double xi, double *eps)
{
    model_sma_params sp;
    model_sma_params_init(&sp, &a->sma, 21.0);
    *eps = a->sma.eps_tr * xi + sigma / model_sma_modulus(&sp, xi);
    double dw = a->sma.diameter_m * (1 - a->sma.nu_P * *eps);
    return a->sma.wires * sigma * M_PI * dw * dw / 4;
}

/* A dynamic run's steady state (time 1 of res) against the static BVP of load
 * `l` (its wire held as in the run) at the state's tension: the largest marker
 * distance (mm), the state's wire strain and the strain of the BVP's wire
 * lengths between rest (time 0) and steady state, l0 = l_run(rest)/(1 + eps0).
 * Returns 0, or -1 when a BVP fails. */
static int steady_vs_bvp(const model_unimorph_result *res, const core_actuator *a,
                         model_bvp_load l, double EJ, double *shape_mm, double *eps,
                         double *eps_bvp)
{
    size_t n = res->n_markers;
    double eps_rest;
    l.wire_tension_N = tension(a, res->sma->stress_Pa[0], res->sma->xi[0], &eps_rest);
    double T = tension(a, res->sma->stress_Pa[1], res->sma->xi[1], eps);
    double s[32], x[32], y[32];
    for (size_t j = 0; j < n; j++)
        s[j] = res->marker_s_m[j];
    model_bvp_solution rest, hot;
    int rc = solve(&l, EJ, n, s, x, y, NULL, &rest);
    l.wire_tension_N = T;
    rc |= solve(&l, EJ, n, s, x, y, NULL, &hot);
    *shape_mm = 0;
    for (size_t j = 0; !rc && j < n; j++)
        *shape_mm = fmax(*shape_mm, hypot(res->x_mm[n + j] - x[j] * 1e3,
                                          res->y_mm[n + j] - y[j] * 1e3));
    double l0 = rest.wire_length_m / (1 + eps_rest);
    *eps_bvp = (hot.wire_length_m - l0) / l0;
    return rc ? -1 : 0;
}

/* Dynamic unimorph, uniform strip: glued holders of height H behave as the
 * constant offset t/2 + H (section cut inside the rod vs the tip moment (3.46)). */
static void test_dynamic_glued_uniform(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    double times[4] = {0.0, 1.5, 4.0, 12.0};
    model_unimorph_result *r0 = heat_step(&a, times, 4, 101);
    a.has_holder_height = 1;
    a.holder_height_m = a.offset_m - a.thickness_m / 2;
    a.offset_m = 5e-3; /* unused with glued holders */
    model_unimorph_result *r1 = heat_step(&a, times, 4, 101);
    if (check_true("uniform dynamic runs", r0 && r1)) {
        double worst = 0;
        for (size_t k = 0; k < 3; k++)
            worst = fmax(worst, hypot(r1->tip_x_mm[k] - r0->tip_x_mm[k],
                                      r1->tip_y_mm[k] - r0->tip_y_mm[k]));
        double steady = hypot(r1->tip_x_mm[3] - r0->tip_x_mm[3], r1->tip_y_mm[3] - r0->tip_y_mm[3]);
        printf("     uniform glued vs offset: tip at 12 s (%.3f, %.3f) mm; |dtip| %.2g mm in the "
               "transient, %.2g mm at 12 s\n", r1->tip_x_mm[3], r1->tip_y_mm[3], worst, steady);
        /* The section cut takes the wire area at the last step's strain (Poisson thinning
         * lagged one step), the tip moment at the step's own: they part in transients only. */
        check_below("dynamic, glued on a uniform strip = constant offset: transient tip (mm)",
                    worst, 0.005);
        check_below("dynamic, glued on a uniform strip = constant offset: steady tip (mm)",
                    steady, 1e-6);
        check_near("dynamic, glued = constant offset: steady stress (MPa)",
                   r1->sma->stress_Pa[3] * 1e-6, r0->sma->stress_Pa[3] * 1e-6, 1e-5);
    }
    model_unimorph_result_destroy(r0);
    model_unimorph_result_destroy(r1);
    core_actuator_free(&a);
}

/* Dynamic unimorph on the thickness taper with glued holders, heated to steady
 * state: the shape of the static glued BVP at the wire's tension, and the
 * wire strain of the state equal to the one of the BVP's wire lengths
 * int |p_s| ds between rest and steady state (l0 = l_run(rest)/(1 + eps0)). */
static void test_dynamic_glued_taper(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    a.profile = (core_profile_point *)TAPER;
    a.n_profile = 2;
    a.has_holder_height = 1;
    a.holder_height_m = HOLDER;
    double times[2] = {0.0, 20.0};
    model_unimorph_result *res = heat_step(&a, times, 2, 101);
    a.profile = NULL;
    a.n_profile = 0;
    if (!check_true("taper dynamic runs", res != NULL))
        return core_actuator_free(&a);
    double worst, eps, eps_bvp;
    steady_vs_bvp(res, &a, glued_load(TAPER, 2, 0), model_beam_EJ(E_B, W0, 0.1e-3), &worst, &eps,
                  &eps_bvp);
    printf("     taper glued at 20 s: sigma %.1f MPa, tip (%.2f, %.2f) mm, eps %.6f (BVP lengths "
           "%.6f)\n", res->sma->stress_Pa[1] * 1e-6, res->tip_x_mm[1], res->tip_y_mm[1], eps,
           eps_bvp);
    check_below("dynamic, glued taper: steady state vs glued BVP (mm)", worst, 0.01);
    check_near("dynamic, glued taper: wire strain vs BVP wire lengths", eps, eps_bvp, 2e-6);
    model_unimorph_result_destroy(res);
    core_actuator_free(&a);
}

/* Dynamic unimorph with holders every 10 mm (the seed's), heated to steady
 * state: the shape of the static BVP with the same holders at the wire's
 * tension, and the state's wire strain equal to the one of the BVP's chord
 * lengths between rest and steady state (l0 = chords(rest)/(1 + eps0)). The
 * rod puts the holder loads on the nearest nodes, here exactly at the holders;
 * the differences are the rod's O(ds^2) discretisation: N = 101 and 201. */
static void holders_vs_bvp(size_t nodes, double *shape_mm, double *strain)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    double at[10];
    for (int j = 0; j < 10; j++)
        at[j] = 10.0 * (j + 1);
    a.holders_mm = at;
    a.n_holders = 10;
    double times[2] = {0.0, 20.0};
    model_unimorph_result *res = heat_step(&a, times, 2, nodes);
    a.holders_mm = NULL;
    a.n_holders = 0;
    *shape_mm = *strain = INFINITY;
    if (!check_true("holders dynamic runs", res != NULL))
        return core_actuator_free(&a);
    double worst, eps, eps_bvp;
    steady_vs_bvp(res, &a, holders_load(at, 10, 0), model_beam_EJ(E_B, W0, T0), &worst, &eps,
                  &eps_bvp);
    model_unimorph_result *cont = nodes == 101 ? heat_step(&a, times, 2, nodes) : NULL;
    printf("     10 holders, N = %zu, at 20 s: sigma %.1f MPa, tip (%.2f, %.2f) mm, angle %.2f "
           "deg, eps %.6f (BVP chords %.6f)\n", nodes, res->sma->stress_Pa[1] * 1e-6,
           res->tip_x_mm[1], res->tip_y_mm[1], res->tip_angle_rad[1] * 180 / M_PI, eps, eps_bvp);
    if (cont)
        printf("     the same strip with a continuous wire: angle %.2f deg, sigma %.1f MPa\n",
               cont->tip_angle_rad[1] * 180 / M_PI, cont->sma->stress_Pa[1] * 1e-6);
    *shape_mm = worst;
    *strain = fabs(eps - eps_bvp);
    model_unimorph_result_destroy(cont);
    model_unimorph_result_destroy(res);
    core_actuator_free(&a);
}

static void test_dynamic_holders(void)
{
    double d1, e1, d2, e2;
    holders_vs_bvp(101, &d1, &e1);
    holders_vs_bvp(201, &d2, &e2);
    check_below("dynamic, 10 holders, N = 101: steady state vs the holders' BVP (mm)", d1, 0.02);
    check_below("dynamic, 10 holders, N = 101: |wire strain - BVP chords' strain|", e1, 4e-5);
    check_near("dynamic, 10 holders: shape error ratio N = 101 / 201 (second order)", d1 / d2, 4,
               0.5);
    check_near("dynamic, 10 holders: strain error ratio N = 101 / 201", e1 / e2, 4, 0.5);
}

int main(void)
{
    test_dynamic_glued_uniform();
    test_dynamic_glued_taper();
    test_dynamic_holders();
    return check_exit_status();
}
