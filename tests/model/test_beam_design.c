/* test_beam_design.c — the static answer for every design (simulate --static):
 * the closed form against the BVP, a constant profile against the uniform
 * strip, a taper against an independent quadrature of the pure-moment beam,
 * the settled dynamic model on a taper, the law on series and held wires. */
#include "check.h"
#include "heat_step.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The default unimorph (Table 2.1 constants, 100 mm). */
static void unimorph(core_actuator *a)
{
    core_actuator_defaults(a, CORE_ACTUATOR_UNIMORPH);
}

static double worst_marker(const core_actuator *a, const double *x0, const double *y0,
                           const double *x1, const double *y1)
{
    double w = 0;
    for (size_t j = 0; j < a->n_markers; j++)
        w = fmax(w, hypot(x1[j] - x0[j], y1[j] - y0[j]));
    return w;
}

static int solve(const core_actuator *a, const model_static_design_options *o, double *x,
                 double *y, model_static_design *d)
{
    core_error err;
    core_error_clear(&err);
    int rc = model_static_design_solve(a, o, x, y, d, &err);
    if (rc)
        printf("     %s\n", err.message);
    return rc;
}

/* Closed form (2.24)-(2.25) vs the BVP closed by the generalised law, and a
 * constant profile_mm vs the uniform strip. */
static void test_uniform(void)
{
    core_actuator a;
    unimorph(&a);
    model_static_design_options o;
    model_static_design_options_default(&o);
    double x0[64], y0[64], x1[64], y1[64];
    model_static_design cf, bvp;
    check_true("uniform unimorph: closed form applies", model_static_design_closed_form(&a, &o));
    int rc = solve(&a, &o, x0, y0, &cf);
    o.force_bvp = 1;
    rc |= solve(&a, &o, x1, y1, &bvp);
    if (check_true("uniform solved", !rc && cf.closed_form && !bvp.closed_form)) {
        printf("     uniform: tip (%.4f, %.4f) mm, T %.5f N; BVP %ld solves\n", cf.tip_x_m * 1e3,
               cf.tip_y_m * 1e3, cf.tension_N, bvp.bvp_solves);
        check_below("uniform: BVP vs closed form, markers (mm)",
                    worst_marker(&a, x0, y0, x1, y1), 1e-6);
        check_near("uniform: BVP vs closed form, tension (N)", bvp.tension_N, cf.tension_N,
                   1e-9);
    }
    core_profile_point flat[2] = {{0, a.width_m, a.thickness_m}, {a.length_m, a.width_m,
                                                                   a.thickness_m}};
    a.profile = flat;
    a.n_profile = 2;
    o.force_bvp = 0;
    check_true("constant profile: the BVP", !model_static_design_closed_form(&a, &o));
    if (check_true("constant profile solved", !solve(&a, &o, x1, y1, &bvp)))
        check_below("constant profile_mm = uniform strip, markers (mm)",
                    worst_marker(&a, x0, y0, x1, y1), 1e-6);
    a.profile = NULL;
    a.n_profile = 0;
    core_actuator_free(&a);
}

/* A thickness taper with a continuous wire at a constant offset is a pure
 * moment beam (spec §4.2 closed-form check): theta(s) = T h int ds/EJ,
 * l = L - h theta(L), so the law gives T = k eps_pre / (1 + 2 k h^2 C/L)
 * with C = int_0^L ds/EJ. Reference by Simpson quadrature on 20000 panels. */
