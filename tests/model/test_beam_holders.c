/* test_beam_holders.c — how the wire is held (spec §4.1-4.2): glued holders
 * whose offset follows the section, h(s) = t(s)/2 + holder height, in the
 * static BVP and the dynamic unimorph, checked against closed forms, a
 * pointwise solution, energy stationarity (finite differences of the wire
 * length) and the constant-offset models. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define L_M 0.1
#define E_B 200e9
#define W0 12.7e-3
#define T0 0.102e-3
#define HOLDER 0.624e-3 /* T0/2 + HOLDER = 0.675 mm, the seed's offset */
#define GRID 4000       /* intervals of the reference grids */

/* A steel strip tapering in thickness from 0.2 to 0.1 mm (h_s = -5e-4). */
static const core_profile_point TAPER[2] = {{0, W0, 0.2e-3}, {L_M, W0, 0.1e-3}};

static model_bvp_load glued_load(const core_profile_point *prof, size_t n_prof, double T)
{
    model_bvp_load l;
    memset(&l, 0, sizeof l);
    l.wire_tension_N = T;
    l.profile = prof;
    l.n_profile = n_prof;
    l.modulus_Pa = E_B;
    l.holders.glued = 1;
    l.holders.holder_height_m = HOLDER;
    l.holders.thickness_m = T0;
    return l;
}

/* EJ(s), h(s), h_s(s) of a load, evaluated independently of the solver. */
static void section(const model_bvp_load *l, double s, double *EJ, double *h, double *h_s)
{
    double w = W0, t = l->holders.thickness_m, t_s = 0;
    if (l->n_profile) {
        const core_profile_point *a = &l->profile[0], *b = &l->profile[1];
        double f = (s - a->s_m) / (b->s_m - a->s_m);
        w = a->width_m + f * (b->width_m - a->width_m);
        t = a->thickness_m + f * (b->thickness_m - a->thickness_m);
        t_s = (b->thickness_m - a->thickness_m) / (b->s_m - a->s_m);
    }
    *EJ = E_B * w * t * t * t / 12;
    *h = t / 2 + l->holders.holder_height_m;
    *h_s = t_s / 2;
}

/* Total potential of a configuration theta_i (GRID + 1 samples on [0, L]) under a
 * constant wire tension T (spec §4.1: the wire's potential is T l_run) and a dead
 * tip force F: int EJ/2 th_s^2 + T int |p_s| - F . r(L), midpoint rule. */
static double potential(const model_bvp_load *l, const double *th, const double *F)
{
    double d = L_M / GRID, U = 0, lw = 0, x = 0, y = 0;
    for (int i = 0; i < GRID; i++) {
        double EJ, h, h_s, u = (th[i + 1] - th[i]) / d, tm = 0.5 * (th[i] + th[i + 1]);
        section(l, (i + 0.5) * d, &EJ, &h, &h_s);
        U += 0.5 * EJ * u * u * d;
        lw += hypot(1 - h * u, h_s) * d;
        x += cos(tm) * d;
        y += sin(tm) * d;
    }
    return U + l->wire_tension_N * lw - F[0] * x - F[1] * y;
}

/* Stationarity of the potential at the BVP's configuration: dPi/de along
 * theta + e phi by central differences, relative to the bending term alone
 * int EJ th_s phi_s. Returns the worst ratio over two shapes phi. */
static double stationarity(const model_bvp_load *l, const double *th, const double *F)
{
    double *tp = malloc((GRID + 1) * sizeof *tp), worst = 0, e = 1e-5, d = L_M / GRID;
    for (int shape = 0; shape < 2; shape++) {
        double phi[GRID + 1], Pp, Pm, S = 0;
        for (int i = 0; i <= GRID; i++) {
            double s = i * d / L_M;
            phi[i] = shape ? sin(1.5 * M_PI * s) : s * s;
        }
        for (int i = 0; i < GRID; i++) {
            double EJ, h, h_s;
            section(l, (i + 0.5) * d, &EJ, &h, &h_s);
            S += EJ * (th[i + 1] - th[i]) * (phi[i + 1] - phi[i]) / d;
        }
        for (int i = 0; i <= GRID; i++)
            tp[i] = th[i] + e * phi[i];
        Pp = potential(l, tp, F);
        for (int i = 0; i <= GRID; i++)
            tp[i] = th[i] - e * phi[i];
        Pm = potential(l, tp, F);
        worst = fmax(worst, fabs((Pp - Pm) / (2 * e) / S));
    }
    free(tp);
    return worst;
}

static int solve(const model_bvp_load *l, double EJ_ref, size_t n, const double *s, double *x,
                 double *y, double *th, model_bvp_solution *sol)
{
    core_error err;
    core_error_clear(&err);
    int rc = model_beam_bvp_solve(L_M, EJ_ref, l, GRID, n, s, x, y, th, sol, &err);
    if (rc)
        printf("     %s\n", err.message);
    return rc;
}

