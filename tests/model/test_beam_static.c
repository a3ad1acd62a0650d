/* test_beam_static.c — the ch. 2 static unimorph (spec §1): closed form vs
 * the spec's Table 2.1 check values, closed form vs the shooting BVP, the
 * BVP vs the published large-deflection cantilever table and an independent
 * elliptic-integral elastica, and the M_fab fit on rendered markers. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Table 2.1 actuator of length L (spec §1.7). */
static void table21(core_actuator *a, double length_m)
{
    core_actuator_defaults(a, CORE_ACTUATOR_UNIMORPH);
    a->length_m = length_m;
    a->modulus_Pa = 200e9;
    a->width_m = 12.7e-3;
    a->thickness_m = 0.1016e-3;
    a->offset_m = 1.2192e-3;
    a->sma.E_sma_ch2_Pa = 70e9;
    a->sma.diameter_m = 0.1e-3;
    a->sma.prestrain = 0.0425;
    a->sma.wires = 2;
}

static void test_table21(void)
{
    /* spec §1.7: L, tip x, tip y (mm), tip angle (deg) */
    static const double rows[4][4] = {
        {66, 53.96, 32.24, 61.7}, {107, 60.33, 71.97, 100.1},
        {125, 54.65, 88.98, 116.9}, {135, 49.42, 97.49, 126.2}};
    for (int i = 0; i < 4; i++) {
        core_actuator a;
        table21(&a, rows[i][0] * 1e-3);
        model_static_unimorph st;
        model_static_unimorph_solve(&a, 0.0, &st);
        char name[96];
        snprintf(name, sizeof name, "L=%g mm tip x (mm)", rows[i][0]);
        check_near(name, st.tip_x_m * 1e3, rows[i][1], 0.05);
        snprintf(name, sizeof name, "L=%g mm tip y (mm)", rows[i][0]);
        check_near(name, st.tip_y_m * 1e3, rows[i][2], 0.05);
        snprintf(name, sizeof name, "L=%g mm tip angle (deg)", rows[i][0]);
        check_near(name, st.tip_theta_rad * 180 / M_PI, rows[i][3], 0.05);
        if (i == 0) {
            /* spec §1.7 derived values */
            check_near("EJ (N m^2)", st.EJ_Nm2, 2.2199e-4, 0.0001e-4);
            check_near("F_sma total (N)", st.force_total_N, 2.972, 0.001);
            check_near("stress (MPa)", st.stress_Pa * 1e-6, 189.2, 0.1);
            check_near("kappa (1/m)", st.kappa_per_m, 16.32, 0.01);
            check_near("wire geometric strain", st.wire_strain - a.sma.prestrain, -0.0199,
                       0.0001);
            check_near("unrecovered strain (2.23)", st.transf_strain, 0.0199, 0.0001);
            /* (2.25) itself: F = q E A (eps_pre - 2 F d^2/EJ) */
            double qEA = 2 * 70e9 * M_PI * 1e-8 / 4;
            check_near("(2.25) residual (N)",
                       st.force_total_N - qEA * (0.0425 - 2 * st.transf_strain), 0, 1e-12);
        }

        /* The full continuous-force BVP with the wire tension of (2.25). */
        model_bvp_load load;
        memset(&load, 0, sizeof load);
        load.wire_tension_N = st.force_total_N;
        load.wire_offset_m = a.offset_m;
        double s[11], x[11], y[11], th[11];
        for (int j = 0; j < 11; j++)
            s[j] = a.length_m * j / 10.0;
        model_bvp_solution sol;
        core_error err;
        core_error_clear(&err);
        int rc = model_beam_bvp_solve(a.length_m, st.EJ_Nm2, &load, 0, 11, s, x, y, th, &sol,
                                      &err);
        check_true("BVP converged", rc == 0);
        double worst = 0;
        for (int j = 0; j < 11; j++) {
            double xc, yc;
            model_beam_arc(st.kappa_per_m, s[j], &xc, &yc, NULL);
            double d = hypot(x[j] - xc, y[j] - yc);
            worst = d > worst ? d : worst;
        }
        snprintf(name, sizeof name, "L=%g mm BVP vs closed form, max |dr|/L", rows[i][0]);
        check_below(name, worst / a.length_m, 1e-6);
        core_actuator_free(&a);
    }
}

