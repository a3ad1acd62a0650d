/* cosserat_rod.c — the planar dynamic Cosserat rod: Kelvin-Voigt law
 * (3.39)-(3.41), BDF-alpha in time (3.42)-(3.43), shooting on (n1, n2, m)(0)
 * for the spatial system (cosserat_shoot.c) on the sections of
 * cosserat_sections.c; the solved shape's queries. */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>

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
    cosserat_node_properties(r);
    if (p->holders.n && cosserat_holder_nodes(r, err)) {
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
