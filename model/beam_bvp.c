/* beam_bvp.c — the full continuous-force static BVP (2.5)-(2.7), solved by
 * shooting: the reference for every other beam solver. */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct bvp {
    double L, EJ;
    model_bvp_load load; /* scaled by the continuation factor */
    size_t steps;
    double arm;  /* series wire: the offset of the segment being integrated */
    int side;    /* glued holders: the side of that segment (+1 without segments) */
    double slope; /* glued holders: h_s on the piece being integrated (t_s/2 times side) */
    int cut;     /* the composite section cut of §4.1 (series or glued holders) */
    /* discrete holders (§4.2): wire points 1..nw at arc lengths ws (the last at L, the
     * tip anchor), signed offsets wh; chord angles phi (the unknowns z[3..]); the
     * points P_0..P_nw of the last pass */
    size_t nw;
    double *ws, *wh, *P;
    const double *phi;
} bvp;

enum { BX, BY, BTH, BN1, BN2, BM, BL, BVP_STATES }; /* BL: wire length int |p_s| ds */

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

/* The index of the series segment that holds s (the last one extends to the tip). */
static size_t segment_index(const core_segment *segments, size_t n, double s_m)
{
    double end = 0.0;
    for (size_t i = 0; i + 1 < n; i++) {
        end += segments[i].length_m;
        if (s_m < end)
            return i;
    }
    return n ? n - 1 : 0;
}

double model_beam_segment_offset(const core_segment *segments, size_t n, double s_m)
{
    if (!n)
        return 0.0;
    const core_segment *g = &segments[segment_index(segments, n, s_m)];
    return g->side * g->offset_m;
}

/* Glued holders (§4.2 "Offset"): the offset magnitude t(s)/2 + holder height and
 * its right-hand slope t_s/2 (0 beyond the profile's ends). */
static double glued_offset(const model_wire_holders *w, const core_profile_point *profile,
                           size_t n, double s_m, double *slope)
{
    double t = w->thickness_m, t_s = 0.0, width;
    if (n) {
        model_beam_profile_at(profile, n, s_m, &width, &t);
        size_t k = 0;
        while (k + 2 < n && s_m >= profile[k + 1].s_m)
            k++;
        if (s_m >= profile[0].s_m && s_m < profile[n - 1].s_m)
            t_s = (profile[k + 1].thickness_m - profile[k].thickness_m) /
                  (profile[k + 1].s_m - profile[k].s_m);
    }
    if (slope)
        *slope = 0.5 * t_s;
    return 0.5 * t + w->holder_height_m;
}

void model_wire_holders_from_actuator(model_wire_holders *w, const core_actuator *a)
{
    memset(w, 0, sizeof *w);
    w->glued = a->has_holder_height;
    w->holder_height_m = a->holder_height_m;
    w->thickness_m = a->thickness_m;
    w->at_mm = a->n_holders ? a->holders_mm : NULL;
    w->n = a->n_holders;
}

