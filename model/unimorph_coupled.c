/* unimorph_coupled.c — the dynamic Cosserat unimorph coupled monolithically
 * to the hybrid SMA model (spec §2.13-2.14): one KINSOL solve per time step
 * on z = (n1(0), n2(0), m(0), sigma, T), the switching rule, the step
 * control, and the initial state. The wire's path and loads are in
 * unimorph_wire.c. */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double hist_rate(const model_cosserat *r, const scalar_hist *h, double y)
{
    return r->c0 * y + r->c1 * h->h1 + r->c2 * h->h2 + r->d1 * h->hr;
}

static void hist_push(const model_cosserat *r, scalar_hist *h, double y)
{
    double y_t = hist_rate(r, h, y);
    h->h2 = h->h1;
    h->h1 = y;
    h->hr = y_t;
}

static void hist_rest(scalar_hist *h, double y)
{
    h->h1 = h->h2 = y;
    h->hr = 0.0;
}

/* (3.13) solved for dT/dt, per unit wire volume, with the Delta-l power
 * term W = sigma A eps l0 (spec §2.6); l = l_run, the lumped wire. */
static double heat_rate(const unimorph *u, const wire_group *g, double T, double xi, double xi_t,
                        double W_t, double eps, double A, double l_run)
{
    const core_sma_params *m = &u->sp.mat;
    double d = u->d0 * (1.0 - m->nu_P * eps);
    double joule = model_sma_resistivity(&u->sp, xi, T) * u->current_A * u->current_A / (A * A);
    double convection = g->h_c * M_PI * d * (T - u->sp.ambient_C) / A;
    double latent = m->rho_kg_m3 * m->latent_J_kg * xi_t;
    double work = W_t / (A * l_run);
    return (joule - convection + latent - work) / (m->rho_kg_m3 * m->c_p_J_kgK);
}

/* The constitutive law (3.1) and the heat balance (3.13) of group g at its
 * unknowns (sigma, T), after the shooting pass: the residuals res[0..1]. */
static int group_residual(unimorph *u, wire_group *g, double sigma, double T, double tip_theta,
                          double *res)
{
    model_cosserat *r = u->rod;
    /* §2.13: only the tip angle (the span's end angles) enters the wire strain. */
    double l_run = unimorph_wire_run_length(u, g, tip_theta);
    double eps = (l_run - g->l0) / g->l0;
    double A = unimorph_wire_area(u, eps);
    model_sma_fraction f;
    if (model_sma_fraction_of(&u->sp, g->mode, g->xi0, T, sigma > 0 ? sigma : 0.0, &f))
        return 1;
    double sigma_law = fmax(0.0, model_sma_stress(&u->sp, eps, f.xi)); /* (3.1); slack: 0 */
    res[0] = (sigma - sigma_law) / SIGMA_SCALE;
    /* (3.13) by BDF-alpha: T_t, xi_t and the work rate from their histories. */
    double W = sigma * A * eps * g->l0;
    double T_t = hist_rate(r, &g->hist[H_T], T);
    double xi_t = hist_rate(r, &g->hist[H_XI], f.xi);
    double W_t = hist_rate(r, &g->hist[H_WORK], W);
    res[1] = r->dt * (T_t - heat_rate(u, g, T, f.xi, xi_t, W_t, eps, A, l_run)) / TEMP_SCALE;
    g->eps = eps, g->area = A, g->xi = f.xi, g->T = T, g->sigma = sigma, g->W = W;
    return 0;
}

/* The coupled residual: the rod's free-tip BCs with the SMA moment (3.46)
 * (or the section cut inside the rod), then per wire group the constitutive
 * law (3.1) for sigma and the heat balance (3.13). */
static int coupled_residual(const double *zs, double *res, void *user)
{
    unimorph *u = user;
    model_cosserat *r = u->rod;
    double z[3], sigma[MAX_GROUPS], eps_step[MAX_GROUPS];
    cosserat_unscale(r, zs, z);
    for (size_t k = 0; k < u->n_groups; k++) {
        sigma[k] = zs[3 + 2 * k] * SIGMA_SCALE;
        eps_step[k] = u->g[k].eps_step;
    }
    cosserat_tip tip;
    /* A at the last step's strain: T before the pass */
    unimorph_set_cut_tensions(u, sigma, eps_step);
    const double *phi = zs + 3 + 2 * u->n_groups;
    if (u->nh) {
        r->hT = u->runs * sigma[0] * unimorph_wire_area(u, eps_step[0]);
        memcpy(r->hphi, phi, u->nh * sizeof *phi);
    }
    cosserat_shoot(r, z, &tip);
    for (size_t k = 0; k < u->n_groups; k++)
        if (group_residual(u, &u->g[k], sigma[k], zs[4 + 2 * k] * TEMP_SCALE, tip.theta,
                           res + 3 + 2 * k))
            return 1;
    double force[2] = {0.0, 0.0};
    double moment = unimorph_wire_tip_moment(u, u->runs * sigma[0] * u->g[0].area);
    if (u->nh)
        unimorph_holder_tip_load(u, tip.theta, force, &moment, res + 3 + 2 * u->n_groups);
    cosserat_tip_residual(r, &tip, force, moment, res);
    memcpy(u->z_last, zs, u->nz * sizeof *zs);
    for (size_t i = 0; i < u->nz; i++)
        if (!isfinite(res[i]))
            return 1;
    return 0;
}

