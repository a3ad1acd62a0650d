/* beam_bvp.c — the full continuous-force static BVP (2.5)-(2.7), solved by
 * shooting: the reference for every other beam solver. */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <string.h>

typedef struct bvp {
    double L, EJ;
    model_bvp_load load; /* scaled by the continuation factor */
    size_t steps;
    double arm; /* series wire: the offset of the segment being integrated */
} bvp;

enum { BX, BY, BTH, BN1, BN2, BM, BVP_STATES };

void model_beam_profile_at(const core_profile_point *profile, size_t n, double s_m,
                           double *width_m, double *thickness_m)
{
    size_t k = 0;
    while (k + 2 < n && s_m > profile[k + 1].s_m)
        k++;
    double w = profile[0].width_m, t = profile[0].thickness_m;
    if (n > 1) {
        const core_profile_point *a = &profile[k], *b = &profile[k + 1];
        double f = b->s_m > a->s_m ? (s_m - a->s_m) / (b->s_m - a->s_m) : 0.0;
        f = f < 0 ? 0 : (f > 1 ? 1 : f);
        w = a->width_m + f * (b->width_m - a->width_m);
        t = a->thickness_m + f * (b->thickness_m - a->thickness_m);
    }
    *width_m = w;
    *thickness_m = t;
}

double model_beam_segment_offset(const core_segment *segments, size_t n, double s_m)
{
    double end = 0.0;
    for (size_t i = 0; i < n; i++) {
        end += segments[i].length_m;
        if (s_m < end || i + 1 == n)
            return segments[i].side * segments[i].offset_m;
    }
    return 0.0;
}

static double bvp_EJ(const bvp *p, double s)
{
    const model_bvp_load *l = &p->load;
    if (!l->n_profile)
        return p->EJ;
    double w, t;
    model_beam_profile_at(l->profile, l->n_profile, s, &w, &t);
    return model_beam_EJ(l->modulus_Pa, w, t); /* spec §4.2 */
}

/* (2.5) with the parallel wire (spec §1.3): the holders load the beam by
 * T th_s b, whose moment about the midline vanishes; m = EJ (th_s - u0).
 * With series segments, the composite section cut of §4.1 instead:
 * th_s = (m~ + T h(s))/EJ + u0 and no wire force in n~. */
static void bvp_rhs(const bvp *p, double s_m, const double *Y, double *dY)
{
    const model_bvp_load *l = &p->load;
    double c = cos(Y[BTH]), s = sin(Y[BTH]);
    double T = l->wire_tension_N, EJ = bvp_EJ(p, s_m);
    double T_beam = T; /* wire force carried in n (the (2.5) form) */
    double m_beam = Y[BM];
    if (l->n_segments) {
        T_beam = 0.0;
        m_beam += T * p->arm; /* §4.1 */
    }
    double th_s = m_beam / EJ + l->rest_curvature_per_m; /* (2.11b) */
    dY[BX] = c;  /* (2.11c) */
    dY[BY] = s;  /* (2.11d) */
    dY[BTH] = th_s;
    dY[BN1] = T_beam * th_s * s - l->line_load_N_per_m[0]; /* n_s = -T th_s b - f */
    dY[BN2] = -T_beam * th_s * c - l->line_load_N_per_m[1];
    dY[BM] = Y[BN1] * s - Y[BN2] * c; /* (2.11a): m_s = -r_s x n */
}

