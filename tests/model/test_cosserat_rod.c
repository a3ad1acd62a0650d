/* test_cosserat_rod.c — the dynamic planar Cosserat rod alone (no SMA):
 * free vibration against Euler-Bernoulli, and the static limit against the
 * ch. 2 closed form and the shooting BVP. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void seed_rod(model_cosserat_params *p, size_t nodes)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH); /* 100 mm, 12.7 x 0.102 mm steel */
    model_cosserat_params_from_actuator(p, &a);
    p->nodes = nodes;
    core_actuator_free(&a);
}

/* Released from a small static tip deflection: the period of the tip's
 * oscillation from its upward zero crossings. */
static double free_vibration_hz(size_t nodes, double dt, double alpha)
{
    model_cosserat_params p;
    seed_rod(&p, nodes);
    p.damping_Nm2s = 0.0;
    p.alpha_B = alpha;
    core_error err;
    core_error_clear(&err);
    model_cosserat *r = model_cosserat_create(&p, dt, &err);
    double L = p.length_m;
    double P = 3 * p.EJ_Nm2 * 0.3e-3 / (L * L * L); /* 0.3 mm static tip deflection */
    double f0[2] = {0, P}, zero[2] = {0, 0};
    if (model_cosserat_solve_static(r, f0, 0, &err))
        printf("static: %s\n", err.message);
    double y_prev, t = 0, first = NAN, last = NAN;
    int crossings = 0;
    model_cosserat_point(r, L, NULL, &y_prev, NULL);
    double y_mean = 0; /* oscillation about the unloaded straight beam */
    for (int i = 0; i < (int)(0.75 / dt); i++) {
        if (model_cosserat_step(r, zero, 0, &err)) {
            printf("step: %s\n", err.message);
            break;
        }
        t += dt;
        double y;
        model_cosserat_point(r, L, NULL, &y, NULL);
        if (y_prev < y_mean && y >= y_mean) {
            double tc = t - dt * (y - y_mean) / (y - y_prev);
            if (!crossings)
                first = tc;
            last = tc;
            crossings++;
        }
        y_prev = y;
    }
    model_cosserat_destroy(r);
    return crossings > 1 ? (crossings - 1) / (last - first) : NAN;
}

static void test_free_vibration(void)
{
    model_cosserat_params p;
    seed_rod(&p, 51);
    double L = p.length_m;
    double f_eb = 1.8751 * 1.8751 / (2 * M_PI) * sqrt(p.EJ_Nm2 / (p.rhoA_kg_m * L * L * L * L));
    printf("     Euler-Bernoulli f1 = %.4f Hz\n", f_eb);
    /* N = 51 and dt = 1 ms (~120 steps per period): coarse enough to stay
     * fast under ASan, fine enough for 1 % (the spatial error is O(ds^2)). */
    double f = free_vibration_hz(51, 1e-3, -0.2);
    check_below("f1 (BDF-alpha -0.2, N=51, dt=1 ms) relative error", fabs(f / f_eb - 1), 0.01);
    printf("     f1 = %.4f Hz\n", f);
    double ft = free_vibration_hz(51, 1e-3, -0.5);
    check_below("f1 (trapezoidal alpha -0.5, N=51, dt=1 ms) relative error",
                fabs(ft / f_eb - 1), 0.01);
    printf("     f1 = %.4f Hz\n", ft);
}

/* Static limit: a constant tip moment (and a tip force) applied at t = 0 to
 * the straight damped rod; after the transient the shape must be the
 * closed-form arc / the BVP's elastica. */
static void test_static_limit(void)
{
    model_cosserat_params p;
    seed_rod(&p, 101);
    double L = p.length_m, EJ = p.EJ_Nm2;
    core_error err;
    core_error_clear(&err);
    for (int c = 0; c < 2; c++) {
        double M = 1.2 * EJ / L; /* theta(L) = 1.2 rad */
        double F[2] = {0, c ? 0.6 * EJ / (L * L) : 0};
        model_cosserat *r = model_cosserat_create(&p, 0.05, &err);
        double zero[2] = {0, 0};
        model_cosserat_solve_static(r, zero, 0, &err);
        for (int i = 0; i < 100; i++) /* 5 s = 100 x B_k/K_k */
            model_cosserat_step(r, F, M, &err);
        model_bvp_load load;
        memset(&load, 0, sizeof load);
        load.tip_moment_Nm = M;
        load.tip_force_N[1] = F[1];
        double s[11], xb[11], yb[11];
        for (int j = 0; j < 11; j++)
            s[j] = L * j / 10.0;
        model_beam_bvp_solve(L, EJ, &load, 0, 11, s, xb, yb, NULL, NULL, &err);
        double worst = 0, worst_arc = 0;
        for (int j = 0; j < 11; j++) {
            double x, y, xa, ya;
            model_cosserat_point(r, s[j], &x, &y, NULL);
            model_beam_arc(M / EJ, s[j], &xa, &ya, NULL);
            worst = fmax(worst, hypot(x - xb[j], y - yb[j]));
            worst_arc = fmax(worst_arc, hypot(x - xa, y - ya));
        }
        if (!c)
            check_below("static limit, tip moment: max |r - arc (2.16)| (mm)", worst_arc * 1e3,
                        0.005);
        check_below(c ? "static limit, moment + force: max |r - BVP| (mm)"
                      : "static limit, tip moment: max |r - BVP| (mm)",
                    worst * 1e3, 0.005);
        model_cosserat_destroy(r);
    }
}

