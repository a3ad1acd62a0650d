/* unimorph_step.c — one time step of the dynamic unimorph: the predictor,
 * the KINSOL solve, the switching rule (spec §2.14), the commit of the
 * BDF-alpha histories, and the step refinement. */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Records the rod's clamp unknowns of the solution its last pass computed. */
void unimorph_keep_rod_solution(unimorph *u)
{
    const model_cosserat *r = u->rod;
    double z[3] = {r->Y[ROD_N1], r->Y[ROD_N2], r->Y[ROD_M]};
    cosserat_scale(r, z, u->rod_ok);
}

/* The start of a solve: the extrapolation of the last two steps, or the
 * last solution (the rod's) with the committed sigma, T and chord angles. */
void unimorph_guess(const unimorph *u, double *zs)
{
    if (u->naive) {
        memcpy(zs, u->z_init, u->nz * sizeof *zs);
        return;
    }
    if (u->n_prev >= 2) { /* linear extrapolation of the last two steps */
        for (size_t i = 0; i < u->nz; i++)
            zs[i] = 2.0 * u->z_prev[0][i] - u->z_prev[1][i];
        return;
    }
    memcpy(zs, u->rod_ok, sizeof u->rod_ok);
    for (size_t k = 0; k < u->n_groups; k++) {
        zs[3 + 2 * k] = u->g[k].hist[H_SIGMA].h1 / SIGMA_SCALE;
        zs[4 + 2 * k] = u->g[k].hist[H_T].h1 / TEMP_SCALE;
    }
    memcpy(zs + 3 + 2 * u->n_groups, u->phi_ok, u->nh * sizeof *zs);
}

/* Solves the current step (dt, drive current and coefficients already set):
 * warm start, one retry with a fresh Jacobian; 0 on success. */
static int solve_step(unimorph *u, long *iterations)
{
    double zs[MAX_Z];
    unimorph_guess(u, zs);
    if (u->naive)
        beam_newton_reset_jacobian(&u->nw);
    int rc = beam_newton_solve(&u->nw, zs, u->tol);
    *iterations += u->nw.iterations;
    if (rc) {
        beam_newton_reset_jacobian(&u->nw);
        u->n_prev = 0; /* retry from the last solution, not the extrapolation */
        unimorph_guess(u, zs);
        rc = beam_newton_solve(&u->nw, zs, u->tol);
        *iterations += u->nw.iterations;
    }
    if (rc)
        return -1;
    if (memcmp(zs, u->z_last, u->nz * sizeof *zs)) {
        double res[MAX_Z];
        unimorph_coupled_residual(zs, res, u); /* leave the solution in the rod and u */
    }
    unimorph_keep_rod_solution(u);
    return 0;
}

static void commit(unimorph *u)
{
    model_cosserat *r = u->rod;
    memcpy(u->z_prev[1], u->z_prev[0], sizeof u->z_prev[0]);
    memcpy(u->z_prev[0], u->z_last, sizeof u->z_last);
    u->n_prev++;
    for (size_t k = 0; k < u->n_groups; k++) {
        wire_group *g = &u->g[k];
        g->eps_step = g->eps;
        hist_push(r, &g->hist[H_T], g->T);
        hist_push(r, &g->hist[H_SIGMA], g->sigma);
        hist_push(r, &g->hist[H_XI], g->xi);
        hist_push(r, &g->hist[H_WORK], g->W);
    }
    memcpy(u->phi_ok, u->z_last + 3 + 2 * u->n_groups, u->nh * sizeof *u->phi_ok);
    double th;
    model_cosserat_tip(r, &th, NULL);
    hist_push(r, &u->tip, th);
    cosserat_commit(r);
}

static void hist_set_dt(scalar_hist *h, double dt)
{
    h->h2 = h->h1 - dt * h->hr;
}

static void set_dt(unimorph *u, double dt)
{
    if (dt == u->rod->dt)
        return;
    u->n_prev = 0; /* the predictor assumes equal steps */
    for (size_t k = 0; k < u->n_groups; k++)
        for (int i = 0; i < N_HIST; i++)
            hist_set_dt(&u->g[k].hist[i], dt);
    hist_set_dt(&u->tip, dt);
    cosserat_set_dt(u->rod, dt);
}

/* Local error indicator of the step just solved: the tip's distance from
 * the extrapolation of its history, y(i-2) + 2 dt y_t(i-1) (the quadratic
 * through y(i-2), y(i-1) and y_t(i-1)), as an arc L |theta - theta_pred|
 * in mm. Large at kinks (switch-on/off, mode jumps) and fast transients. */
static double tip_error_mm(const unimorph *u)
{
    const scalar_hist *h = &u->tip;
    double th;
    model_cosserat_tip(u->rod, &th, NULL);
    return 1e3 * u->lb * fabs(th - (h->h2 + 2.0 * u->rod->dt * h->hr));
}