static void rk4_step(const bvp *p, double *Y, double s0, double h)
{
    double k1[BVP_STATES], k2[BVP_STATES], k3[BVP_STATES], k4[BVP_STATES], t[BVP_STATES];
    bvp_rhs(p, s0, Y, k1);
    for (int i = 0; i < BVP_STATES; i++)
        t[i] = Y[i] + 0.5 * h * k1[i];
    bvp_rhs(p, s0 + 0.5 * h, t, k2);
    for (int i = 0; i < BVP_STATES; i++)
        t[i] = Y[i] + 0.5 * h * k2[i];
    bvp_rhs(p, s0 + 0.5 * h, t, k3);
    for (int i = 0; i < BVP_STATES; i++)
        t[i] = Y[i] + h * k3[i];
    bvp_rhs(p, s0 + h, t, k4);
    for (int i = 0; i < BVP_STATES; i++)
        Y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static void integrate_piece(const bvp *p, double *Y, double s0, double s1);

/* Integrates from Y(s0) to Y(s1) in steps no longer than L/steps, in
 * pieces between the series segments' junctions (h(s) jumps there). */
static void integrate(bvp *p, double *Y, double s0, double s1)
{
    const model_bvp_load *l = &p->load;
    double end = 0.0;
    for (size_t i = 0; i < l->n_segments && s0 < s1; i++) {
        end = i + 1 == l->n_segments ? s1 : end + l->segments[i].length_m;
        if (end <= s0)
            continue;
        p->arm = l->segments[i].side * l->segments[i].offset_m;
        double stop = end < s1 ? end : s1;
        integrate_piece(p, Y, s0, stop);
        s0 = stop;
    }
    if (s0 < s1)
        integrate_piece(p, Y, s0, s1);
}

static void integrate_piece(const bvp *p, double *Y, double s0, double s1)
{
    double len = s1 - s0;
    if (len <= 0.0)
        return;
    size_t k = (size_t)ceil(len / (p->L / (double)p->steps) - 1e-9);
    if (k < 1)
        k = 1;
    for (size_t i = 0; i < k; i++)
        rk4_step(p, Y, s0 + len * (double)i / (double)k, len / (double)k);
}

static void clamp_state(const bvp *p, const double *z, double *Y)
{
    memset(Y, 0, BVP_STATES * sizeof *Y); /* (2.7a-c) */
    Y[BN1] = z[0] * p->EJ / (p->L * p->L);
    Y[BN2] = z[1] * p->EJ / (p->L * p->L);
    Y[BM] = z[2] * p->EJ / p->L;
}

/* The free-tip conditions (2.7d-f), physical sign of the wire anchor. */
static int bvp_residual(const double *z, double *r, void *user)
{
    bvp *p = user;
    double Y[BVP_STATES];
    clamp_state(p, z, Y);
    integrate(p, Y, 0.0, p->L);
    /* The wire's tip anchor: -T a at offset d (the (2.5) form); nothing in
     * the composite cut, which the anchor is internal to. */
    double T = p->load.n_segments ? 0.0 : p->load.wire_tension_N;
    double fs = p->L * p->L / p->EJ, ms = p->L / p->EJ;
    r[0] = (Y[BN1] - (p->load.tip_force_N[0] - T * cos(Y[BTH]))) * fs;
    r[1] = (Y[BN2] - (p->load.tip_force_N[1] - T * sin(Y[BTH]))) * fs;
    r[2] = (Y[BM] - (p->load.tip_moment_Nm + T * p->load.wire_offset_m)) * ms;
    return isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]) ? 0 : 1;
}

static void scale_load(const model_bvp_load *in, double f, model_bvp_load *out)
{
    *out = *in;
    out->tip_force_N[0] *= f;
    out->tip_force_N[1] *= f;
    out->tip_moment_Nm *= f;
    out->wire_tension_N *= f;
    out->line_load_N_per_m[0] *= f;
    out->line_load_N_per_m[1] *= f;
}

/* Small-deflection guess: exact force balance for dead loads, the moment of
 * the straight beam. */
static void linear_guess(const bvp *p, double *z)
{
    const model_bvp_load *l = &p->load;
    double L = p->L;
    double T = l->n_segments ? 0.0 : l->wire_tension_N;
    double n1 = l->tip_force_N[0] + l->line_load_N_per_m[0] * L - T;
    double n2 = l->tip_force_N[1] + l->line_load_N_per_m[1] * L;
    double m = l->tip_moment_Nm + T * l->wire_offset_m +
               l->tip_force_N[1] * L + l->line_load_N_per_m[1] * L * L / 2.0;
    z[0] = n1 * L * L / p->EJ;
    z[1] = n2 * L * L / p->EJ;
    z[2] = m * L / p->EJ;
}