/* Spec §2.7 proposal: the length-average of the local law over the group's
 * span of the beam's shape, for a beam hanging from its clamp (local
 * inclination phi = asin|cos theta| from the horizontal), sampled at 11
 * points; the vertical law with the span's length. */
static double mean_convection(const unimorph *u, const wire_group *g, double T)
{
    double sum = 0.0, span = g->s1 - g->s0;
    double d = u->d0 * (1.0 - u->sp.mat.nu_P * g->eps);
    double h_vertical = model_convection_vertical(&u->sp, T, span, d);
    for (int j = 0; j <= 10; j++) {
        double th;
        model_cosserat_point(u->rod, g->s0 + span * j / 10.0, NULL, NULL, &th);
        double phi = asin(fmin(1.0, fabs(cos(th))));
        sum += model_convection_blend(&u->sp, T, phi, h_vertical, d) * (j == 0 || j == 10 ? 0.5 : 1.0);
    }
    return sum / 10.0;
}

/* Records the rod's clamp unknowns of the solution its last pass computed. */
static void keep_rod_solution(unimorph *u)
{
    const model_cosserat *r = u->rod;
    double z[3] = {r->Y[ROD_N1], r->Y[ROD_N2], r->Y[ROD_M]};
    cosserat_scale(r, z, u->rod_ok);
}

/* The start of a solve: the extrapolation of the last two steps, or the
 * last solution (the rod's) with the committed sigma, T and chord angles. */
static void guess(const unimorph *u, double *zs)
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
    guess(u, zs);
    if (u->naive)
        beam_newton_reset_jacobian(&u->nw);
    int rc = beam_newton_solve(&u->nw, zs, u->tol);
    *iterations += u->nw.iterations;
    if (rc) {
        beam_newton_reset_jacobian(&u->nw);
        u->n_prev = 0; /* retry from the last solution, not the extrapolation */
        guess(u, zs);
        rc = beam_newton_solve(&u->nw, zs, u->tol);
        *iterations += u->nw.iterations;
    }
    if (rc)
        return -1;
    if (memcmp(zs, u->z_last, u->nz * sizeof *zs)) {
        double res[MAX_Z];
        coupled_residual(zs, res, u); /* leave the solution in the rod and u */
    }
    keep_rod_solution(u);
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
    /* t0 + i dt - (t0 + (i - 1) dt) differs from dt by an ulp on many steps:
     * the same step to the predictor, which would otherwise restart (10 %
     * more shooting passes). Only a real change of step restarts it. */
    if (fabs(dt - u->rod->dt) > 1e-9 * dt)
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
static int advance_split(unimorph *u, const model_drive *drive, double t_prev, double t_new,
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

/* The static rod with holders (q = omega = 0): the free-tip BCs under the tip
 * anchor's load and one residual per chord, on (n1, n2, m)(0) and the chord
 * angles. */
static int rest_residual(const double *zs, double *res, void *user)
{
    unimorph *u = user;
    model_cosserat *r = u->rod;
    double z[3], force[2], moment;
    cosserat_unscale(r, zs, z);
    memcpy(r->hphi, zs + 3, u->nh * sizeof *zs);
    cosserat_tip tip;
    cosserat_shoot(r, z, &tip);
    unimorph_holder_tip_load(u, tip.theta, force, &moment, res + 3);
    cosserat_tip_residual(r, &tip, force, moment, res);
    for (size_t i = 0; i < 3 + u->nh; i++)
        if (!isfinite(res[i]))
            return 1;
    return 0;
}

/* The rest state with discrete holders at the rest tension. The chord angles
 * are unknowns with the clamp reactions: with the chords held fixed instead,
 * the tip anchor's pull (~0.16 N at 10 MPa) would be a dead load above the
 * strip's buckling load (0.055 N), and a fixed point on the chords diverges.
 * Tension continuation from the straight strip when the direct solve fails. */
static int holders_rest(unimorph *u, double tension, core_error *err)
{
    model_cosserat *r = u->rod;
    beam_newton nw;
    if (beam_newton_create(&nw, 3 + u->nh, rest_residual, u, 0))
        return core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
    double zs[MAX_Z], res[MAX_Z];
    int rc = -1;
    r->quasi_static = 1;
    for (int steps = 1; steps <= 32 && rc; steps *= 2) {
        memset(zs, 0, sizeof zs);
        for (size_t j = 1; j <= u->nh; j++) { /* the straight strip's holder points */
            r->hP[2 * j] = r->ds * (double)r->hn[j - 1];
            r->hP[2 * j + 1] = r->hh[j - 1];
        }
        unimorph_holder_chords(u, zs + 3);
        rc = 0;
        for (int k = 1; k <= steps && !rc; k++) {
            r->hT = tension * k / steps;
            rc = beam_newton_solve(&nw, zs, 1e-11);
        }
    }
    if (!rc)
        rest_residual(zs, res, u); /* leave the solution in the rod */
    r->quasi_static = 0;
    beam_newton_destroy(&nw);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "unimorph: the rest state with holders "
                              "did not converge (tension %g N)", tension);
    cosserat_commit_rest(r);
    memcpy(u->phi_ok, r->hphi, u->nh * sizeof *u->phi_ok);
    return 0;
}