/* Uniform thickness: glued holders give exactly the constant offset t/2 + H of
 * the (2.5) form, and l_run = L - h theta(L) (2.22). */
static void test_glued_uniform(void)
{
    double EJ = model_beam_EJ(E_B, W0, T0), T = 3.0, s[11], x0[11], y0[11], x1[11], y1[11];
    for (int j = 0; j < 11; j++)
        s[j] = L_M * j / 10;
    model_bvp_load plain;
    memset(&plain, 0, sizeof plain);
    plain.wire_tension_N = T;
    plain.wire_offset_m = T0 / 2 + HOLDER;
    model_bvp_load glued = glued_load(NULL, 0, T);
    model_bvp_solution s0, s1;
    if (solve(&plain, EJ, 11, s, x0, y0, NULL, &s0) || solve(&glued, EJ, 11, s, x1, y1, NULL, &s1))
        return (void)check_true("uniform BVPs solved", 0);
    double worst = 0;
    for (int j = 0; j < 11; j++)
        worst = fmax(worst, hypot(x1[j] - x0[j], y1[j] - y0[j]));
    printf("     uniform glued: tip angle %.6f rad, wire %.9f m\n", s1.tip_theta_rad,
           s1.wire_length_m);
    check_below("glued, uniform t: = constant offset t/2 + H (max |dr|/L)", worst / L_M, 1e-10);
    check_near("glued, uniform t: wire length = L - h theta(L) (m)", s1.wire_length_m,
               L_M - (T0 / 2 + HOLDER) * s1.tip_theta_rad, 1e-12);
    check_near("(2.5) form: wire length = L - d theta(L) (m)", s0.wire_length_m,
               L_M - (T0 / 2 + HOLDER) * s0.tip_theta_rad, 1e-12);
}

/* Varying width, constant thickness: h constant, so spec §4.2's closed form
 * theta(s) = T h int_0^s ds'/EJ(s') holds, and l_run = L - h theta(L). */
static void test_glued_width_taper(void)
{
    static const core_profile_point prof[2] = {{0, W0, T0}, {L_M, W0 / 2, T0}};
    model_bvp_load l = glued_load(prof, 2, 4.0);
    double EJ0 = model_beam_EJ(E_B, W0, T0), h = T0 / 2 + HOLDER, th;
    model_bvp_solution sol;
    double s = L_M, x, y;
    if (solve(&l, EJ0, 1, &s, &x, &y, &th, &sol))
        return (void)check_true("width taper solved", 0);
    /* EJ = EJ0 (1 - s/2L): int_0^L ds/EJ = (2L/EJ0) ln 2 */
    double theta_ref = 4.0 * h * 2 * L_M / EJ0 * log(2.0);
    check_near("glued, width taper: tip angle vs T h int ds/EJ (rad)", th, theta_ref,
               1e-10 * theta_ref);
    check_near("glued, width taper: wire length = L - h theta(L) (m)", sol.wire_length_m,
               L_M - h * theta_ref, 1e-12);
}

/* Thickness taper, wire tension alone: the composite carries no load, so
 * EJ(s) th_s = T h(s) tau_a pointwise (§4.1); solved here by bisection at
 * every grid point and integrated by Simpson. */