double model_beam_wire_offset(const model_wire_holders *w, const core_profile_point *profile,
                              size_t n_profile, const core_segment *segments, size_t n_segments,
                              double offset_m, double s_m, double *slope)
{
    int side = n_segments ? segments[segment_index(segments, n_segments, s_m)].side : 1;
    if (w->glued) {
        double h_s, h = glued_offset(w, profile, n_profile, s_m, &h_s);
        if (slope)
            *slope = side * h_s;
        return side * h;
    }
    if (slope)
        *slope = 0.0;
    return n_segments ? model_beam_segment_offset(segments, n_segments, s_m) : offset_m;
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

/* The section cut with glued holders (§4.1): EJ (th_s - u0) = m~ + T h tau_a with
 * tau_a = (1 - h th_s)/sqrt((1 - h th_s)^2 + h_s^2) from p_s = R [1 - h u3, h_s]. tau_a
 * depends on th_s only through h_s^2 (~1e-7 for a taper): fixed-point iterates,
 * whose contraction factor is T h^2 h_s^2/EJ. */
static double cut_curvature(double m, double T, double h, double h_s, double EJ, double u0,
                            double *tau_a)
{
    double ta = 1.0, th_s = (m + T * h) / EJ + u0;
    for (int i = 0; i < 3 && h_s != 0.0; i++) {
        double c = 1.0 - h * th_s;
        ta = c / sqrt(c * c + h_s * h_s);
        th_s = (m + T * h * ta) / EJ + u0;
    }
    *tau_a = ta;
    return th_s;
}

/* (2.5) with the parallel wire (spec §1.3): the holders load the beam by
 * T th_s b, whose moment about the midline vanishes; m = EJ (th_s - u0).
 * With series segments or glued holders, the composite section cut of §4.1
 * instead: th_s = (m~ + T h(s) tau_a)/EJ + u0 and no wire force in n~. With
 * discrete holders no wire term at all: their point loads are the jumps of
 * holder_jump. dY[BL] = |p_s|, the wire's length per unit s (2.21a). */
static void bvp_rhs(const bvp *p, double s_m, const double *Y, double *dY)
{
    const model_bvp_load *l = &p->load;
    double c = cos(Y[BTH]), s = sin(Y[BTH]);
    double T = l->wire_tension_N, EJ = bvp_EJ(p, s_m);
    double T_beam = T; /* wire force carried in n (the (2.5) form) */
    double h = l->wire_offset_m, h_s = 0.0, th_s, tau_a = 1.0;
    if (p->nw) {
        T_beam = 0.0;
        th_s = Y[BM] / EJ + l->rest_curvature_per_m;
    } else if (p->cut) {
        T_beam = 0.0;
        h = p->arm;
        if (l->holders.glued) {
            h = p->side * glued_offset(&l->holders, l->profile, l->n_profile, s_m, NULL);
            h_s = p->slope;
        }
        th_s = cut_curvature(Y[BM], T, h, h_s, EJ, l->rest_curvature_per_m, &tau_a);
    } else {
        th_s = Y[BM] / EJ + l->rest_curvature_per_m; /* (2.11b) */
    }
    dY[BX] = c;  /* (2.11c) */
    dY[BY] = s;  /* (2.11d) */
    dY[BTH] = th_s;
    dY[BN1] = T_beam * th_s * s - l->line_load_N_per_m[0]; /* n_s = -T th_s b - f */
    dY[BN2] = -T_beam * th_s * c - l->line_load_N_per_m[1];
    dY[BM] = Y[BN1] * s - Y[BN2] * c; /* (2.11a): m_s = -r_s x n */
    dY[BL] = p->nw ? 0.0 : hypot(1.0 - h * th_s, h_s);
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

static void integrate_piece(bvp *p, double *Y, double s0, double s1)
{
    double len = s1 - s0;
    if (len <= 0.0)
        return;
    const model_bvp_load *l = &p->load;
    if (l->holders.glued) { /* the piece's side and slope, from its midpoint */
        double mid = 0.5 * (s0 + s1);
        p->side = l->n_segments ? l->segments[segment_index(l->segments, l->n_segments, mid)].side
                                : 1;
        glued_offset(&l->holders, l->profile, l->n_profile, mid, &p->slope);
        p->slope *= p->side;
    }
    size_t k = (size_t)ceil(len / (p->L / (double)p->steps) - 1e-9);
    if (k < 1)
        k = 1;
    for (size_t i = 0; i < k; i++)
        rk4_step(p, Y, s0 + len * (double)i / (double)k, len / (double)k);
}

/* Where the wire crosses the beam at holder point j (1..nw): P_j = r + h b. */
static void holder_point(const bvp *p, const double *Y, size_t j)
{
    p->P[2 * j] = Y[BX] - p->wh[j - 1] * sin(Y[BTH]);
    p->P[2 * j + 1] = Y[BY] + p->wh[j - 1] * cos(Y[BTH]);
}

/* The point load of holder j < nw (§4.2): F_j = T (e_j - e_{j-1}) at P_j, and the
 * jumps n(s_j+) = n(s_j-) - F_j, m(s_j+) = m(s_j-) - (h_j b_j x F_j) . k. */
static void holder_jump(const bvp *p, double *Y, size_t j)
{
    double T = p->load.wire_tension_N, h = p->wh[j - 1];
    double F1 = T * (cos(p->phi[j]) - cos(p->phi[j - 1]));
    double F2 = T * (sin(p->phi[j]) - sin(p->phi[j - 1]));
    holder_point(p, Y, j);
    Y[BN1] -= F1;
    Y[BN2] -= F2;
    Y[BM] -= h * (-sin(Y[BTH]) * F2 - cos(Y[BTH]) * F1);
}

/* Integrates from Y(s0) to Y(s1) in steps no longer than L/steps, in
 * pieces between the series segments' junctions (h(s) jumps there), the
 * profile's rows with glued holders (h_s jumps there) and the discrete
 * holders, whose loads are applied at every holder in (s0, s1] before the tip. */
static void integrate(bvp *p, double *Y, double s0, double s1)
{
    const model_bvp_load *l = &p->load;
    double end = 0.0;
    size_t nb = 0, j = 0, r = 0;
    while (s0 < s1) {
        double stop = s1;
        if (l->n_segments) { /* the segment holding s0 and its end */
            for (nb = 0, end = 0.0; nb < l->n_segments; nb++) {
                end = nb + 1 == l->n_segments ? s1 : end + l->segments[nb].length_m;
                if (end > s0)
                    break;
            }
            p->arm = l->segments[nb].side * l->segments[nb].offset_m;
            stop = end < s1 ? end : s1;
        }
        for (r = 0; l->holders.glued && r < l->n_profile; r++)
            if (l->profile[r].s_m > s0 && l->profile[r].s_m < stop)
                stop = l->profile[r].s_m;
        for (j = 1; j < p->nw; j++)
            if (p->ws[j - 1] > s0 && p->ws[j - 1] < stop)
                stop = p->ws[j - 1];
        integrate_piece(p, Y, s0, stop);
        for (j = 1; j < p->nw; j++)
            if (p->ws[j - 1] == stop)
                holder_jump(p, Y, j);
        s0 = stop;
    }
}

static void clamp_state(const bvp *p, const double *z, double *Y)
{
    memset(Y, 0, BVP_STATES * sizeof *Y); /* (2.7a-c) */
    Y[BN1] = z[0] * p->EJ / (p->L * p->L);
    Y[BN2] = z[1] * p->EJ / (p->L * p->L);
    Y[BM] = z[2] * p->EJ / p->L;
}

/* The wire's clamp anchor P_0 = r(0) + h(0) b(0) = (0, h(0)) (theta(0) = 0). */
static void clamp_anchor(const bvp *p)
{
    const model_bvp_load *l = &p->load;
    p->P[0] = 0.0;
    p->P[1] = model_beam_wire_offset(&l->holders, l->profile, l->n_profile, l->segments,
                                     l->n_segments, l->wire_offset_m, 0.0, NULL);
}

/* The free-tip conditions (2.7d-f), physical sign of the wire anchor. With
 * discrete holders, the tip anchor F_N = -T e_{N-1} at P_N (§4.2), and one
 * residual per chord: e_j must point along P_{j+1} - P_j (the sine of the
 * angle between them). */
static int bvp_residual(const double *z, double *r, void *user)
{
    bvp *p = user;
    double Y[BVP_STATES];
    clamp_state(p, z, Y);
    p->phi = z + 3;
    if (p->nw)
        clamp_anchor(p);
    integrate(p, Y, 0.0, p->L);
    /* The wire's tip anchor: -T a at offset d (the (2.5) form); nothing in
     * the composite cut, which the anchor is internal to. */
    const model_bvp_load *l = &p->load;
    double T = p->cut ? 0.0 : l->wire_tension_N;
    double fs = p->L * p->L / p->EJ, ms = p->L / p->EJ;
    double F[2] = {-T * cos(Y[BTH]), -T * sin(Y[BTH])}, M = T * l->wire_offset_m;
    if (p->nw) {
        double c = cos(Y[BTH]), s = sin(Y[BTH]), h = p->wh[p->nw - 1];
        T = l->wire_tension_N;
        F[0] = -T * cos(p->phi[p->nw - 1]);
        F[1] = -T * sin(p->phi[p->nw - 1]);
        M = h * (-s * F[1] - c * F[0]); /* (h_N b(L) x F_tip) . k */
        holder_point(p, Y, p->nw);
    }
    r[0] = (Y[BN1] - (l->tip_force_N[0] + F[0])) * fs;
    r[1] = (Y[BN2] - (l->tip_force_N[1] + F[1])) * fs;
    r[2] = (Y[BM] - (l->tip_moment_Nm + M)) * ms;
    int ok = isfinite(r[0]) && isfinite(r[1]) && isfinite(r[2]);
    for (size_t j = 0; j < p->nw; j++) {
        double dx = p->P[2 * j + 2] - p->P[2 * j], dy = p->P[2 * j + 3] - p->P[2 * j + 1];
        r[3 + j] = (cos(p->phi[j]) * dy - sin(p->phi[j]) * dx) / hypot(dx, dy);
        ok = ok && isfinite(r[3 + j]);
    }
    return ok ? 0 : 1;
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

/* Discrete holders on the straight beam: the chords between P_j = (s_j, h_j), and
 * the clamp reactions of their point loads, sum_j P_j x F_j. */
static void holders_guess(const bvp *p, double *z, double *n1, double *m)
{
    clamp_anchor(p);
    for (size_t j = 1; j <= p->nw; j++) {
        p->P[2 * j] = p->ws[j - 1];
        p->P[2 * j + 1] = p->wh[j - 1];
    }
    double T = p->load.wire_tension_N, *phi = z + 3;
    for (size_t j = 0; j < p->nw; j++)
        phi[j] = atan2(p->P[2 * j + 3] - p->P[2 * j + 1], p->P[2 * j + 2] - p->P[2 * j]);
    for (size_t j = 1; j <= p->nw; j++) {
        double next = j < p->nw ? phi[j] : 0.0, next_on = j < p->nw;
        double F1 = T * (next_on * cos(next) - cos(phi[j - 1]));
        double F2 = T * (next_on * sin(next) - sin(phi[j - 1]));
        *m += p->P[2 * j] * F2 - p->P[2 * j + 1] * F1;
    }
    *n1 -= T * cos(phi[0]);
}

/* Small-deflection guess: exact force balance for dead loads, the moment of
 * the straight beam. */
static void linear_guess(const bvp *p, double *z)
{
    const model_bvp_load *l = &p->load;
    double L = p->L;
    double T = p->cut || p->nw ? 0.0 : l->wire_tension_N;
    double n1 = l->tip_force_N[0] + l->line_load_N_per_m[0] * L - T;
    double n2 = l->tip_force_N[1] + l->line_load_N_per_m[1] * L;
    double m = l->tip_moment_Nm + T * l->wire_offset_m +
               l->tip_force_N[1] * L + l->line_load_N_per_m[1] * L * L / 2.0;
    if (p->nw)
        holders_guess(p, z, &n1, &m);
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
    for (size_t i = 0; l->holders.glued && i <= l->n_profile; i++)
        h = fmax(h, glued_offset(&l->holders, l->profile, l->n_profile,
                                 i < l->n_profile ? l->profile[i].s_m : L, NULL));
    double m = fabs(l->tip_moment_Nm) + fabs(l->wire_tension_N) * h;
    return 1.0 + f * L * L / p->EJ + m * L / p->EJ;
}

static int solve_with_continuation(bvp *p, const model_bvp_load *full, double *z,
                                   model_bvp_solution *sol)
{
    beam_newton nw;
    if (beam_newton_create(&nw, 3 + p->nw, bvp_residual, p, 0))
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

/* Discrete holders: the wire points 1..nw (the holders before the tip, then the
 * tip anchor at L) and their signed offsets. */
static int holders_setup(bvp *p, double length_m, core_error *err)
{
    const model_bvp_load *l = &p->load;
    const model_wire_holders *w = &l->holders;
    size_t n = w->n;
    for (size_t j = 0; j < n; j++)
        if (!(w->at_mm[j] > 0 && w->at_mm[j] * 1e-3 <= length_m * (1 + 1e-9)) ||
            (j && !(w->at_mm[j] > w->at_mm[j - 1])))
            return core_error_set(err, CORE_EXIT_USAGE, "beam BVP: holder %zu (%g mm) is not "
                                  "increasing within (0, %g] mm", j, w->at_mm[j], length_m * 1e3);
    int at_tip = fabs(w->at_mm[n - 1] * 1e-3 - length_m) <= 1e-9 * length_m;
    p->nw = at_tip ? n : n + 1;
    p->ws = malloc(p->nw * sizeof *p->ws);
    p->wh = malloc(p->nw * sizeof *p->wh);
    p->P = malloc(2 * (p->nw + 1) * sizeof *p->P);
    if (!p->ws || !p->wh || !p->P)
        return core_error_set(err, CORE_EXIT_FAILURE, "beam BVP: out of memory");
    for (size_t j = 0; j < p->nw; j++) {
        p->ws[j] = j + 1 == p->nw ? length_m : w->at_mm[j] * 1e-3;
        p->wh[j] = model_beam_wire_offset(w, l->profile, l->n_profile, l->segments,
                                          l->n_segments, l->wire_offset_m, p->ws[j], NULL);
    }
    return 0;
}

static int bvp_solve(bvp *p, const model_bvp_load *load, size_t n_points, const double *s_m,
                     double *x_m, double *y_m, double *theta_rad, model_bvp_solution *sol,
                     core_error *err)
{
    double length_m = p->L;
    if (load->holders.n && holders_setup(p, length_m, err))
        return -1;
    double *z = calloc(3 + p->nw, sizeof *z);
    if (!z)
        return core_error_set(err, CORE_EXIT_FAILURE, "beam BVP: out of memory");
    if (solve_with_continuation(p, load, z, sol)) {
        free(z);
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "beam BVP: shooting did not converge (tip force %g, %g N, "
                              "moment %g N m, wire %g N)", load->tip_force_N[0],
                              load->tip_force_N[1], load->tip_moment_Nm, load->wire_tension_N);
    }
    double Y[BVP_STATES], s = 0.0;
    clamp_state(p, z, Y);
    p->phi = z + 3;
    sol->clamp_force_N[0] = Y[BN1];
    sol->clamp_force_N[1] = Y[BN2];
    sol->clamp_moment_Nm = Y[BM];
    for (size_t i = 0; i < n_points; i++) {
        integrate(p, Y, s, s_m[i]);
        s = s_m[i] > s ? s_m[i] : s;
        x_m[i] = Y[BX];
        y_m[i] = Y[BY];
        if (theta_rad)
            theta_rad[i] = Y[BTH];
    }
    integrate(p, Y, s, length_m);
    sol->tip_x_m = Y[BX];
    sol->tip_y_m = Y[BY];
    sol->tip_theta_rad = Y[BTH];
    sol->wire_length_m = Y[BL];
    if (p->nw) { /* sum |P_{j+1} - P_j| over the converged chords */
        double r[3 + 64], *res = p->nw <= 64 ? r : malloc((3 + p->nw) * sizeof *res);
        if (res)
            bvp_residual(z, res, p);
        sol->wire_length_m = 0.0;
        for (size_t j = 0; res && j < p->nw; j++)
            sol->wire_length_m += hypot(p->P[2 * j + 2] - p->P[2 * j],
                                        p->P[2 * j + 3] - p->P[2 * j + 1]);
        if (res != r)
            free(res);
    }
    free(z);
    return 0;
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
    if (load->holders.glued && (!(load->holders.holder_height_m >= 0) ||
                                (!load->n_profile && !(load->holders.thickness_m > 0))))
        return core_error_set(err, CORE_EXIT_USAGE, "beam BVP: glued holders need a height >= 0 "
                              "and a thickness (profile or thickness_m)");
    bvp p;
    memset(&p, 0, sizeof p);
    p.L = length_m;
    p.EJ = EJ_Nm2;
    p.load = *load;
    p.steps = steps ? steps : 2000;
    p.side = 1;
    p.cut = !load->holders.n && (load->n_segments || load->holders.glued);
    model_bvp_solution local;
    if (!sol)
        sol = &local;
    memset(sol, 0, sizeof *sol);
    int rc = bvp_solve(&p, load, n_points, s_m, x_m, y_m, theta_rad, sol, err);
    free(p.ws);
    free(p.wh);
    free(p.P);
    return rc;
}