/* Initial state (spec §3.3): mode MA, xi0 = 1, the wire taut at the rest
 * shape with stress sigma0, eps0 from (3.1), the static beam under
 * n_w sigma0 A h, l0 = l_run(0)/(1 + eps0). */
static int initial_state(unimorph *u, const model_unimorph_options *o, core_error *err)
{
    const core_sma_params *m = &u->sp.mat;
    double T0 = isfinite(o->T0_C) ? o->T0_C : o->ambient_C;
    double sigma0 = o->sigma0_Pa;
    if (!isfinite(sigma0))
        sigma0 = fmax(0.0, m->E_M_Pa * (m->prestrain - m->eps_tr));
    model_sma_fraction f;
    if (model_sma_fraction_of(&u->sp, MODEL_SMA_MA, 1.0, T0, sigma0, &f))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "unimorph: phase kinetics undefined at the initial stress %g MPa",
                              sigma0 * 1e-6);
    double eps0 = m->eps_tr * f.xi + sigma0 / model_sma_modulus(&u->sp, f.xi);
    double force[2] = {0, 0}, sig[MAX_GROUPS], eps[MAX_GROUPS];
    for (size_t k = 0; k < u->n_groups; k++)
        sig[k] = sigma0, eps[k] = eps0;
    double tension = u->runs * sigma0 * unimorph_wire_area(u, eps0);
    unimorph_set_cut_tensions(u, sig, eps);
    double th = 0.0;
    if (u->nh ? holders_rest(u, tension, err)
              : model_cosserat_solve_static(u->rod, force, unimorph_wire_tip_moment(u, tension),
                                            err))
        return -1;
    model_cosserat_tip(u->rod, &th, NULL);
    for (size_t k = 0; k < u->n_groups; k++) {
        wire_group *g = &u->g[k];
        g->mode = MODEL_SMA_MA;
        g->xi0 = 1.0;
        g->eps_step = eps0;
        g->l0 = unimorph_wire_run_length(u, g, th) / (1.0 + eps0);
        g->eps = eps0, g->T = T0, g->sigma = sigma0, g->xi = f.xi;
        g->area = unimorph_wire_area(u, eps0);
        g->W = sigma0 * g->area * eps0 * g->l0;
        hist_rest(&g->hist[H_T], T0);
        hist_rest(&g->hist[H_SIGMA], sigma0);
        hist_rest(&g->hist[H_XI], f.xi);
        hist_rest(&g->hist[H_WORK], g->W);
    }
    hist_rest(&u->tip, th);
    keep_rod_solution(u);
    guess(u, u->z_init);
    return 0;
}

/* The wire groups: the whole wire, or one per segment (spans end to end from
 * the clamp, the last to the tip), and the unknowns 3 + 2 per group. */
static void setup_groups(unimorph *u)
{
    u->n_groups = u->per_segment ? u->n_seg : 1;
    double s0 = 0.0;
    for (size_t k = 0; k < u->n_groups; k++) {
        wire_group *g = &u->g[k];
        g->s0 = s0;
        g->s1 = !u->per_segment || k + 1 == u->n_groups ? u->lb : s0 + u->seg[k].length_m;
        g->h = u->per_segment ? u->seg[k].side * u->seg[k].offset_m : u->h;
        s0 = g->s1;
    }
    u->nz = 3 + 2 * u->n_groups;
}

