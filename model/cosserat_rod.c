/* cosserat_rod.c — the planar dynamic Cosserat rod: Kelvin-Voigt law
 * (3.39)-(3.41), BDF-alpha in time (3.42)-(3.43), the spatial system
 * (3.44a-i) + theta_s = u3 (3.44j*) integrated node to node (Heun, second
 * order in ds, nodal histories only), shooting on (n1, n2, m)(0). */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void model_cosserat_params_from_actuator(model_cosserat_params *p, const core_actuator *a)
{
    memset(p, 0, sizeof *p);
    double A = a->width_m * a->thickness_m;
    double J = a->width_m * a->thickness_m * a->thickness_m * a->thickness_m / 12.0;
    p->length_m = a->length_m;
    p->nodes = 101;
    p->EJ_Nm2 = a->modulus_Pa * J;
    p->rhoA_kg_m = a->density_kg_m3 * A;
    p->rhoJ_kg_m = a->density_kg_m3 * J;
    p->damping_Nm2s = a->damping_bend_Nm2s;
    p->payload_kg = a->payload_kg;
    p->wire_offset_m = a->offset_m;
    p->gravity_m_s2[0] = a->gravity ? 9.81 : 0.0; /* hanging from the clamp: gvec = +g i */
    p->alpha_B = -0.2;
}

void model_cosserat_params_from_layout(model_cosserat_params *p, const core_actuator *a)
{
    model_cosserat_params_from_actuator(p, a);
    p->profile = a->profile;
    p->n_profile = a->n_profile;
    p->modulus_Pa = a->modulus_Pa;
    p->density_kg_m3 = a->density_kg_m3;
    p->segments = a->segments;
    p->n_segments = a->n_segments;
    model_wire_holders_from_actuator(&p->holders, a);
    p->wire_groups_per_segment = a->n_segments && a->wiring == CORE_WIRING_PER_SEGMENT;
    if (a->n_profile) {
        double w, t;
        model_beam_profile_at(a->profile, a->n_profile, 0.0, &w, &t);
        p->EJ_Nm2 = a->modulus_Pa * w * t * t * t / 12.0;
        p->rhoA_kg_m = a->density_kg_m3 * w * t;
        p->rhoJ_kg_m = a->density_kg_m3 * w * t * t * t / 12.0;
    }
}

/* The wire's signed offset at a node (series segments, or glued holders,
 * §4.1-4.2) and its slope; at a node on a segment junction the mean of both
 * sides, which makes the node-to-node trapezoid of the jump exact. */
static double node_arm(const model_cosserat_params *p, double s, double ds, double *slope)
{
    const model_wire_holders *w = &p->holders;
    double end = 0.0;
    *slope = 0.0;
    for (size_t i = 0; i + 1 < p->n_segments; i++) {
        end += p->segments[i].length_m;
        if (fabs(s - end) < 1e-9 * ds && w->glued)
            return 0.5 * (p->segments[i].side + p->segments[i + 1].side) *
                   model_beam_wire_offset(w, p->profile, p->n_profile, NULL, 0, 0.0, s, NULL);
        if (fabs(s - end) < 1e-9 * ds)
            return 0.5 * (p->segments[i].side * p->segments[i].offset_m +
                          p->segments[i + 1].side * p->segments[i + 1].offset_m);
    }
    if (w->glued)
        return model_beam_wire_offset(w, p->profile, p->n_profile, p->segments, p->n_segments,
                                      0.0, s, slope);
    return model_beam_segment_offset(p->segments, p->n_segments, s);
}

/* One wire group per segment (spec §4.3 alternative): the node's group and
 * offset; on a junction node half of each side's offset, each with its own
 * group's tension (the trapezoid of the jump, as node_arm). */
static void group_arm(const model_cosserat_params *p, double s, double ds, double *np)
{
    const model_wire_holders *w = &p->holders;
    double end = 0.0;
    for (size_t i = 0; i < p->n_segments; i++) {
        end += p->segments[i].length_m;
        if (i + 1 < p->n_segments && fabs(s - end) < 1e-9 * ds) {
            double mag = model_beam_wire_offset(w, p->profile, p->n_profile, NULL, 0, 0.0, s, NULL);
            double h0 = p->segments[i].side * (w->glued ? mag : p->segments[i].offset_m);
            double h1 = p->segments[i + 1].side * (w->glued ? mag : p->segments[i + 1].offset_m);
            np[NP_GROUP] = (double)i;
            np[NP_ARM] = 0.5 * h0;
            np[NP_ARM_NEXT] = 0.5 * h1;
            np[NP_ARM_S] = 0.0;
            return;
        }
        if (s < end || i + 1 == p->n_segments) {
            np[NP_GROUP] = (double)i;
            return; /* NP_ARM from node_arm */
        }
    }
}