static void test_glued_thickness_taper(void)
{
    double T = 8.0;
    model_bvp_load l = glued_load(TAPER, 2, T);
    double s[11], x[11], y[11], th[11];
    for (int j = 0; j < 11; j++)
        s[j] = L_M * j / 10;
    model_bvp_solution sol;
    if (solve(&l, model_beam_EJ(E_B, W0, 0.1e-3), 11, s, x, y, th, &sol))
        return (void)check_true("thickness taper solved", 0);
    static double u[GRID + 1], ang[GRID + 1];
    double d = L_M / GRID, lw = 0;
    for (int i = 0; i <= GRID; i++) {
        double EJ, h, h_s;
        section(&l, i * d, &EJ, &h, &h_s);
        double lo = 0, hi = 2 * T * h / EJ;
        for (int k = 0; k < 200; k++) { /* EJ u - T h (1-hu)/|p_s| is increasing in u */
            double mid = 0.5 * (lo + hi), c = 1 - h * mid;
            if (EJ * mid - T * h * c / hypot(c, h_s) > 0)
                hi = mid;
            else
                lo = mid;
        }
        u[i] = 0.5 * (lo + hi);
        lw += (i == 0 || i == GRID ? 1 : (i % 2 ? 4 : 2)) * hypot(1 - h * u[i], h_s) * d / 3;
    }
    ang[0] = 0; /* theta by Simpson on pairs of intervals, the midpoint by the quadratic */
    for (int i = 1; i <= GRID; i++)
        ang[i] = ang[i - 1] + (i < GRID ? d / 12 * (5 * u[i - 1] + 8 * u[i] - u[i + 1])
                                        : d / 12 * (-u[i - 2] + 8 * u[i - 1] + 5 * u[i]));
    double worst = 0, wth = 0;
    for (int j = 1; j < 11; j++) {
        int n = j * GRID / 10;
        double xs = 0, ys = 0;
        for (int i = 0; i <= n; i++) {
            double wgt = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
            xs += wgt * cos(ang[i]);
            ys += wgt * sin(ang[i]);
        }
        worst = fmax(worst, hypot(x[j] - xs * d / 3, y[j] - ys * d / 3));
        wth = fmax(wth, fabs(th[j] - ang[n]));
    }
    printf("     thickness taper: tip angle %.5f rad (pointwise %.5f), wire %.8f m\n",
           sol.tip_theta_rad, ang[GRID], sol.wire_length_m);
    check_below("glued, thickness taper: BVP vs pointwise solution, max |dr|/L", worst / L_M,
                1e-8);
    check_below("glued, thickness taper: BVP vs pointwise solution, max |dtheta| (rad)", wth,
                1e-8);
    check_near("glued, thickness taper: wire length vs int |p_s| ds (m)", sol.wire_length_m, lw,
               1e-11);
}

/* Thickness taper with a tip force: the BVP is a stationary point of the
 * potential int EJ/2 th_s^2 + T l_run - F . r(L) (finite differences). */
static void test_glued_energy(void)
{
    model_bvp_load l = glued_load(TAPER, 2, 6.0);
    l.tip_force_N[1] = -0.05;
    l.tip_force_N[0] = 0.02;
    static double s[GRID + 1], x[GRID + 1], y[GRID + 1], th[GRID + 1];
    for (int i = 0; i <= GRID; i++)
        s[i] = L_M * i / GRID;
    model_bvp_solution sol;
    if (solve(&l, model_beam_EJ(E_B, W0, 0.1e-3), GRID + 1, s, x, y, th, &sol))
        return (void)check_true("energy case solved", 0);
    double r = stationarity(&l, th, l.tip_force_N);
    printf("     glued + tip force: tip angle %.5f rad, |dPi/de| / |int EJ th_s phi_s| = %.2e\n",
           sol.tip_theta_rad, r);
    check_below("glued, taper + tip force: potential stationary (relative)", r, 1e-6);
}

/* One dynamic simulation of actuator `a` heated by a step; NULL on failure. */
static model_unimorph_result *heat(const core_actuator *a, const double *times, size_t n)
{
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=0.5,width=30", &err);
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    o.sigma0_Pa = 10e6;
    model_unimorph_result *res = NULL;
    if (model_unimorph_simulate(a, &d, times, n, &o, &res, &err))
        printf("     %s\n", err.message);
    return res;
}

/* The wire's total tension from an SMA state: eps from (3.1), A(eps). */
static double tension(const core_actuator *a, double sigma, double xi, double *eps)
{
    model_sma_params sp;
    model_sma_params_init(&sp, &a->sma, 21.0);
    *eps = a->sma.eps_tr * xi + sigma / model_sma_modulus(&sp, xi);
    double dw = a->sma.diameter_m * (1 - a->sma.nu_P * *eps);
    return a->sma.wires * sigma * M_PI * dw * dw / 4;
}

/* Dynamic unimorph, uniform strip: glued holders of height H behave as the
 * constant offset t/2 + H (section cut inside the rod vs the tip moment (3.46)). */