/* A horizontal cantilever (gravity along -y) under its own weight and a
 * tip payload: the rod's static solve against the shooting BVP with the
 * same line load and tip force. */
static void test_weight_and_payload(void)
{
    model_cosserat_params p;
    seed_rod(&p, 101);
    p.gravity_m_s2[1] = -9.81;
    p.payload_kg = 0.005; /* PL^2/EJ = 2.2: large deflection */
    core_error err;
    core_error_clear(&err);
    model_cosserat *r = model_cosserat_create(&p, 0.05, &err);
    double zero[2] = {0, 0};
    check_true("static under weight + payload", model_cosserat_solve_static(r, zero, 0, &err) == 0);
    model_bvp_load load;
    memset(&load, 0, sizeof load);
    load.line_load_N_per_m[1] = -p.rhoA_kg_m * 9.81;
    load.tip_force_N[1] = -p.payload_kg * 9.81;
    double L = p.length_m, s[11], xb[11], yb[11];
    for (int j = 0; j < 11; j++)
        s[j] = L * j / 10.0;
    model_beam_bvp_solve(L, p.EJ_Nm2, &load, 0, 11, s, xb, yb, NULL, NULL, &err);
    double worst = 0;
    for (int j = 0; j < 11; j++) {
        double x, y;
        model_cosserat_point(r, s[j], &x, &y, NULL);
        worst = fmax(worst, hypot(x - xb[j], y - yb[j]));
    }
    printf("     weight + 5 g payload: BVP tip (%.3f, %.3f) mm\n", xb[10] * 1e3, yb[10] * 1e3);
    check_below("weight + payload: max |r - BVP| (mm)", worst * 1e3, 0.005);
    model_cosserat_destroy(r);
}

/* Cantilever with a tip point mass M = mu rho A L: the exact first root of
 * 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0 (bisection). */
static double tip_mass_beta(double mu)
{
    double lo = 0.3, hi = 1.8751;
    for (int i = 0; i < 200; i++) {
        double b = 0.5 * (lo + hi);
        double f = 1 + cos(b) * cosh(b) + mu * b * (cos(b) * sinh(b) - sin(b) * cosh(b));
        double flo = 1 + cos(lo) * cosh(lo) + mu * lo * (cos(lo) * sinh(lo) - sin(lo) * cosh(lo));
        if ((f > 0) == (flo > 0))
            lo = b;
        else
            hi = b;
    }
    return 0.5 * (lo + hi);
}

static void test_payload_vibration(void)
{
    model_cosserat_params p;
    seed_rod(&p, 51);
    p.damping_Nm2s = 0.0;
    double mu = 5.0, L = p.length_m;
    p.payload_kg = mu * p.rhoA_kg_m * L;
    double beta = tip_mass_beta(mu);
    double f_ref = beta * beta / (2 * M_PI * L * L) * sqrt(p.EJ_Nm2 / p.rhoA_kg_m);
    core_error err;
    core_error_clear(&err);
    double dt = 2e-3;
    model_cosserat *r = model_cosserat_create(&p, dt, &err);
    double P = 3 * p.EJ_Nm2 * 0.3e-3 / (L * L * L), f0[2] = {0, P}, zero[2] = {0, 0};
    model_cosserat_solve_static(r, f0, 0, &err);
    double y_prev, t = 0, first = NAN, last = NAN;
    int crossings = 0;
    model_cosserat_point(r, L, NULL, &y_prev, NULL);
    for (int i = 0; i < (int)(1.5 / dt); i++) {
        if (model_cosserat_step(r, zero, 0, &err))
            break;
        t += dt;
        double y;
        model_cosserat_point(r, L, NULL, &y, NULL);
        if (y_prev < 0 && y >= 0) {
            double tc = t - dt * y / (y - y_prev);
            first = crossings ? first : tc;
            last = tc;
            crossings++;
        }
        y_prev = y;
    }
    double f = crossings > 1 ? (crossings - 1) / (last - first) : NAN;
    printf("     tip mass %.2f g (5 x beam): f1 = %.4f Hz, exact %.4f Hz (beta %.5f)\n",
           p.payload_kg * 1e3, f, f_ref, beta);
    check_below("f1 with tip payload, relative error", fabs(f / f_ref - 1), 0.01);
    model_cosserat_destroy(r);
}

int main(void)
{
    test_free_vibration();
    test_static_limit();
    test_weight_and_payload();
    test_payload_vibration();
    return check_exit_status();
}