/* --- Independent reference: the elastica of a cantilever under a tip load
 * normal to the undeformed beam, in elliptic integrals (Bisshopp & Drucker
 * 1945): sqrt(alpha) = K(k) - F(phi1, k), k^2 = (1 + sin th0)/2,
 * sin phi1 = 1/(k sqrt 2); x_tip/L = sqrt(2 sin th0/alpha),
 * y_tip/L = (1/sqrt alpha) int_{phi1}^{pi/2} (2k^2 sin^2 phi - 1)/Delta dphi.
 * Integrals by composite Simpson (smooth integrands for k < 1). */
static double simpson(double a, double b, double k2, int kind)
{
    int n = 4000;
    double h = (b - a) / n, sum = 0;
    for (int i = 0; i <= n; i++) {
        double p = a + i * h, sp = sin(p), delta = sqrt(1 - k2 * sp * sp);
        double f = kind == 0 ? 1 / delta : (2 * k2 * sp * sp - 1) / delta;
        sum += f * (i == 0 || i == n ? 1 : (i % 2 ? 4 : 2));
    }
    return sum * h / 3;
}

static void elastica(double alpha, double *dv, double *dh)
{
    double lo = 0, hi = M_PI / 2 * (1 - 1e-12), th0 = 0, k2 = 0, phi1 = 0;
    for (int it = 0; it < 200; it++) {
        th0 = 0.5 * (lo + hi);
        k2 = (1 + sin(th0)) / 2;
        phi1 = asin(1 / sqrt(2 * k2));
        if (simpson(phi1, M_PI / 2, k2, 0) < sqrt(alpha))
            lo = th0;
        else
            hi = th0;
    }
    *dv = simpson(phi1, M_PI / 2, k2, 1) / sqrt(alpha);
    *dh = 1 - sqrt(2 * sin(th0) / alpha);
}

static void test_cantilever_table(void)
{
    /* Mattiasson (1981), Int. J. Numer. Meth. Eng. 17, Table 1 (elliptic-
     * integral solution of the cantilever under a tip load normal to the
     * undeformed beam; Bisshopp & Drucker 1945 give the same curve):
     * PL^2/EI, vertical and horizontal tip deflection over L. The values
     * were quoted in issue 7's brief from memory; all agree with the
     * independent elliptic-integral computation below to < 1e-5 except the
     * horizontal deflection at PL^2/EI = 10, quoted as 0.55660, where the
     * elastica gives 0.554996: the table's 0.55500 is used (a digit slip in
     * the quote; the vertical value 0.81061 of the same row matches). */
    static const double table[4][3] = {
        {1, 0.30172, 0.05643}, {2, 0.49346, 0.16064}, {5, 0.71379, 0.38763},
        {10, 0.81061, 0.55500}};
    double L = 0.1, EJ = 2.2e-4;
    for (int i = 0; i < 4; i++) {
        double alpha = table[i][0], dv_ref, dh_ref;
        elastica(alpha, &dv_ref, &dh_ref);
        model_bvp_load load;
        memset(&load, 0, sizeof load);
        load.tip_force_N[1] = alpha * EJ / (L * L);
        double s = L, x, y;
        model_bvp_solution sol;
        core_error err;
        core_error_clear(&err);
        int rc = model_beam_bvp_solve(L, EJ, &load, 0, 1, &s, &x, &y, NULL, &sol, &err);
        check_true("cantilever BVP converged", rc == 0);
        char name[96];
        printf("     PL2/EI=%g: BVP dv=%.6f dh=%.6f, elastica dv=%.6f dh=%.6f, "
               "continuation %d, Newton %ld\n", alpha, y / L, 1 - x / L, dv_ref, dh_ref,
               sol.continuation_steps, sol.newton_iterations);
        snprintf(name, sizeof name, "PL2/EI=%g elastica vs Mattiasson dv", alpha);
        check_near(name, dv_ref, table[i][1], 1e-4);
        snprintf(name, sizeof name, "PL2/EI=%g elastica vs Mattiasson dh", alpha);
        check_near(name, dh_ref, table[i][2], 1e-4);
        snprintf(name, sizeof name, "PL2/EI=%g BVP dv vs table", alpha);
        check_near(name, y / L, table[i][1], 1e-4);
        snprintf(name, sizeof name, "PL2/EI=%g BVP dh vs table", alpha);
        check_near(name, 1 - x / L, table[i][2], 1e-4);
        snprintf(name, sizeof name, "PL2/EI=%g BVP dv vs elastica", alpha);
        check_near(name, y / L, dv_ref, 1e-6);
        snprintf(name, sizeof name, "PL2/EI=%g BVP dh vs elastica", alpha);
        check_near(name, 1 - x / L, dh_ref, 1e-6);
    }
}