/* Section properties at every node (spec §4.2): uniform from the scalar
 * fields, or from the profile. */
static void node_properties(model_cosserat *r)
{
    const model_cosserat_params *p = &r->p;
    double J0 = 0.0;
    for (size_t k = 0; k < r->n; k++) {
        double s = r->ds * (double)k, *np = r->node + k * ROD_PROPS;
        double K = p->EJ_Nm2, rhoA = p->rhoA_kg_m, rhoJ = p->rhoJ_kg_m, B = p->damping_Nm2s;
        if (p->n_profile) {
            double w, t;
            model_beam_profile_at(p->profile, p->n_profile, s, &w, &t);
            double J = w * t * t * t / 12.0;
            J0 = k ? J0 : J;
            K = p->modulus_Pa * J;
            rhoA = p->density_kg_m3 * w * t;
            rhoJ = p->density_kg_m3 * J;
            B = p->damping_Nm2s * J / J0; /* B_k proportional to stiffness (§4.2) */
        }
        np[NP_K] = K;
        np[NP_INV_K] = 1.0 / K;
        np[NP_KU0] = K * p->rest_curvature_per_m;
        np[NP_B] = B;
        np[NP_RHOA] = rhoA;
        np[NP_RHOJ] = rhoJ;
        np[NP_ARM] = np[NP_ARM_S] = np[NP_GROUP] = np[NP_ARM_NEXT] = 0.0;
        if (p->n_segments || p->holders.glued)
            np[NP_ARM] = node_arm(p, s, r->ds, &np[NP_ARM_S]);
        if (p->wire_groups_per_segment)
            group_arm(p, s, r->ds, np);
    }
}

/* Discrete holders at their nearest nodes (spec §4.2), the tip anchor last. */
static int holder_nodes(model_cosserat *r, core_error *err)
{
    const model_cosserat_params *p = &r->p;
    const model_wire_holders *w = &p->holders;
    size_t n = w->n, last = r->n - 1;
    int at_tip = (size_t)lround(w->at_mm[n - 1] * 1e-3 / r->ds) >= last;
    r->nh = at_tip ? n : n + 1;
    r->hn = malloc(r->nh * sizeof *r->hn);
    r->hh = malloc(r->nh * sizeof *r->hh);
    r->hphi = calloc(r->nh, sizeof *r->hphi);
    r->hP = calloc(2 * (r->nh + 1), sizeof *r->hP);
    if (!r->hn || !r->hh || !r->hphi || !r->hP)
        return core_error_set(err, CORE_EXIT_FAILURE, "Cosserat rod: out of memory");
    for (size_t j = 0; j < r->nh; j++) {
        long k = j + 1 == r->nh ? (long)last : lround(w->at_mm[j] * 1e-3 / r->ds);
        if (k < 1 || k > (long)last || (j && (size_t)k <= r->hn[j - 1]))
            return core_error_set(err, CORE_EXIT_USAGE, "Cosserat rod: holder %zu (%g mm) must "
                                  "be on its own node (spacing %g mm), not at the clamp", j,
                                  w->at_mm[j < n ? j : n - 1], r->ds * 1e3);
        r->hn[j] = (size_t)k;
        r->hh[j] = model_beam_wire_offset(w, p->profile, p->n_profile, p->segments,
                                          p->n_segments, p->wire_offset_m, r->ds * (double)k,
                                          NULL);
    }
    r->hP[0] = 0.0;
    r->hP[1] = model_beam_wire_offset(w, p->profile, p->n_profile, p->segments, p->n_segments,
                                      p->wire_offset_m, 0.0, NULL);
    return 0;
}

/* The point load of wire point j < nh at its node (§4.2): F_j = T (e_j - e_{j-1}),
 * jumps n(s+) = n(s-) - F_j, m(s+) = m(s-) - (h_j b x F_j) . k; records P_j. */
