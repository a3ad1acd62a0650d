/* test_beam_holders.c — how the wire is held (spec §4.1-4.2), in the static
 * BVP: glued holders whose offset follows the section, h(s) = t(s)/2 + holder
 * height, and discrete holders, checked against closed forms, a pointwise
 * solution, energy stationarity (finite differences of the wire length) and
 * the constant-offset models; the actuator.yaml keys. The dynamic unimorph
 * with holders: test_beam_holders_dynamic.c. */
#include "check.h"
#include "holders_bvp.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* EJ(s), h(s), h_s(s) of a load, evaluated independently of the solver. */
static void section(const model_bvp_load *l, double s, double *EJ, double *h, double *h_s)
{
    double w = W0, t = l->holders.thickness_m > 0 ? l->holders.thickness_m : T0, t_s = 0;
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

/* The wire offset of a load at s, evaluated independently of the solver. */
static double offset_at(const model_bvp_load *l, double s)
{
    double EJ, h, h_s;
    section(l, s, &EJ, &h, &h_s);
    return l->holders.glued ? h : l->wire_offset_m;
}

/* Total potential of a configuration theta_i (GRID + 1 samples on [0, L]) under a
 * constant wire tension T (the wire's potential is T l_run) and a dead tip force
 * F: int EJ/2 th_s^2 + T l_run - F . r(L), midpoint rule. l_run = int |p_s| ds for
 * a continuous wire (§4.1), sum |P_{j+1} - P_j| from the clamp anchor through the
 * holder points P_j = r(s_j) + h b(s_j) for discrete holders (§4.2; holders on
 * grid points, the last at L). */
static void potential(const model_bvp_load *l, const double *th, const double *F, double *part)
{
    double d = L_M / GRID, U = 0, lw = 0, chords = 0, x = 0, y = 0;
    double px = 0, py = offset_at(l, 0); /* the clamp anchor P_0 */
    size_t j = 0;
    for (int i = 0; i < GRID; i++) {
        double EJ, h, h_s, u = (th[i + 1] - th[i]) / d, tm = 0.5 * (th[i] + th[i + 1]);
        section(l, (i + 0.5) * d, &EJ, &h, &h_s);
        if (!l->holders.glued)
            h = l->wire_offset_m, h_s = 0;
        U += 0.5 * EJ * u * u * d;
        lw += hypot(1 - h * u, h_s) * d;
        x += cos(tm) * d;
        y += sin(tm) * d;
        if (j < l->holders.n && i + 1 == (int)lround(l->holders.at_mm[j] * 1e-3 / d)) {
            double hj = offset_at(l, (i + 1) * d);
            double qx = x - hj * sin(th[i + 1]), qy = y + hj * cos(th[i + 1]);
            chords += hypot(qx - px, qy - py);
            px = qx, py = qy;
            j++;
        }
    }
    part[0] = U;
    part[1] = l->wire_tension_N * (l->holders.n ? chords : lw);
    part[2] = -F[0] * x - F[1] * y;
}

/* Stationarity of the potential at the BVP's configuration: dPi/de along
 * theta + e phi by central differences, relative to the sum of the magnitudes
 * of its three terms (bending, wire, tip force). Returns the worst ratio over
 * two shapes phi. */
static double stationarity(const model_bvp_load *l, const double *th, const double *F)
{
    double *tp = malloc((GRID + 1) * sizeof *tp), worst = 0, e = 1e-5, d = L_M / GRID;
    for (int shape = 0; shape < 2; shape++) {
        double phi[GRID + 1], Pp[3], Pm[3];
        for (int i = 0; i <= GRID; i++) {
            double s = i * d / L_M;
            phi[i] = shape ? sin(1.5 * M_PI * s) : s * s;
        }
        for (int i = 0; i <= GRID; i++)
            tp[i] = th[i] + e * phi[i];
        potential(l, tp, F, Pp);
        for (int i = 0; i <= GRID; i++)
            tp[i] = th[i] - e * phi[i];
        potential(l, tp, F, Pm);
        double sum = 0, mag = 0;
        for (int k = 0; k < 3; k++) {
            double dk = (Pp[k] - Pm[k]) / (2 * e);
            sum += dk;
            mag += fabs(dk);
        }
        worst = fmax(worst, fabs(sum) / mag);
    }
    free(tp);
    return worst;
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

/* Thickness taper with a tip force, the wire held continuously or by holders
 * every 10 mm (n_holders = 10): the BVP is a stationary point of the potential
 * int EJ/2 th_s^2 + T l_run - F . r(L) (finite differences). */
static void glued_energy(size_t n_holders)
{
    model_bvp_load l = glued_load(TAPER, 2, 6.0);
    double at[10];
    for (size_t j = 0; j < 10; j++)
        at[j] = 10.0 * (double)(j + 1);
    l.holders.at_mm = at;
    l.holders.n = n_holders;
    l.tip_force_N[1] = -0.05;
    l.tip_force_N[0] = 0.02;
    static double s[GRID + 1], x[GRID + 1], y[GRID + 1], th[GRID + 1];
    for (int i = 0; i <= GRID; i++)
        s[i] = L_M * i / GRID;
    model_bvp_solution sol;
    char name[96];
    snprintf(name, sizeof name, "glued taper + tip force, %zu holders: solved", n_holders);
    if (!check_true(name, !solve(&l, model_beam_EJ(E_B, W0, 0.1e-3), GRID + 1, s, x, y, th, &sol)))
        return;
    double r = stationarity(&l, th, l.tip_force_N);
    printf("     glued + tip force, %zu holders: tip angle %.5f rad, stationarity %.2e\n",
           n_holders, sol.tip_theta_rad, r);
    snprintf(name, sizeof name, "glued taper + tip force, %zu holders: potential stationary",
             n_holders);
    check_below(name, r, 1e-6);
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

/* One holder at the tip: the wire is the straight chord from the clamp anchor
 * (0, h) to P = r(L) + h b(L), and the beam a column loaded by F = -T e at P (T
 * below the cantilever's buckling load pi^2 EJ/4L^2 = 0.055 N, a transverse tip
 * force for a large deflection). The clamp takes -T e + F_tip, the wire length
 * is |P - P_0|, and the configuration is a stationary point of
 * int EJ/2 th_s^2 + T |P - P_0| - F_tip . r(L) (finite differences). */
static void test_tip_holder(void)
{
    double at[1], T = 0.04, h = T0 / 2 + HOLDER, EJ = model_beam_EJ(E_B, W0, T0);
    model_bvp_load l = holders_load(at, 1, T);
    l.tip_force_N[1] = 0.02;
    static double s[GRID + 1], x[GRID + 1], y[GRID + 1], th[GRID + 1];
    for (int i = 0; i <= GRID; i++)
        s[i] = L_M * i / GRID;
    model_bvp_solution sol, cont;
    if (solve(&l, EJ, GRID + 1, s, x, y, th, &sol))
        return (void)check_true("tip holder solved", 0);
    double px = sol.tip_x_m - h * sin(sol.tip_theta_rad), py = sol.tip_y_m + h * cos(sol.tip_theta_rad);
    double chord = hypot(px, py - h), ex = px / chord, ey = (py - h) / chord;
    double r = stationarity(&l, th, l.tip_force_N);
    model_bvp_load c = l;
    memset(&c.holders, 0, sizeof c.holders);
    double tip;
    solve(&c, EJ, 1, &s[GRID], &tip, &tip, &tip, &cont);
    printf("     tip holder: tip angle %.5f rad (continuous wire %.5f), tip (%.3f, %.3f) mm, "
           "chord %.6f m, stationarity %.2e\n", sol.tip_theta_rad, cont.tip_theta_rad,
           sol.tip_x_m * 1e3, sol.tip_y_m * 1e3, sol.wire_length_m, r);
    check_near("tip holder: clamp force x = -T e_x (N)", sol.clamp_force_N[0], -T * ex, 1e-9);
    check_near("tip holder: clamp force y = -T e_y + F (N)", sol.clamp_force_N[1], -T * ey + 0.02,
               1e-9);
    check_near("tip holder: wire length = |P - P_0| (m)", sol.wire_length_m, chord, 1e-12);
    check_below("tip holder: potential stationary (relative)", r, 1e-6);
    /* the same beam as a plain elastica under the dead tip load -T e + F and its
     * moment (h b(L) x -T e) . k (the path checked against Mattiasson and the
     * elliptic integrals in test_beam_static) */
    model_bvp_load dead;
    memset(&dead, 0, sizeof dead);
    double ct = cos(sol.tip_theta_rad), sn = sin(sol.tip_theta_rad);
    dead.tip_force_N[0] = -T * ex;
    dead.tip_force_N[1] = -T * ey + 0.02;
    dead.tip_moment_Nm = h * (-sn * (-T * ey) - ct * (-T * ex));
    model_bvp_solution ds;
    double xd, yd, thd;
    solve(&dead, EJ, 1, &s[GRID], &xd, &yd, &thd, &ds);
    check_below("tip holder = elastica under its dead tip load (|dr|/L)",
                hypot(xd - sol.tip_x_m, yd - sol.tip_y_m) / L_M, 1e-10);
}

/* n holders every L/n converge to the continuous wire at the constant offset;
 * the rate is measured between successive doublings. */
static void test_holder_convergence(void)
{
    double EJ = model_beam_EJ(E_B, W0, T0), T = 3.0, s = L_M, x, y, th;
    model_bvp_load c = holders_load((double[1]){0}, 1, T);
    memset(&c.holders, 0, sizeof c.holders);
    model_bvp_solution cont, sol;
    solve(&c, EJ, 1, &s, &x, &y, &th, &cont);
    static double at[160];
    double err[6], lw[6];
    int ns[6] = {5, 10, 20, 40, 80, 160};
    for (int k = 0; k < 6; k++) {
        model_bvp_load l = holders_load(at, ns[k], T);
        if (solve(&l, EJ, 1, &s, &x, &y, &th, &sol))
            return (void)check_true("holders solved", 0);
        err[k] = hypot(sol.tip_x_m - cont.tip_x_m, sol.tip_y_m - cont.tip_y_m);
        lw[k] = fabs(sol.wire_length_m - cont.wire_length_m);
        printf("     %3d holders: tip (%.4f, %.4f) mm, angle %.3f deg (continuous %.3f), |dtip| "
               "%.3e mm, |dl_wire| %.2e mm%s\n", ns[k], sol.tip_x_m * 1e3, sol.tip_y_m * 1e3,
               sol.tip_theta_rad * 180 / M_PI, cont.tip_theta_rad * 180 / M_PI, err[k] * 1e3,
               lw[k] * 1e3, k ? "" : "");
    }
    for (int k = 3; k < 6; k++) { /* 5 -> 10 -> 20 are pre-asymptotic (2.8, 2.15) */
        char name[96];
        snprintf(name, sizeof name, "holders %d -> %d: tip error rate log2(e_n/e_2n)", ns[k - 1],
                 ns[k]);
        check_near(name, log2(err[k - 1] / err[k]), 2.0, 0.05);
        snprintf(name, sizeof name, "holders %d -> %d: wire length error rate", ns[k - 1], ns[k]);
        check_near(name, log2(lw[k - 1] / lw[k]), 2.0, 0.05);
    }
    check_below("160 holders: tip within 2.5e-4 L of the continuous wire", err[5] / L_M, 2.5e-4);
    /* The SMA sets the wire's length rather than its tension: at the continuous
     * wire's length, 10 holders (the seed's 10 mm) bend the strip less. */
    model_bvp_load l = holders_load(at, 10, T);
    double Ta = T, Tb = 0.8 * T, fa = 0, fb = 0;
    for (int it = 0; it < 30; it++) {
        l.wire_tension_N = it ? Tb : Ta;
        solve(&l, EJ, 1, &s, &x, &y, &th, &sol);
        double f = sol.wire_length_m - cont.wire_length_m;
        if (!it) {
            fa = f;
            continue;
        }
        fb = f;
        if (fabs(fb) < 1e-13)
            break;
        double Tn = Tb - fb * (Tb - Ta) / (fb - fa);
        Ta = Tb, fa = fb, Tb = Tn;
    }
    printf("     10 holders at the continuous wire's length %.6f m: T %.4f N (continuous %.1f), "
           "tip angle %.3f deg (continuous %.3f)\n", sol.wire_length_m, l.wire_tension_N, T,
           sol.tip_theta_rad * 180 / M_PI, cont.tip_theta_rad * 180 / M_PI);
    check_true("10 holders at equal wire length bend less", sol.tip_theta_rad < cont.tip_theta_rad);
}

int main(void)
{
    test_loader();
    test_glued_uniform();
    test_glued_width_taper();
    test_glued_thickness_taper();
    glued_energy(0);
    test_tip_holder();
    test_holder_convergence();
    glued_energy(10);
    return check_exit_status();
}
