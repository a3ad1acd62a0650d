/* cosserat_shoot.c — one shooting pass of the planar dynamic Cosserat rod:
 * the spatial system (3.44a-i) + theta_s = u3 (3.44j*) integrated node to
 * node from the clamp (Heun, second order in ds, nodal histories only), the
 * holders' point loads as jumps, and the free-tip residuals (3.46) the
 * shooting on (n1, n2, m)(0) drives to zero (cosserat_rod.c). */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <string.h>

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