static void holder_jump(model_cosserat *r, double *Y, double c, double s, size_t j)
{
    double h = r->hh[j - 1];
    r->hP[2 * j] = Y[ROD_X] - h * s;
    r->hP[2 * j + 1] = Y[ROD_Y] + h * c;
    double F1 = r->hT * (cos(r->hphi[j]) - cos(r->hphi[j - 1]));
    double F2 = r->hT * (sin(r->hphi[j]) - sin(r->hphi[j - 1]));
    Y[ROD_N1] -= F1;
    Y[ROD_N2] -= F2;
    Y[ROD_M] -= h * (-s * F2 - c * F1);
}

/* (3.43a-d) */
static void bdf_coefficients(model_cosserat *r, double dt)
{
    double a = r->p.alpha_B;
    r->dt = dt;
    r->c0 = (1.5 + a) / (dt * (1.0 + a));
    r->c1 = -2.0 / dt;
    r->c2 = (0.5 + a) / (dt * (1.0 + a));
    r->d1 = a / (1.0 + a);
}

static void combine_history(model_cosserat *r)
{
    for (size_t i = 0; i < r->n * ROD_HIST; i++)
        r->yh[i] = r->c1 * r->h1[i] + r->c2 * r->h2[i] + r->d1 * r->hr[i];
}

/* The denominator of (3.44i) at every node, for the current c0. */
static void update_denominators(model_cosserat *r)
{
    for (size_t k = 0; k < r->n; k++) {
        double *np = r->node + k * ROD_PROPS;
        np[NP_INV_KB] = 1.0 / (np[NP_K] + r->c0 * np[NP_B]);
    }
}

static int rod_residual(const double *zs, double *res, void *user)
{
    model_cosserat *r = user;
    double z[3];
    cosserat_unscale(r, zs, z);
    cosserat_tip tip;
    cosserat_shoot(r, z, &tip);
    cosserat_tip_residual(r, &tip, r->tip_force, r->tip_moment, res);
    return isfinite(res[0]) && isfinite(res[1]) && isfinite(res[2]) ? 0 : 1;
}

model_cosserat *model_cosserat_create(const model_cosserat_params *p, double dt_s,
                                      core_error *err)
{
    if (p->nodes < 3 || !(p->length_m > 0) || !(p->EJ_Nm2 > 0) || !(p->rhoA_kg_m >= 0) ||
        !(p->damping_Nm2s >= 0) || !(dt_s > 0) || !(p->alpha_B > -1.0 && p->alpha_B <= 0.0)) {
        core_error_set(err, CORE_EXIT_USAGE,
                       "Cosserat rod: need nodes >= 3, positive length, EJ and dt, "
                       "rho A and B_k >= 0, -1 < alpha_B <= 0 (got %zu nodes, L %g m, "
                       "EJ %g, dt %g s, alpha %g)", p->nodes, p->length_m, p->EJ_Nm2, dt_s,
                       p->alpha_B);
        return NULL;
    }
    for (size_t i = 0; i < p->n_profile; i++)
        if (!(p->profile[i].width_m > 0) || !(p->profile[i].thickness_m > 0) ||
            !(p->modulus_Pa > 0) || !(p->density_kg_m3 >= 0) ||
            (i && !(p->profile[i].s_m > p->profile[i - 1].s_m))) {
            core_error_set(err, CORE_EXIT_USAGE,
                           "Cosserat rod: profile row %zu needs ascending s, positive width, "
                           "thickness and modulus", i);
            return NULL;
        }
    if (p->holders.n > CORE_ACTUATOR_MAX_HOLDERS) {
        core_error_set(err, CORE_EXIT_USAGE, "Cosserat rod: at most %d holders (got %zu)",
                       CORE_ACTUATOR_MAX_HOLDERS,
                       p->holders.n);
        return NULL;
    }
    model_cosserat *r = calloc(1, sizeof *r);
    size_t n = p->nodes;
    if (r) {
        r->p = *p;
        r->n = n;
        r->ds = p->length_m / (double)(n - 1);
        r->Y = calloc(n * ROD_STATES, sizeof *r->Y);
        r->u = calloc(n, sizeof *r->u);
        r->h1 = calloc(n * ROD_HIST, sizeof *r->h1);
        r->h2 = calloc(n * ROD_HIST, sizeof *r->h2);
        r->hr = calloc(n * ROD_HIST, sizeof *r->hr);
        r->yh = calloc(n * ROD_HIST, sizeof *r->yh);
        r->node = calloc(n * ROD_PROPS, sizeof *r->node);
        if (p->wire_groups_per_segment && p->n_segments)
            r->group_T = calloc(p->n_segments, sizeof *r->group_T);
    }
    if (!r || !r->Y || !r->u || !r->h1 || !r->h2 || !r->hr || !r->yh || !r->node ||
        (p->wire_groups_per_segment && p->n_segments && !r->group_T) ||
        beam_newton_create(&r->nw, 3, rod_residual, r, 1)) {
        model_cosserat_destroy(r);
        core_error_set(err, CORE_EXIT_FAILURE, "Cosserat rod: out of memory");
        return NULL;
    }
    node_properties(r);
    if (p->holders.n && holder_nodes(r, err)) {
        model_cosserat_destroy(r);
        return NULL;
    }
    bdf_coefficients(r, dt_s);
    update_denominators(r);
    for (size_t i = 0; i < n; i++) {
        r->Y[i * ROD_STATES + ROD_X] = r->ds * (double)i;
        r->u[i] = p->rest_curvature_per_m;
        r->h1[i * ROD_HIST + ROD_U] = r->h2[i * ROD_HIST + ROD_U] = p->rest_curvature_per_m;
    }
    combine_history(r);
    return r;
}