/* Size of the scaled residuals' terms: round-off in n(L) and m(L) grows with
 * the loads, so the tolerance is relative to it. */
static double load_scale(const bvp *p)
{
    const model_bvp_load *l = &p->load;
    double L = p->L;
    double f = fabs(l->tip_force_N[0]) + fabs(l->tip_force_N[1]) + fabs(l->wire_tension_N) +
               (fabs(l->line_load_N_per_m[0]) + fabs(l->line_load_N_per_m[1])) * L;
    double h = fabs(l->wire_offset_m);
    for (size_t i = 0; i < l->n_segments; i++)
        h = fmax(h, fabs(l->segments[i].offset_m));
    double m = fabs(l->tip_moment_Nm) + fabs(l->wire_tension_N) * h;
    return 1.0 + f * L * L / p->EJ + m * L / p->EJ;
}

static int solve_with_continuation(bvp *p, const model_bvp_load *full, double *z,
                                   model_bvp_solution *sol)
{
    beam_newton nw;
    if (beam_newton_create(&nw, 3, bvp_residual, p, 0))
        return -1;
    int rc = -1;
    sol->newton_iterations = 0;
    for (int steps = 1; steps <= 64 && rc; steps *= 2) {
        rc = 0;
        for (int k = 1; k <= steps && !rc; k++) {
            scale_load(full, (double)k / steps, &p->load);
            if (k == 1)
                linear_guess(p, z);
            rc = beam_newton_solve(&nw, z, 1e-12 * load_scale(p));
            sol->newton_iterations += nw.iterations;
        }
        sol->continuation_steps = steps;
    }
    beam_newton_destroy(&nw);
    return rc;
}

int model_beam_bvp_solve(double length_m, double EJ_Nm2, const model_bvp_load *load,
                         size_t steps, size_t n_points, const double *s_m, double *x_m,
                         double *y_m, double *theta_rad, model_bvp_solution *sol,
                         core_error *err)
{
    if (!(length_m > 0.0) || !(EJ_Nm2 > 0.0))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "beam BVP: length and EJ must be positive (got %g m, %g N m^2)",
                              length_m, EJ_Nm2);
    for (size_t i = 0; i < n_points; i++)
        if (!(s_m[i] >= 0.0 && s_m[i] <= length_m * (1.0 + 1e-12)) ||
            (i && s_m[i] < s_m[i - 1]))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "beam BVP: output arc length %zu (%g m) is not ascending "
                                  "within [0, %g] m", i, s_m[i], length_m);
    for (size_t i = 0; i < load->n_profile; i++)
        if (!(load->profile[i].width_m > 0) || !(load->profile[i].thickness_m > 0) ||
            !(load->modulus_Pa > 0))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "beam BVP: profile row %zu needs positive width, thickness "
                                  "and modulus", i);
    bvp p = {length_m, EJ_Nm2, *load, steps ? steps : 2000, 0.0};
    model_bvp_solution local;
    if (!sol)
        sol = &local;
    memset(sol, 0, sizeof *sol);
    double z[3];
    if (solve_with_continuation(&p, load, z, sol))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "beam BVP: shooting did not converge (tip force %g, %g N, "
                              "moment %g N m, wire %g N)", load->tip_force_N[0],
                              load->tip_force_N[1], load->tip_moment_Nm, load->wire_tension_N);
    double Y[BVP_STATES], s = 0.0;
    clamp_state(&p, z, Y);
    sol->clamp_force_N[0] = Y[BN1];
    sol->clamp_force_N[1] = Y[BN2];
    sol->clamp_moment_Nm = Y[BM];
    for (size_t i = 0; i < n_points; i++) {
        integrate(&p, Y, s, s_m[i]);
        s = s_m[i] > s ? s_m[i] : s;
        x_m[i] = Y[BX];
        y_m[i] = Y[BY];
        if (theta_rad)
            theta_rad[i] = Y[BTH];
    }
    integrate(&p, Y, s, length_m);
    sol->tip_x_m = Y[BX];
    sol->tip_y_m = Y[BY];
    sol->tip_theta_rad = Y[BTH];
    return 0;
}
