/* beam_internal.h — helpers shared by the beam files of model/ (beam_*.c,
 * cosserat_*.c, unimorph_*.c). Not part of the stage's public interface:
 * no other stage includes this header. */
#ifndef SMALAB_MODEL_BEAM_INTERNAL_H
#define SMALAB_MODEL_BEAM_INTERNAL_H

#include "model.h"

#include <stddef.h>

/* A residual r(z) of n unknowns; returns 0 on success, > 0 for a
 * recoverable failure (KINSOL shortens the step), < 0 to abort. */
typedef int (*beam_residual_fn)(const double *z, double *r, void *user);

/* One KINSOL instance (line search, dense direct solver, difference-quotient
 * Jacobian) kept alive across solves so that a time stepper can warm-start
 * from the previous solution and reuse the previous Jacobian. */
typedef struct beam_newton {
    void *ctx;  /* SUNContext */
    void *kmem; /* KINSOL memory */
    void *u, *scale_u, *scale_f; /* N_Vector */
    void *J, *LS;                /* SUNMatrix, SUNLinearSolver */
    size_t n;
    int reuse; /* keep the Jacobian between solves */
    int have_jacobian; /* a Jacobian has been formed (a solve that stops at its
                          initial guess forms none) */
    beam_residual_fn f;
    void *user;
    long iterations;  /* Newton iterations of the last solve */
    long evaluations; /* residual evaluations of the last solve (incl. Jacobian) */
} beam_newton;

/* Creates the solver for `n` unknowns. `reuse_jacobian` != 0 keeps the
 * Jacobian of the previous solve (modified Newton, up to 10 iterations per
 * update) instead of forming a new one at the start of every solve.
 * Returns 0 on success. */
int beam_newton_create(beam_newton *nw, size_t n, beam_residual_fn f, void *user,
                       int reuse_jacobian);
/* Solves r(z) = 0 from the guess in z (overwritten by the solution) until
 * max|r| <= ftol. Returns 0 when converged, -1 otherwise. */
int beam_newton_solve(beam_newton *nw, double *z, double ftol);
/* Forces a fresh Jacobian at the next solve. */
void beam_newton_reset_jacobian(beam_newton *nw);
void beam_newton_destroy(beam_newton *nw);


/* ---- the planar dynamic Cosserat rod (cosserat_rod.c, cosserat_sections.c,
 *      cosserat_shoot.c) ---------------------------------------------------- */

/* Fields carried by BDF-alpha histories at every node. */
enum { ROD_U, ROD_W, ROD_Q1, ROD_Q2, ROD_HIST };
/* States integrated in s at every node: (3.44a-h) plus theta_s = u3. */
enum { ROD_X, ROD_Y, ROD_TH, ROD_N1, ROD_N2, ROD_M, ROD_OM, ROD_V1, ROD_V2, ROD_STATES };
/* Per-node section properties: K_k, 1/K_k, 1/(K_k + c0 B_k), K_k u3^0, B_k,
 * rho A, rho J, signed wire offset h(s) and its slope h_s (glued holders);
 * with one wire group per segment the node's group g and, on a junction node,
 * the next group's half offset (NP_ARM then holds this group's half). */
enum {
    NP_K, NP_INV_K, NP_INV_KB, NP_KU0, NP_B, NP_RHOA, NP_RHOJ, NP_ARM, NP_ARM_S, NP_GROUP,
    NP_ARM_NEXT, ROD_PROPS
};

/* What one shooting pass leaves at the tip. */
typedef struct cosserat_tip {
    double n1, n2, m;     /* internal force and moment at s = L */
    double theta, omega;  /* tip angle and angular velocity */
    double accel[2];      /* tip acceleration, global frame (payload BC) */
} cosserat_tip;