void model_cosserat_destroy(model_cosserat *r)
{
    if (!r)
        return;
    if (r->nw.kmem)
        beam_newton_destroy(&r->nw);
    free(r->Y);
    free(r->u);
    free(r->h1);
    free(r->h2);
    free(r->hr);
    free(r->yh);
    free(r->node);
    free(r->group_T);
    free(r->hn);
    free(r->hh);
    free(r->hphi);
    free(r->hP);
    free(r);
}

/* The constants of one shooting pass. */
typedef struct rod_consts {
    double c0, T, g1, g2;
    const double *Tg; /* per-segment group tensions, or NULL */
    int inv; /* NP_INV_K (static) or NP_INV_KB */
} rod_consts;

static rod_consts rod_constants(const model_cosserat *r)
{
    const model_cosserat_params *p = &r->p;
    rod_consts k;
    k.c0 = r->quasi_static ? 0.0 : r->c0;
    k.inv = r->quasi_static ? NP_INV_K : NP_INV_KB;
    k.T = r->wire_T;
    k.Tg = r->group_T;
    k.g1 = p->gravity_m_s2[0];
    k.g2 = p->gravity_m_s2[1];
    return k;
}

/* Right side of (3.44a-j*) at one node: Y the states, (c, s) = (cos, sin)
 * of Y[ROD_TH], H the history combination y_h of (3.42) and P the section
 * properties at that node. Returns u3 (3.44i), with the series wire's
 * section-cut moment T h(s) of §4.1 added to the beam's moment. */