static void test_dynamic_glued_uniform(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    double times[4] = {0.0, 1.5, 4.0, 12.0};
    model_unimorph_result *r0 = heat(&a, times, 4);
    a.has_holder_height = 1;
    a.holder_height_m = a.offset_m - a.thickness_m / 2;
    a.offset_m = 5e-3; /* unused with glued holders */
    model_unimorph_result *r1 = heat(&a, times, 4);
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
    model_unimorph_result *res = heat(&a, times, 2);
    a.profile = NULL;
    a.n_profile = 0;
    if (!check_true("taper dynamic runs", res != NULL))
        return core_actuator_free(&a);
    size_t n = res->n_markers;
    double eps_rest, eps;
    double T_rest = tension(&a, res->sma->stress_Pa[0], res->sma->xi[0], &eps_rest);
    double T = tension(&a, res->sma->stress_Pa[1], res->sma->xi[1], &eps);
    model_bvp_load l = glued_load(TAPER, 2, T_rest);
    double s[32], x[32], y[32], worst = 0;
    for (size_t j = 0; j < n; j++)
        s[j] = res->marker_s_m[j];
    model_bvp_solution rest, hot;
    double EJ = model_beam_EJ(E_B, W0, 0.1e-3);
    int rc = solve(&l, EJ, n, s, x, y, NULL, &rest);
    l.wire_tension_N = T;
    rc |= solve(&l, EJ, n, s, x, y, NULL, &hot);
    for (size_t j = 0; !rc && j < n; j++)
        worst = fmax(worst, hypot(res->x_mm[n + j] - x[j] * 1e3, res->y_mm[n + j] - y[j] * 1e3));
    double l0 = rest.wire_length_m / (1 + eps_rest), eps_bvp = (hot.wire_length_m - l0) / l0;
    printf("     taper glued at 20 s: sigma %.1f MPa, T %.3f N, tip (%.2f, %.2f) mm, eps %.6f "
           "(BVP lengths %.6f)\n", res->sma->stress_Pa[1] * 1e-6, T, res->tip_x_mm[1],
           res->tip_y_mm[1], eps, eps_bvp);
    check_below("dynamic, glued taper: steady state vs glued BVP (mm)", worst, 0.01);
    check_near("dynamic, glued taper: wire strain vs BVP wire lengths", eps, eps_bvp, 2e-6);
    model_unimorph_result_destroy(res);
    core_actuator_free(&a);
}

/* actuator.yaml: holder_height_mm, holders_mm, wiring; --sweep's setter turns
 * the glued offset on as the key in the file does; errors name the line. */
static void test_loader(void)
{
    char dir[] = "/tmp/smalab-holders-XXXXXX", path[512];
    if (!check_true("temporary folder", mkdtemp(dir) != NULL))
        return;
    snprintf(path, sizeof path, "%s/a.yaml", dir);
    core_actuator a, b;
    core_error err;
    core_error_clear(&err);
    check_write_file(dir, "a.yaml", "type: series\nholder_height_mm: 0.5\n"
                                    "holders_mm: [10, 20, 50]\nwiring: per_segment\n"
                                    "segments: [{length_mm: 30}, {length_mm: 20, side: -1}]\n");
    if (check_true("holders load", core_actuator_load(&a, path, &err) == 0)) {
        check_true("glued offset on", a.has_holder_height && a.holder_height_m == 0.5e-3);
        check_true("three holders", a.n_holders == 3 && a.holders_mm[2] == 50.0);
        check_true("per-segment wiring", a.wiring == CORE_WIRING_PER_SEGMENT);
        core_actuator_free(&a);
    }
    check_write_file(dir, "a.yaml", "type: unimorph\n");
    core_actuator_load(&a, path, &err);
    check_true("absent: constant offset, continuous wire",
               !a.has_holder_height && !a.n_holders && a.wiring == CORE_WIRING_CONTINUOUS);
    check_true("set holder_height_mm", core_actuator_set_number(&a, "holder_height_mm", 0.7, &err) == 0);
    check_write_file(dir, "a.yaml", "type: unimorph\nholder_height_mm: 0.7\n");
    core_actuator_load(&b, path, &err);
    check_true("set = loaded", a.has_holder_height == b.has_holder_height &&
                               a.holder_height_m == b.holder_height_m);
    core_actuator_free(&a);
    core_actuator_free(&b);
    static const char *bad[][3] = {
        {"type: unimorph\nholders_mm: [10, 120]\n", "a.yaml:2", "beyond"},
        {"type: unimorph\nholders_mm: [20, 10]\n", "a.yaml:2", "increasing"},
        {"type: unimorph\nholder_height_mm: -0.1\n", "a.yaml:2", ">= 0"},
        {"type: unimorph\nwiring: parallel\n", "a.yaml:2", "continuous or per_segment"},
        {"type: unimorph\nwiring: per_segment\n", "a.yaml:2", "needs type series"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        check_write_file(dir, "a.yaml", bad[i][0]);
        core_error_clear(&err);
        int rc = core_actuator_load(&a, path, &err);
        char name[96];
        snprintf(name, sizeof name, "bad actuator %zu: status 2 naming %s and '%s'", i, bad[i][1],
                 bad[i][2]);
        if (!check_true(name, rc && err.status == CORE_EXIT_USAGE &&
                              strstr(err.message, bad[i][1]) && strstr(err.message, bad[i][2])))
            printf("     %s\n", err.message);
    }
    remove(path);
    rmdir(dir);
}

int main(void)
{
    test_loader();
    test_glued_uniform();
    test_glued_width_taper();
    test_glued_thickness_taper();
    test_glued_energy();
    test_dynamic_glued_uniform();
    test_dynamic_glued_taper();
    return check_exit_status();
}