/* Markers rendered on a beam bent by a known tip moment (through the BVP, an
 * independent integrator), with deterministic 10 um noise, then fitted. */
static void test_fab_fit(void)
{
    core_actuator a;
    table21(&a, 0.107);
    double EJ = model_beam_EJ(a.modulus_Pa, a.width_m, a.thickness_m);
    static const double truths[3] = {2.0e-4, -5.0e-4, 1.5e-3}; /* N m */
    unsigned rng = 12345u;
    for (int t = 0; t < 3; t++) {
        model_bvp_load load;
        memset(&load, 0, sizeof load);
        load.tip_moment_Nm = truths[t];
        size_t n = a.n_markers;
        double s[32], x[32], y[32];
        for (size_t j = 0; j < n; j++)
            s[j] = a.markers_mm[j] * 1e-3;
        core_error err;
        core_error_clear(&err);
        model_beam_bvp_solve(a.length_m, EJ, &load, 0, n, s, x, y, NULL, NULL, &err);
        for (size_t j = 0; j < n; j++) {
            rng = rng * 1103515245u + 12345u;
            double u1 = (double)(rng >> 8) / 16777216.0 - 0.5;
            rng = rng * 1103515245u + 12345u;
            double u2 = (double)(rng >> 8) / 16777216.0 - 0.5;
            x[j] = x[j] * 1e3 + 0.02 * u1; /* mm, +-10 um */
            y[j] = y[j] * 1e3 + 0.02 * u2;
        }
        if (t == 2)
            x[3] = NAN; /* a missing marker is skipped */
        double m_fab = 0;
        int rc = model_static_fit_fab(&a, x, y, &m_fab, &err);
        char name[96];
        snprintf(name, sizeof name, "M_fab = %g N m recovered (relative error)", truths[t]);
        check_true("fit converged", rc == 0);
        check_below(name, fabs(m_fab / truths[t] - 1), 0.01);

        /* The Table 2.2 row: the deformed frame is rendered from the closed
         * form of M_sma + M_fab, so its error is the rendering noise only. */
        double dx[32], dy[32];
        model_static_predict(&a, truths[t], NULL, NULL, dx, dy);
        model_static_score sc;
        rc = model_static_compare(&a, x, y, dx, dy, &sc, &err);
        check_true("static compare ran", rc == 0);
        check_below("initial rms (mm) at noise level", sc.initial_rms_mm, 0.02);
        check_below("deformed rms (mm) small", sc.deformed_rms_mm, 0.05);
        check_true("percent = rms / L", fabs(sc.deformed_percent -
                                             sc.deformed_rms_mm / 107.0 * 100) < 1e-12);
    }
    core_error err;
    core_error_clear(&err);
    double nan_x[11], nan_y[11], m;
    for (int j = 0; j < 11; j++)
        nan_x[j] = nan_y[j] = NAN;
    check_true("no markers -> error", model_static_fit_fab(&a, nan_x, nan_y, &m, &err) != 0 &&
                                          err.status == CORE_EXIT_FAILURE);
    core_actuator_free(&a);
}

int main(void)
{
    test_table21();
    test_cantilever_table();
    test_fab_fit();
    return check_exit_status();
}