static inline double rod_rhs(const rod_consts *k, const double *Y, double c, double s,
                             const double *H, const double *P, double *dY, double *accel)
{
    double c0 = k->c0;
    double Th = k->T * P[NP_ARM]; /* the section cut T h of §4.1 */
    if (k->Tg) {
        size_t g = (size_t)P[NP_GROUP];
        Th = k->Tg[g] * P[NP_ARM] + (P[NP_ARM_NEXT] != 0.0 ? k->Tg[g + 1] * P[NP_ARM_NEXT] : 0.0);
    }
    double m_beam = Y[ROD_M] + Th;
    double u = (m_beam + P[NP_KU0] - P[NP_B] * H[ROD_U]) * P[k->inv]; /* (3.44i) */
    for (int i = 0; i < 3 && P[NP_ARM_S] != 0.0; i++) {
        /* §4.1: m_beam = m~ + T h tau_a with tau_a from p_s = R [1 - h u3, h_s]; a
         * fixed point, contraction T h^2 h_s^2/K_k */
        double c = 1.0 - P[NP_ARM] * u;
        m_beam = Y[ROD_M] + Th * c / sqrt(c * c + P[NP_ARM_S] * P[NP_ARM_S]);
        u = (m_beam + P[NP_KU0] - P[NP_B] * H[ROD_U]) * P[k->inv];
    }
    double u_t = c0 * u + H[ROD_U];
    double w = Y[ROD_OM], q1 = Y[ROD_V1], q2 = Y[ROD_V2];
    double w_t = c0 * w + H[ROD_W];
    double q1_t = c0 * q1 + H[ROD_Q1], q2_t = c0 * q2 + H[ROD_Q2]; /* (3.42) */
    double a1 = q1_t - w * q2, a2 = q2_t + w * q1; /* q_t + omega x q, local frame */
    double ax = a1 * c - a2 * s, ay = a1 * s + a2 * c;
    double rhoA = P[NP_RHOA];
    dY[ROD_X] = c;      /* (3.44a), nu = (1, 0) */
    dY[ROD_Y] = s;      /* (3.44b) */
    dY[ROD_TH] = u;     /* (3.44j*) */
    dY[ROD_N1] = rhoA * (ax - k->g1); /* (3.44c) + weight (spec §3.4) */
    dY[ROD_N2] = rhoA * (ay - k->g2); /* (3.44d) */
    dY[ROD_M] = P[NP_RHOJ] * w_t - Y[ROD_N2] * c + Y[ROD_N1] * s; /* (3.44e) */
    dY[ROD_OM] = u_t;              /* (3.44f) */
    dY[ROD_V1] = u * q2;           /* (3.44g), nu_t = 0, nu2 = 0 */
    dY[ROD_V2] = -u * q1 + w;      /* (3.44h), nu1 = 1 */
    if (accel) {
        accel[0] = ax;
        accel[1] = ay;
    }
    return u;
}

/* (c, s) rotated by a small angle d: the shooting's angle increments are
 * ds u3 (a few 1e-2 rad), where the series is exact to round-off and much
 * cheaper than sin/cos at every half step. */
static inline void rotate(double *c, double *s, double d)
{
    double sd, cd;
    if (fabs(d) < 0.1) {
        double d2 = d * d;
        sd = d * (1 - d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42 * (1 - d2 / 72))));
        cd = 1 - d2 / 2 * (1 - d2 / 12 * (1 - d2 / 30 * (1 - d2 / 56)));
    } else {
        sd = sin(d);
        cd = cos(d);
    }
    double c0 = *c;
    *c = c0 * cd - *s * sd;
    *s = c0 * sd + *s * cd;
}

void cosserat_shoot(model_cosserat *r, const double *z, cosserat_tip *tip)
{
    size_t n = r->n;
    double ds = r->ds;
    double Y[ROD_STATES] = {0}, F[ROD_STATES], Yp[ROD_STATES], Fp[ROD_STATES], acc[2];
    double c = 1.0, s = 0.0; /* cos, sin of theta, carried along with it */
    const rod_consts kc = rod_constants(r), *K = &kc;
    Y[ROD_N1] = z[0];
    Y[ROD_N2] = z[1];
    Y[ROD_M] = z[2]; /* clamp: x = y = th = 0, q = omega = 0 */
    size_t hj = 1; /* the next wire point */
    for (size_t k = 0; k + 1 < n; k++) {
        if (hj < r->nh && r->hn[hj - 1] == k)
            holder_jump(r, Y, c, s, hj++);
        r->u[k] = rod_rhs(K, Y, c, s, r->yh + k * ROD_HIST, r->node + k * ROD_PROPS, F, NULL);
        memcpy(r->Y + k * ROD_STATES, Y, sizeof Y);
        for (int i = 0; i < ROD_STATES; i++)
            Yp[i] = Y[i] + ds * F[i];
        double cp = c, sp = s;
        rotate(&cp, &sp, ds * F[ROD_TH]);
        rod_rhs(K, Yp, cp, sp, r->yh + (k + 1) * ROD_HIST, r->node + (k + 1) * ROD_PROPS, Fp,
                NULL);
        for (int i = 0; i < ROD_STATES; i++)
            Y[i] += 0.5 * ds * (F[i] + Fp[i]);
        rotate(&c, &s, 0.5 * ds * (F[ROD_TH] + Fp[ROD_TH]));
    }
    r->u[n - 1] = rod_rhs(K, Y, c, s, r->yh + (n - 1) * ROD_HIST, r->node + (n - 1) * ROD_PROPS,
                          F, acc);
    memcpy(r->Y + (n - 1) * ROD_STATES, Y, sizeof Y);
    if (r->nh) { /* the tip anchor P_nh */
        r->hP[2 * r->nh] = Y[ROD_X] - r->hh[r->nh - 1] * s;
        r->hP[2 * r->nh + 1] = Y[ROD_Y] + r->hh[r->nh - 1] * c;
    }
    r->evaluations++;
    tip->n1 = Y[ROD_N1];
    tip->n2 = Y[ROD_N2];
    tip->m = Y[ROD_M];
    tip->theta = Y[ROD_TH];
    tip->omega = Y[ROD_OM];
    tip->accel[0] = r->quasi_static ? 0.0 : acc[0];
    tip->accel[1] = r->quasi_static ? 0.0 : acc[1];
}

