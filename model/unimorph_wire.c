/* unimorph_wire.c — the SMA wire's path along the unimorph and its loads on
 * the rod (spec §2.13, §4.1-4.3): the wire's section, its run length (one
 * offset, a series wire, per-segment groups, glued or discrete holders), the
 * tip moment (3.46), the section-cut tensions and the holder chords. */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>

double unimorph_wire_area(const unimorph *u, double eps)
{
    double d = u->d0 * (1.0 - u->sp.mat.nu_P * eps); /* d = d0 (1 - nu_P eps) */
    return M_PI * d * d / 4.0;
}

/* The run length along glued holders (§4.1): l_run = int |p_s| ds with
 * p_s = R [1 - h u3, h_s], piece by piece as sqrt((ds - h d theta)^2 + (h_s ds)^2),
 * the midpoint rule in h of int h d theta (exact for a constant h), over the
 * pieces inside [s0, s1]. */
static double glued_run_length(const unimorph *u, double s0, double s1)
{
    double l = 0.0, th0 = 0.0;
    size_t i = 0;
    while (i < u->n_piece && u->piece_s[i + 1] <= s0 + 1e-12)
        i++;
    if (i < u->n_piece)
        th0 = cosserat_theta_at(u->rod, u->piece_s[i]);
    for (; i < u->n_piece && u->piece_s[i] < s1 - 1e-12; i++) {
        double ds = u->piece_s[i + 1] - u->piece_s[i];
        double th1 = cosserat_theta_at(u->rod, u->piece_s[i + 1]);
        l += hypot(ds - u->piece_h[i] * (th1 - th0), u->piece_hs[i] * ds);
        th0 = th1;
    }
    return l;
}

/* The pieces of glued_run_length: the nodes and the segment junctions. */
int unimorph_glued_pieces(unimorph *u, const model_cosserat_params *cp)
{
    size_t nodes = cp->nodes, cap = nodes + u->n_seg + 1;
    u->piece_s = malloc(cap * sizeof *u->piece_s);
    u->piece_h = malloc(cap * sizeof *u->piece_h);
    u->piece_hs = malloc(cap * sizeof *u->piece_hs);
    if (!u->piece_s || !u->piece_h || !u->piece_hs)
        return -1;
    double ds = u->lb / (double)(nodes - 1), end = 0.0;
    size_t n = 0, k = 0;
    for (size_t i = 0; i + 1 < u->n_seg; i++) {
        end += u->seg[i].length_m;
        for (; k < nodes && ds * (double)k < end - 1e-9 * ds; k++)
            u->piece_s[n++] = ds * (double)k;
        if (!(k < nodes && fabs(ds * (double)k - end) <= 1e-9 * ds))
            u->piece_s[n++] = end; /* a junction between nodes */
    }
    for (; k < nodes; k++)
        u->piece_s[n++] = ds * (double)k;
    u->piece_s[n - 1] = u->lb;
    u->n_piece = n - 1;
    for (size_t i = 0; i < u->n_piece; i++) {
        double mid = 0.5 * (u->piece_s[i] + u->piece_s[i + 1]);
        u->piece_h[i] = model_beam_wire_offset(&cp->holders, cp->profile, cp->n_profile,
                                               u->seg, u->n_seg, u->h, mid, &u->piece_hs[i]);
    }
    return 0;
}

/* The run length of wire group g (§2.13): l_b - h theta(L) for one group at
 * constant offset; for a continuous series wire l_b - sum_k h_k (theta(end_k) -
 * theta(start_k)) (spec §4.3; the constant crossing length is left out, it
 * only shifts l0); a per-segment group (s1 - s0) - h (theta(s1) - theta(s0));
 * along glued holders glued_run_length. */
double unimorph_wire_run_length(const unimorph *u, const wire_group *g, double tip_theta)
{
    if (u->nh) { /* discrete holders: the chords sum |P_{j+1} - P_j| (§4.2) */
        const double *P = u->rod->hP;
        double l = 0.0;
        for (size_t j = 0; j < u->nh; j++)
            l += hypot(P[2 * j + 2] - P[2 * j], P[2 * j + 3] - P[2 * j + 1]);
        return l;
    }
    if (u->n_piece)
        return glued_run_length(u, g->s0, g->s1);
    if (u->per_segment) {
        double th0 = cosserat_theta_at(u->rod, g->s0), th1 = cosserat_theta_at(u->rod, g->s1);
        return (g->s1 - g->s0) - g->h * (th1 - th0);
    }
    if (!u->n_seg)
        return u->lb - u->h * tip_theta;
    double l = u->lb, s0 = 0.0, th0 = 0.0;
    for (size_t i = 0; i < u->n_seg; i++) {
        double s1 = i + 1 == u->n_seg ? u->lb : s0 + u->seg[i].length_m;
        double th1 = cosserat_theta_at(u->rod, s1);
        l -= u->seg[i].side * u->seg[i].offset_m * (th1 - th0);
        s0 = s1, th0 = th1;
    }
    return l;
}

/* The wire's tip moment: (3.46) for one group at constant offset; none
 * for a series wire, whose section cut (§4.1) acts inside the rod through
 * rod->wire_T (set before the shooting pass). */
double unimorph_wire_tip_moment(const unimorph *u, double tension_N)
{
    return u->cut ? 0.0 : tension_N * u->h; /* (3.46) */
}

/* Hands the groups' tensions to the rod's section cut (§4.1) before a pass;
 * `eps` of each group gives its area. */
void unimorph_set_cut_tensions(unimorph *u, const double *sigma, const double *eps)
{
    if (u->per_segment) {
        for (size_t k = 0; k < u->n_groups; k++)
            u->rod->group_T[k] = u->runs * sigma[k] * unimorph_wire_area(u, eps[k]);
    } else if (u->cut) {
        u->rod->wire_T = u->runs * sigma[0] * unimorph_wire_area(u, eps[0]);
    }
}

/* Discrete holders (§4.2): the tip anchor's load F = -T e_last and moment
 * (h_N b(L) x F) . k, and one residual per chord, e_j parallel to
 * P_{j+1} - P_j (the sine of the angle between them). */
void unimorph_holder_tip_load(const unimorph *u, double tip_theta, double *force,
                              double *moment, double *res)
{
    const model_cosserat *r = u->rod;
    double T = r->hT, e1 = cos(r->hphi[u->nh - 1]), e2 = sin(r->hphi[u->nh - 1]);
    force[0] = -T * e1;
    force[1] = -T * e2;
    *moment = r->hh[u->nh - 1] * (-sin(tip_theta) * force[1] - cos(tip_theta) * force[0]);
    for (size_t j = 0; j < u->nh; j++) {
        const double *P = r->hP + 2 * j;
        double dx = P[2] - P[0], dy = P[3] - P[1];
        res[j] = (cos(r->hphi[j]) * dy - sin(r->hphi[j]) * dx) / hypot(dx, dy);
    }
}

/* The chord angles of the holder points the last pass recorded. */
void unimorph_holder_chords(const unimorph *u, double *phi)
{
    const double *P = u->rod->hP;
    for (size_t j = 0; j < u->nh; j++)
        phi[j] = atan2(P[2 * j + 3] - P[2 * j + 1], P[2 * j + 2] - P[2 * j]);
}