static void test_taper_quadrature(void)
{
    core_actuator a;
    unimorph(&a);
    core_profile_point taper[2] = {{0, a.width_m, 0.2e-3}, {a.length_m, a.width_m, 0.1e-3}};
    a.profile = taper;
    a.n_profile = 2;
    model_static_design_options o;
    model_static_design_options_default(&o);
    double x[64], y[64];
    model_static_design d;
    if (!check_true("taper solved", !solve(&a, &o, x, y, &d)))
        return core_actuator_free(&a);
    const size_t N = 20000;
    double L = a.length_m, h = a.offset_m, ds = L / N;
    double k = a.sma.wires * a.sma.E_sma_ch2_Pa * M_PI * a.sma.diameter_m * a.sma.diameter_m / 4;
    /* invEJ and its running integral C(s) on the grid; then theta, x, y by Simpson */
    static double C[20001];
    C[0] = 0;
    for (size_t i = 0; i < N; i++) {
        double s0 = i * ds, s1 = s0 + ds, sm = s0 + ds / 2;
        double f[3];
        double ss[3] = {s0, sm, s1};
        for (int q = 0; q < 3; q++) {
            double t = 0.2e-3 - 0.1e-3 * ss[q] / L;
            f[q] = 12.0 / (a.modulus_Pa * a.width_m * t * t * t);
        }
        C[i + 1] = C[i] + ds / 6 * (f[0] + 4 * f[1] + f[2]);
    }
    double T = k * a.sma.prestrain / (1 + 2 * k * h * h * C[N] / L);
    double xt = 0, yt = 0;
    for (size_t i = 0; i + 2 <= N; i += 2) {
        double w0 = T * h * C[i], w1 = T * h * C[i + 1], w2 = T * h * C[i + 2];
        xt += ds / 3 * (cos(w0) + 4 * cos(w1) + cos(w2));
        yt += ds / 3 * (sin(w0) + 4 * sin(w1) + sin(w2));
    }
    printf("     taper (ch. 2 law): tip (%.4f, %.4f) mm, reference (%.4f, %.4f) mm, T %.6f / "
           "%.6f N, %ld BVP solves\n", d.tip_x_m * 1e3, d.tip_y_m * 1e3, xt * 1e3, yt * 1e3,
           d.tension_N, T, d.bvp_solves);
    check_near("taper: tension vs quadrature (N)", d.tension_N, T, 1e-7 * T);
    check_below("taper: tip vs quadrature (mm)", hypot(d.tip_x_m - xt, d.tip_y_m - yt) * 1e3,
                1e-5);
    a.profile = NULL;
    a.n_profile = 0;
    core_actuator_free(&a);
}

/* The dynamic model heated to a steady state on a taper (198 mA for 30 s,
 * sigma0 = 10 MPa): the static AUSTENITE law at the run's settled xi and
 * sigma0 puts the tip at the settled tip. */
static void test_taper_vs_dynamic(void)
{
    core_actuator a;
    unimorph(&a);
    core_profile_point taper[2] = {{0, a.width_m, 0.2e-3}, {a.length_m, a.width_m, 0.1e-3}};
    a.profile = taper;
    a.n_profile = 2;
    double times[2] = {0.0, 30.0};
    model_unimorph_result *res = heat_step(&a, times, 2, 101);
    if (check_true("taper dynamic run", res != NULL)) {
        model_static_design_options o;
        model_static_design_options_default(&o);
        o.law = MODEL_STATIC_AUSTENITE;
        o.sigma0_Pa = 10e6;
        o.xi = res->sma->xi[1];
        double x[64], y[64];
        model_static_design d;
        if (check_true("taper static (austenite) solved", !solve(&a, &o, x, y, &d))) {
            double dt = hypot(d.tip_x_m * 1e3 - res->tip_x_mm[1],
                              d.tip_y_m * 1e3 - res->tip_y_mm[1]);
            printf("     taper settled at 30 s: xi %.3g, sigma %.2f MPa, tip (%.4f, %.4f) mm; "
                   "static (%.4f, %.4f) mm, |d| %.2g mm\n", o.xi, res->sma->stress_Pa[1] * 1e-6,
                   res->tip_x_mm[1], res->tip_y_mm[1], d.tip_x_m * 1e3, d.tip_y_m * 1e3, dt);
            check_below("taper: static tip vs the dynamic model's settled tip (mm)", dt, 0.01);
            o.xi = 0;
            solve(&a, &o, x, y, &d);
            printf("     fully austenite (xi = 0) instead: |d| %.2g mm\n",
                   hypot(d.tip_x_m * 1e3 - res->tip_x_mm[1], d.tip_y_m * 1e3 - res->tip_y_mm[1]));
        }
    }
    model_unimorph_result_destroy(res);
    a.profile = NULL;
    a.n_profile = 0;
    core_actuator_free(&a);
}

/* Series: an S of two equal opposite halves at the same offset; each half
 * shortens the wire by h theta(L/2) as a uniform strip's half would, so the
 * tension is the uniform closed form's, each half an arc of kappa = T h/EJ,
 * the tip at twice the first arc's end and parallel to the clamp. Discrete holders: the returned tension
 * satisfies the ch. 2 law at the returned chord length (straight length L). */