struct model_cosserat {
    model_cosserat_params p;
    size_t n;           /* nodes */
    double ds, dt;
    double c0, c1, c2, d1;   /* (3.43a-d) for the current dt */
    double *Y;          /* n x ROD_STATES: the last shooting pass */
    double *u;          /* n: curvature u3 of the last pass */
    double *h1, *h2, *hr;    /* n x ROD_HIST: y(i-1), y(i-2), y_t(i-1) */
    double *yh;         /* n x ROD_HIST: c1 h1 + c2 h2 + d1 hr (3.42) */
    int quasi_static;   /* 1: time derivatives off (static solve) */
    double *node;       /* n x ROD_PROPS: section properties per node (rod_node_props) */
    double wire_T;      /* wire tension for the series section cut (0: none) */
    double *group_T;    /* wire_groups_per_segment: each segment group's tension (else NULL) */
    /* discrete holders (§4.2, params.holders.n > 0), at the nodes nearest them: wire
     * points j = 1..nh at nodes hn[j-1] (the last is the tip anchor), signed offsets
     * hh[j-1]; the coupled model sets the tension hT and the chord angles hphi[0..nh-1]
     * (e_j from P_j to P_{j+1}) before a pass, which records the points hP (P_0 = the
     * clamp anchor, 2 (nh + 1) values) and applies the point loads as jumps */
    size_t nh;
    size_t *hn;
    double *hh, *hphi, *hP, hT;
    double tip_force[2], tip_moment; /* external tip loads of the current solve */
    beam_newton nw;     /* rod-only solves (3 unknowns) */
    long evaluations;
};

/* Section properties and wire arm at every node into r->node (spec §4.2):
 * uniform from the scalar fields, or from the profile (cosserat_sections.c). */
void cosserat_node_properties(struct model_cosserat *r);
/* The discrete holders at their nearest nodes, the tip anchor last
 * (r->nh, hn, hh and the point arrays); -1 with `err` (status 2) when two
 * holders share a node or one is at the clamp. */
int cosserat_holder_nodes(struct model_cosserat *r, core_error *err);
/* One shooting pass from the clamp with n1(0), n2(0), m(0) = z (SI);
 * fills r->Y, r->u and the tip summary. */
void cosserat_shoot(struct model_cosserat *r, const double *z, cosserat_tip *tip);
/* Residuals of the free-tip conditions for external tip loads (f, M) plus
 * the payload's inertia and weight, scaled by L^2/EJ and L/EJ. */
void cosserat_tip_residual(const struct model_cosserat *r, const cosserat_tip *tip,
                           const double *force, double moment, double *res);
/* theta at arc length s (model_cosserat_point), except on a node at a junction
 * of the series segments: there u3 jumps and the node-to-node trapezoid takes
 * the mean, which leaves the node's theta off by ds/4 (u3- - u3+); the
 * one-sided curvatures are taken from the neighbouring nodes (second order). */
double cosserat_theta_at(const struct model_cosserat *r, double s_m);
/* Scales between the shooting unknowns (SI) and KINSOL's (dimensionless). */
void cosserat_unscale(const struct model_cosserat *r, const double *zs, double *z);
void cosserat_scale(const struct model_cosserat *r, const double *z, double *zs);
/* Accepts the last shooting pass as time level i: updates the histories. */
void cosserat_commit(struct model_cosserat *r);
/* Turns the last (static) pass into a state at rest: y(-1) = y(-2) = y(0),
 * y_t(-1) = 0 (spec §2.14). */
void cosserat_commit_rest(struct model_cosserat *r);
/* on != 0: backward Euler for the next solve (c0 = 1/dt, c1 = -1/dt,
 * c2 = d1 = 0), the self-starting step after a kink in time (switch-on/off,
 * mode jump), where the rate history y_t(i-1) of BDF-alpha would carry the
 * old derivative across the kink and cost a first-order error; on == 0:
 * back to BDF-alpha. */
void cosserat_use_euler(struct model_cosserat *r, int on);
/* Changes the time step, rebuilding y(i-2) = y(i-1) - dt y_t(i-1) so that
 * the BDF-alpha formula stays consistent across the change. */
void cosserat_set_dt(struct model_cosserat *r, double dt_s);

#endif