void cosserat_tip_residual(const model_cosserat *r, const cosserat_tip *tip,
                           const double *force, double moment, double *res)
{
    const model_cosserat_params *p = &r->p;
    double L = p->length_m, EJ = p->EJ_Nm2;
    /* Free tip with a point payload (spec §4.3): n(L) = F + m_p (g - a(L)). */
    double f1 = force[0] + p->payload_kg * (p->gravity_m_s2[0] - tip->accel[0]);
    double f2 = force[1] + p->payload_kg * (p->gravity_m_s2[1] - tip->accel[1]);
    res[0] = (tip->n1 - f1) * L * L / EJ;
    res[1] = (tip->n2 - f2) * L * L / EJ;
    res[2] = (tip->m - moment) * L / EJ; /* (3.46) with the SMA moment in `moment` */
}

void cosserat_unscale(const model_cosserat *r, const double *zs, double *z)
{
    double L = r->p.length_m, EJ = r->p.EJ_Nm2;
    z[0] = zs[0] * EJ / (L * L);
    z[1] = zs[1] * EJ / (L * L);
    z[2] = zs[2] * EJ / L;
}

void cosserat_scale(const model_cosserat *r, const double *z, double *zs)
{
    double L = r->p.length_m, EJ = r->p.EJ_Nm2;
    zs[0] = z[0] * L * L / EJ;
    zs[1] = z[1] * L * L / EJ;
    zs[2] = z[2] * L / EJ;
}

void cosserat_commit(model_cosserat *r)
{
    for (size_t k = 0; k < r->n; k++) {
        const double *Y = r->Y + k * ROD_STATES;
        double y[ROD_HIST] = {r->u[k], Y[ROD_OM], Y[ROD_V1], Y[ROD_V2]};
        for (int f = 0; f < ROD_HIST; f++) {
            size_t i = k * ROD_HIST + f;
            double y_t = r->c0 * y[f] + r->yh[i]; /* (3.42) */
            r->h2[i] = r->h1[i];
            r->h1[i] = y[f];
            r->hr[i] = y_t;
        }
    }
    combine_history(r);
}

void cosserat_commit_rest(model_cosserat *r)
{
    for (size_t k = 0; k < r->n; k++) {
        const double *Y = r->Y + k * ROD_STATES;
        double y[ROD_HIST] = {r->u[k], Y[ROD_OM], Y[ROD_V1], Y[ROD_V2]};
        for (int f = 0; f < ROD_HIST; f++) {
            size_t i = k * ROD_HIST + f;
            r->h1[i] = r->h2[i] = y[f];
            r->hr[i] = 0.0;
        }
    }
    combine_history(r);
}

void cosserat_use_euler(model_cosserat *r, int on)
{
    bdf_coefficients(r, r->dt);
    if (on) {
        r->c0 = 1.0 / r->dt;
        r->c1 = -1.0 / r->dt;
        r->c2 = 0.0;
        r->d1 = 0.0;
    }
    update_denominators(r);
    combine_history(r);
}

void cosserat_set_dt(model_cosserat *r, double dt_s)
{
    if (dt_s == r->dt)
        return;
    for (size_t i = 0; i < r->n * ROD_HIST; i++)
        r->h2[i] = r->h1[i] - dt_s * r->hr[i];
    bdf_coefficients(r, dt_s);
    update_denominators(r);
    combine_history(r);
}

/* Current clamp reactions of the last pass, the warm start of the next. */
static void clamp_guess(const model_cosserat *r, double *zs)
{
    double z[3] = {r->Y[ROD_N1], r->Y[ROD_N2], r->Y[ROD_M]};
    cosserat_scale(r, z, zs);
}