static void test_series_and_holders(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_SERIES);
    core_segment seg[2] = {{0.05, a.offset_m, 1}, {0.05, a.offset_m, -1}};
    a.segments = seg;
    a.n_segments = 2;
    model_static_design_options o;
    model_static_design_options_default(&o);
    double k = a.sma.wires * a.sma.E_sma_ch2_Pa * M_PI * a.sma.diameter_m * a.sma.diameter_m / 4;
    double x[64], y[64];
    model_static_design d;
    if (check_true("series solved", !solve(&a, &o, x, y, &d))) {
        model_static_unimorph st;
        model_static_unimorph_solve(&a, 0.0, &st);
        double ax, ay;
        model_beam_arc(st.kappa_per_m, a.length_m / 2, &ax, &ay, NULL);
        printf("     S series: tip (%.4f, %.4f) mm, %.2g deg, T %.6f N (closed form: 2 x (%.4f, "
               "%.4f) mm, %.6f N)\n", d.tip_x_m * 1e3, d.tip_y_m * 1e3,
               d.tip_theta_rad * 180 / M_PI, d.tension_N, ax * 1e3, ay * 1e3, st.force_total_N);
        check_near("S series: tension = uniform closed form (N)", d.tension_N, st.force_total_N,
                   1e-8);
        check_below("S series: tip vs two mirrored arcs (mm)",
                    hypot(d.tip_x_m - 2 * ax, d.tip_y_m - 2 * ay) * 1e3, 1e-6);
        check_below("S series: tip angle (deg)", fabs(d.tip_theta_rad) * 180 / M_PI, 1e-9);
    }
    a.wiring = CORE_WIRING_PER_SEGMENT;
    core_error err;
    core_error_clear(&err);
    check_true("per_segment refused with status 2",
               model_static_design_solve(&a, &o, x, y, &d, &err) && err.status == CORE_EXIT_USAGE);
    a.segments = NULL;
    a.n_segments = 0;
    core_actuator_free(&a);
    unimorph(&a);
    double at[10];
    for (int j = 0; j < 10; j++)
        at[j] = 10.0 * (j + 1);
    a.holders_mm = at;
    a.n_holders = 10;
    if (check_true("holders solved", !solve(&a, &o, x, y, &d))) {
        double law = k * (a.sma.prestrain + 2 * (d.wire_length_m - a.length_m) / a.length_m);
        printf("     10 holders: tip angle %.2f deg, T %.4f N\n", d.tip_theta_rad * 180 / M_PI,
               d.tension_N);
        check_near("holders: tension = law at the chord length (N)", d.tension_N, law, 1e-8);
    }
    a.holders_mm = NULL;
    a.n_holders = 0;
    core_actuator_free(&a);
}

/* Gravity (the beam hanging from its clamp, g along +x): with no mass it is
 * the closed form; a tip payload pulls the bent beam back toward the
 * vertical, so the tip angle drops and the wire tension (less shortening)
 * rises. */
static void test_gravity(void)
{
    core_actuator a;
    unimorph(&a);
    model_static_design_options o;
    model_static_design_options_default(&o);
    double x0[64], y0[64], x1[64], y1[64];
    model_static_design cf, massless, loaded;
    int rc = solve(&a, &o, x0, y0, &cf);
    a.gravity = 1;
    double rho = a.density_kg_m3;
    a.density_kg_m3 = 0;
    check_true("gravity: the BVP", !model_static_design_closed_form(&a, &o));
    rc |= solve(&a, &o, x1, y1, &massless);
    if (check_true("gravity, massless: solved", !rc && !massless.closed_form))
        check_below("gravity on a massless beam = closed form, markers (mm)",
                    worst_marker(&a, x0, y0, x1, y1), 1e-6);
    a.density_kg_m3 = rho;
    a.payload_kg = 0.005;
    if (check_true("gravity, 5 g payload: solved", !solve(&a, &o, x1, y1, &loaded))) {
        printf("     5 g payload under gravity: tip angle %.2f deg (none: %.2f), T %.4f N "
               "(%.4f)\n", loaded.tip_theta_rad * 180 / M_PI, cf.tip_theta_rad * 180 / M_PI,
               loaded.tension_N, cf.tension_N);
        check_true("payload: smaller tip angle, larger tension",
                   loaded.tip_theta_rad < cf.tip_theta_rad && loaded.tension_N > cf.tension_N);
    }
    core_actuator_free(&a);
}

int main(void)
{
    test_gravity();
    test_uniform();
    test_taper_quadrature();
    test_taper_vs_dynamic();
    test_series_and_holders();
    return check_exit_status();
}