int unimorph_check_inputs(const core_actuator *a, const double *times, size_t n,
                          const model_unimorph_options *o, core_error *err)
{
    const char *src = a->source_path[0] ? a->source_path : "actuator";
    if (a->type != CORE_ACTUATOR_UNIMORPH && a->type != CORE_ACTUATOR_SERIES)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: the dynamic beam model needs type unimorph or series", src);
    if (a->type == CORE_ACTUATOR_SERIES && !a->n_segments)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: a series actuator needs segments",
                              src);
    if ((a->type == CORE_ACTUATOR_UNIMORPH && !(a->offset_m > 0)) || a->sma.wires < 1 ||
        !(a->sma.diameter_m > 0))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: unimorph needs offset_mm > 0, wires >= 1, diameter_mm > 0",
                              src);
    if (a->wiring == CORE_WIRING_PER_SEGMENT &&
        (a->type != CORE_ACTUATOR_SERIES || a->n_segments > MAX_GROUPS))
        return core_error_set(err, CORE_EXIT_USAGE, "%s: wiring: per_segment needs a series "
                              "actuator of at most %d segments", src, MAX_GROUPS);
    if (a->n_holders && a->wiring == CORE_WIRING_PER_SEGMENT)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: holders_mm needs wiring: continuous "
                              "(one wire through all holders)", src);
    if (!(o->dt_s > 0) || o->nodes < 3)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "unimorph: need dt > 0 and >= 3 nodes (got %g s, %zu)", o->dt_s,
                              o->nodes);
    for (size_t k = 0; k < n; k++)
        if (!isfinite(times[k]) || (k && times[k] < times[k - 1]))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "unimorph: output time %zu (%g s) is not finite and ascending",
                                  k, times[k]);
    for (size_t j = 0; j < a->n_markers; j++)
        if (!(a->markers_mm[j] >= 0 && a->markers_mm[j] <= a->length_m * 1e3 * (1 + 1e-9)))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "%s: marker %zu at %g mm is outside the beam [0, %g] mm",
                                  a->source_path[0] ? a->source_path : "actuator", j,
                                  a->markers_mm[j], a->length_m * 1e3);
    return 0;
}

int unimorph_open(unimorph *u, const core_actuator *a, const model_unimorph_options *o,
                  core_error *err)
{
    memset(u, 0, sizeof *u);
    model_sma_params_init(&u->sp, &a->sma, o->ambient_C);
    u->h = a->offset_m;
    u->d0 = a->sma.diameter_m;
    u->lb = a->length_m;
    u->runs = a->sma.wires;
    if (a->type == CORE_ACTUATOR_SERIES) {
        u->seg = a->segments;
        u->n_seg = a->n_segments;
    }
    u->tol = 1e-9;
    u->convection_scale = 1.0;
    model_cosserat_params cp;
    model_cosserat_params_from_layout(&cp, a);
    if (a->type != CORE_ACTUATOR_SERIES)
        cp.n_segments = 0;
    u->cut = (u->n_seg || cp.holders.glued) && !cp.holders.n; /* holders: explicit loads */
    u->per_segment = cp.wire_groups_per_segment;
    setup_groups(u);
    cp.nodes = o->nodes;
    cp.alpha_B = o->alpha_B;
    cp.rest_curvature_per_m = o->moment_fab_Nm / cp.EJ_Nm2;
    u->rod = model_cosserat_create(&cp, o->dt_s, err);
    if (!u->rod)
        goto fail; /* the rod said why */
    if (cp.holders.glued && unimorph_glued_pieces(u, &cp)) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        goto fail;
    }
    u->nh = u->rod->nh;
    u->nz += u->nh;
    if (beam_newton_create(&u->nw, u->nz, coupled_residual, u, 1)) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        goto fail;
    }
    if (initial_state(u, o, err))
        goto fail;
    u->naive = o->naive_newton; /* after initial_state: z_init is set */
    return 0;
fail:
    unimorph_close(u);
    return -1;
}

void unimorph_close(unimorph *u)
{
    if (u->nw.kmem)
        beam_newton_destroy(&u->nw);
    model_cosserat_destroy(u->rod);
    free(u->piece_s);
    free(u->piece_h);
    free(u->piece_hs);
    memset(u, 0, sizeof *u);
}

int unimorph_advance_step(unimorph *u, const model_drive *drive, double t_prev, double t_new,
                          const double *bp, size_t n_bp, const model_unimorph_options *o,
                          counters *c, double *t_fail)
{
    for (size_t g = 0; g < u->n_groups; g++) /* lagged one step */
        u->g[g].h_c = u->convection_scale * mean_convection(u, &u->g[g], u->g[g].hist[H_T].h1);
    return advance_split(u, drive, t_prev, t_new, bp, n_bp, o, c, t_fail);
}