static int rod_solve(model_cosserat *r, const double *force, double moment, core_error *err,
                     const char *what)
{
    r->tip_force[0] = force ? force[0] : 0.0;
    r->tip_force[1] = force ? force[1] : 0.0;
    r->tip_moment = moment;
    double zs[3];
    clamp_guess(r, zs);
    if (beam_newton_solve(&r->nw, zs, 1e-10)) {
        beam_newton_reset_jacobian(&r->nw);
        clamp_guess(r, zs);
        if (beam_newton_solve(&r->nw, zs, 1e-10))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "Cosserat rod: %s did not converge (tip force %g, %g N, "
                                  "moment %g N m)", what, r->tip_force[0], r->tip_force[1],
                                  moment);
    }
    rod_residual(zs, (double[3]){0}, r); /* leave the solution in r->Y */
    return 0;
}

int model_cosserat_solve_static(model_cosserat *r, const double tip_force_N[2],
                                double tip_moment_Nm, core_error *err)
{
    r->quasi_static = 1;
    beam_newton_reset_jacobian(&r->nw);
    int rc = rod_solve(r, tip_force_N, tip_moment_Nm, err, "static solve");
    r->quasi_static = 0;
    beam_newton_reset_jacobian(&r->nw);
    if (!rc)
        cosserat_commit_rest(r);
    return rc;
}

int model_cosserat_step(model_cosserat *r, const double tip_force_N[2], double tip_moment_Nm,
                        core_error *err)
{
    if (rod_solve(r, tip_force_N, tip_moment_Nm, err, "time step"))
        return -1;
    cosserat_commit(r);
    return 0;
}

void model_cosserat_point(const model_cosserat *r, double s_m, double *x_m, double *y_m,
                          double *theta_rad)
{
    double f = s_m / r->ds;
    if (f < 0)
        f = 0;
    if (f >= (double)(r->n - 1) - 1e-9) { /* the tip node itself */
        const double *T = r->Y + (r->n - 1) * ROD_STATES;
        if (x_m)
            *x_m = T[ROD_X];
        if (y_m)
            *y_m = T[ROD_Y];
        if (theta_rad)
            *theta_rad = T[ROD_TH];
        return;
    }
    size_t k = (size_t)f;
    if (k >= r->n - 1)
        k = r->n - 2;
    double h = s_m - r->ds * (double)k;
    const double *Y = r->Y + k * ROD_STATES;
    /* theta is quadratic over the interval (u3 linear); x, y by the
     * midpoint rule in the angle. */
    double u0 = r->u[k], u1 = r->u[k + 1];
    double th_mid = Y[ROD_TH] + 0.5 * h * (u0 + 0.25 * h * (u1 - u0) / r->ds);
    double th = Y[ROD_TH] + h * (u0 + 0.5 * h * (u1 - u0) / r->ds);
    if (x_m)
        *x_m = Y[ROD_X] + h * cos(th_mid);
    if (y_m)
        *y_m = Y[ROD_Y] + h * sin(th_mid);
    if (theta_rad)
        *theta_rad = th;
}

/* Is s a junction of the series segments? */
static int on_junction(const model_cosserat *r, double s_m)
{
    double end = 0.0;
    for (size_t i = 0; i + 1 < r->p.n_segments; i++) {
        end += r->p.segments[i].length_m;
        if (fabs(s_m - end) < 1e-9 * r->ds)
            return 1;
    }
    return 0;
}

double cosserat_theta_at(const model_cosserat *r, double s_m)
{
    double f = s_m / r->ds, th;
    size_t k = (size_t)lround(f);
    model_cosserat_point(r, s_m, NULL, NULL, &th);
    if (k == 0 || k + 1 >= r->n || fabs(f - (double)k) > 1e-9 || !on_junction(r, s_m))
        return th;
    return r->Y[k * ROD_STATES + ROD_TH] + 0.25 * r->ds * (r->u[k - 1] - r->u[k + 1]);
}

void model_cosserat_tip(const model_cosserat *r, double *theta_rad, double *omega_rad_s)
{
    const double *Y = r->Y + (r->n - 1) * ROD_STATES;
    if (theta_rad)
        *theta_rad = Y[ROD_TH];
    if (omega_rad_s)
        *omega_rad_s = Y[ROD_OM];
}

long model_cosserat_evaluations(const model_cosserat *r)
{
    return r->evaluations;
}