/* One step to t_new: solve, check the switching rule, on a jump re-solve
 * from the jumped state (spec §2.14 step 4), commit. A step that starts on
 * a kink (`kink`: a drive breakpoint) or at a jump is taken with backward
 * Euler (cosserat_use_euler). Returns 0 (committed), -1 (no convergence)
 * or 1 (rejected by the local error control: tol_mm > 0 and may_refine);
 * `*euler` tells whether the coefficients were switched. */
static int step_solve(unimorph *u, const model_drive *drive, double t_new, double dead_band,
                      double tol_mm, int may_refine, int kink, int *euler, counters *c)
{
    if (kink)
        cosserat_use_euler(u->rod, 1);
    *euler = kink;
    /* The current over the step (t_new - dt, t_new]: its left limit at
     * t_new, so that a step ending on a switch-on/off breakpoint does not
     * shift the input by a whole step. */
    u->current_A = model_drive_current(drive, t_new - 1e-6 * u->rod->dt);
    model_sma_mode mode0[MAX_GROUPS];
    double xi0_0[MAX_GROUPS];
    for (size_t k = 0; k < u->n_groups; k++)
        mode0[k] = u->g[k].mode, xi0_0[k] = u->g[k].xi0;
    if (solve_step(u, &c->iterations))
        return -1;
    model_cosserat *r = u->rod;
    const core_sma_params *m = &u->sp.mat;
    int switched = 0;
    for (size_t k = 0; k < u->n_groups; k++) { /* each group's automaton (§2.5) */
        wire_group *g = &u->g[k];
        double T_t = hist_rate(r, &g->hist[H_T], g->T);
        double s_t = hist_rate(r, &g->hist[H_SIGMA], g->sigma);
        model_sma_mode to = model_sma_switch(&u->sp, g->mode, T_t - s_t / m->C_A_Pa_per_C,
                                             T_t - s_t / m->C_M_Pa_per_C, dead_band);
        if (to == g->mode)
            continue;
        /* The jump keeps xi continuous at the start-of-step state. */
        model_sma_state st = {g->hist[H_T].h1, g->hist[H_SIGMA].h1, g->mode, g->xi0,
                              g->hist[H_XI].h1};
        if (!model_sma_jump(&u->sp, &st, to)) {
            g->mode = st.mode;
            g->xi0 = st.xi0;
            switched = 1;
        }
    }
    if (switched) {
        beam_newton_reset_jacobian(&u->nw);
        cosserat_use_euler(r, 1); /* the jump is a kink at the step's start */
        *euler = 1;
        if (solve_step(u, &c->iterations)) {
            for (size_t k = 0; k < u->n_groups; k++)
                u->g[k].mode = mode0[k], u->g[k].xi0 = xi0_0[k];
            return -1;
        }
    }
    if (may_refine && tol_mm > 0 && !*euler && tip_error_mm(u) > tol_mm)
        return 1;
    c->switches += switched;
    commit(u);
    c->steps++;
    return 0;
}

static int step_once(unimorph *u, const model_drive *drive, double t_new, double dead_band,
                     double tol_mm, int may_refine, int kink, counters *c)
{
    int euler = 0;
    int rc = step_solve(u, drive, t_new, dead_band, tol_mm, may_refine, kink, &euler, c);
    if (euler)
        cosserat_use_euler(u->rod, 0);
    return rc;
}

/* Advances from t by dt; a step that fails to converge, or whose local
 * error exceeds o->tol_mm, is redone as two half steps, up to
 * o->max_halvings times. */
static int advance(unimorph *u, const model_drive *drive, double t, double dt, int depth,
                   int kink, const model_unimorph_options *o, counters *c, double *t_fail)
{
    set_dt(u, dt);
    int rc = step_once(u, drive, t + dt, o->dead_band, o->tol_mm, depth > 0, kink, c);
    if (!rc)
        return 0;
    if (depth <= 0) {
        *t_fail = t + dt;
        return -1;
    }
    if (rc < 0) {
        c->retries++;
        beam_newton_reset_jacobian(&u->nw);
    } else {
        c->refined++;
    }
    if (advance(u, drive, t, dt / 2, depth - 1, kink, o, c, t_fail))
        return -1;
    return advance(u, drive, t + dt / 2, dt / 2, depth - 1, 0, o, c, t_fail);
}

/* Advances from t_prev to t_new, splitting the step at the drive's
 * breakpoints inside it (the input is not smooth there). */
int unimorph_advance_split(unimorph *u, const model_drive *drive, double t_prev, double t_new,
                         const double *bp, size_t n_bp, const model_unimorph_options *o,
                         counters *c, double *t_fail)
{
    double margin = 1e-6 * (t_new - t_prev), t = t_prev;
    int kink = 0; /* does the step start on a breakpoint? */
    for (size_t i = 0; i < n_bp; i++)
        kink |= fabs(bp[i] - t) <= margin;
    for (size_t i = 0; i < n_bp; i++) {
        if (bp[i] > t + margin && bp[i] < t_new - margin) {
            if (advance(u, drive, t, bp[i] - t, o->max_halvings, kink, o, c, t_fail))
                return -1;
            t = bp[i];
            kink = 1;
        }
    }
    return advance(u, drive, t, t_new - t, o->max_halvings, kink, o, c, t_fail);
}
