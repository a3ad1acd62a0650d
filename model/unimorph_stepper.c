/* unimorph_stepper.c — the coupled unimorph one fixed step at a time
 * (model_unimorph_stepper_*): the same solver as model_unimorph_simulate
 * (unimorph_coupled.c), with the current of each step given by the caller,
 * and the copy / thermal correction a state estimator needs. */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct model_unimorph_stepper {
    unimorph u; /* first: its solver's user pointer is the struct's address */
    model_unimorph_options o;
    double t0, t; /* t = t0 + steps dt: the grid of model_unimorph_simulate */
    long steps;
};

model_unimorph_stepper *model_unimorph_stepper_create(const core_actuator *a,
                                                      const model_unimorph_options *options,
                                                      double t0_s, core_error *err)
{
    model_unimorph_stepper *s = calloc(1, sizeof *s);
    if (!s) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        return NULL;
    }
    if (options)
        s->o = *options;
    else
        model_unimorph_options_default(&s->o);
    s->o.t0_s = t0_s;
    if (unimorph_check_inputs(a, &t0_s, 1, &s->o, err) || unimorph_open(&s->u, a, &s->o, err)) {
        free(s);
        return NULL;
    }
    s->t0 = s->t = t0_s;
    return s;
}

void model_unimorph_stepper_destroy(model_unimorph_stepper *s)
{
    if (!s)
        return;
    unimorph_close(&s->u);
    free(s);
}

/* The rod's state and histories (its constants and solver stay). */
static void rod_copy_state(model_cosserat *d, const model_cosserat *r)
{
    size_t n = r->n;
    memcpy(d->Y, r->Y, n * ROD_STATES * sizeof *d->Y);
    memcpy(d->u, r->u, n * sizeof *d->u);
    memcpy(d->h1, r->h1, n * ROD_HIST * sizeof *d->h1);
    memcpy(d->h2, r->h2, n * ROD_HIST * sizeof *d->h2);
    memcpy(d->hr, r->hr, n * ROD_HIST * sizeof *d->hr);
    memcpy(d->yh, r->yh, n * ROD_HIST * sizeof *d->yh);
    memcpy(d->node, r->node, n * ROD_PROPS * sizeof *d->node); /* 1/(K + c0 B) follows dt */
    if (r->group_T)
        memcpy(d->group_T, r->group_T, r->p.n_segments * sizeof *d->group_T);
    if (r->nh) {
        memcpy(d->hphi, r->hphi, r->nh * sizeof *d->hphi);
        memcpy(d->hP, r->hP, 2 * (r->nh + 1) * sizeof *d->hP);
    }
    d->dt = r->dt;
    d->c0 = r->c0, d->c1 = r->c1, d->c2 = r->c2, d->d1 = r->d1;
    d->quasi_static = r->quasi_static;
    d->wire_T = r->wire_T;
    d->hT = r->hT;
    memcpy(d->tip_force, r->tip_force, sizeof d->tip_force);
    d->tip_moment = r->tip_moment;
}

void model_unimorph_stepper_copy(model_unimorph_stepper *dst, const model_unimorph_stepper *src)
{
    unimorph keep = dst->u; /* its own rod, solver and (equal) wire pieces */
    dst->u = src->u;
    dst->u.rod = keep.rod;
    dst->u.nw = keep.nw;
    dst->u.piece_s = keep.piece_s, dst->u.piece_h = keep.piece_h, dst->u.piece_hs = keep.piece_hs;
    rod_copy_state(dst->u.rod, src->u.rod);
    dst->o = src->o;
    dst->t0 = src->t0, dst->t = src->t, dst->steps = src->steps;
}

int model_unimorph_stepper_step(model_unimorph_stepper *s, double current_A, core_error *err)
{
    model_drive hold;
    memset(&hold, 0, sizeof hold);
    hold.kind = MODEL_DRIVE_STEP; /* floor = peak: a constant current */
    hold.floor_A = hold.peak_A = current_A;
    counters c = {0, 0, 0, 0, 0};
    double t_new = s->t0 + (double)(s->steps + 1) * s->o.dt_s, t_fail = t_new;
    if (unimorph_advance_step(&s->u, &hold, s->t, t_new, NULL, 0, &s->o, &c, &t_fail))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "unimorph: time step did not converge at t = %.6g s (I = %g A, "
                              "T = %.6g C, sigma = %.6g MPa)", t_fail, current_A,
                              s->u.g[0].hist[H_T].h1, s->u.g[0].hist[H_SIGMA].h1 * 1e-6);
    s->t = t_new;
    s->steps++;
    return 0;
}

double model_unimorph_stepper_time(const model_unimorph_stepper *s)
{
    return s->t;
}

double model_unimorph_stepper_dt(const model_unimorph_stepper *s)
{
    return s->o.dt_s;
}

/* R = n_w rho_e l / A_cs per group (runs in series), as sample_level. */
static double group_resistance(const unimorph *u, const wire_group *g, double xi, double T)
{
    return u->runs * model_sma_resistivity(&u->sp, xi, T) * g->l0 * (1.0 + g->eps) / g->area;
}

void model_unimorph_stepper_state(const model_unimorph_stepper *s, model_unimorph_state *out)
{
    const unimorph *u = &s->u;
    const wire_group *g = &u->g[0];
    double x, y, th;
    model_cosserat_point(u->rod, u->lb, &x, &y, &th);
    out->tip_x_mm = 1e3 * x;
    out->tip_y_mm = 1e3 * y;
    out->tip_angle_rad = th;
    out->temperature_C = g->hist[H_T].h1;
    out->stress_Pa = g->hist[H_SIGMA].h1;
    out->xi = g->hist[H_XI].h1;
    out->xi0 = g->xi0;
    out->mode = g->mode;
    out->resistance_ohm = 0.0;
    for (size_t k = 0; k < u->n_groups; k++)
        out->resistance_ohm += group_resistance(u, &u->g[k], u->g[k].xi, u->g[k].T);
}

void model_unimorph_stepper_points(const model_unimorph_stepper *s, const double *s_m, size_t n,
                                   double *x_mm, double *y_mm)
{
    for (size_t j = 0; j < n; j++) {
        model_cosserat_point(s->u.rod, s_m[j], &x_mm[j], &y_mm[j], NULL);
        x_mm[j] *= 1e3;
        y_mm[j] *= 1e3;
    }
}

/* Shifts a history by d: the value moves, its rate is kept. */
static void hist_shift(scalar_hist *h, double d)
{
    h->h1 += d;
    h->h2 += d;
}

/* The phase history variable that gives fraction xi at (mode, T, sigma):
 * xi is affine in xi0 there (the jump map of spec §2.5 inverted); xi0 as
 * it was where xi does not depend on it. */
static double xi0_for(const unimorph *u, const wire_group *g, double T, double sigma, double xi)
{
    model_sma_fraction f0, f1;
    if (model_sma_fraction_of(&u->sp, g->mode, 0.0, T, sigma, &f0) ||
        model_sma_fraction_of(&u->sp, g->mode, 1.0, T, sigma, &f1))
        return g->xi0;
    double slope = f1.xi - f0.xi;
    if (!(fabs(slope) > 1e-9))
        return g->xi0;
    return fmin(1.0, fmax(0.0, (fmin(1.0, fmax(0.0, xi)) - f0.xi) / slope));
}

void model_unimorph_stepper_set_thermal(model_unimorph_stepper *s, double temperature_C,
                                        double xi)
{
    unimorph *u = &s->u;
    wire_group *g = &u->g[0];
    double dT = temperature_C - g->hist[H_T].h1;
    hist_shift(&g->hist[H_T], dT);
    g->T = temperature_C;
    for (int i = 0; i < 2; i++) /* the predictor's T of the last two steps */
        u->z_prev[i][4] += dT / TEMP_SCALE;
    double sigma = fmax(0.0, g->hist[H_SIGMA].h1);
    if (!isnan(xi))
        g->xi0 = xi0_for(u, g, temperature_C, sigma, xi);
    model_sma_fraction f;
    if (model_sma_fraction_of(&u->sp, g->mode, g->xi0, temperature_C, sigma, &f))
        return;
    hist_shift(&g->hist[H_XI], f.xi - g->hist[H_XI].h1);
    g->xi = f.xi;
}

double model_unimorph_stepper_resistance_at(const model_unimorph_stepper *s,
                                            double temperature_C, double xi)
{
    const unimorph *u = &s->u;
    const wire_group *g = &u->g[0];
    model_sma_fraction f;
    if (isnan(xi) && !model_sma_fraction_of(&u->sp, g->mode, g->xi0, temperature_C,
                                            fmax(0.0, g->hist[H_SIGMA].h1), &f))
        xi = f.xi; /* the kinetics at T */
    double r = group_resistance(u, g, xi, temperature_C);
    for (size_t k = 1; k < u->n_groups; k++)
        r += group_resistance(u, &u->g[k], u->g[k].xi, u->g[k].T);
    return r;
}

void model_unimorph_stepper_set_convection_scale(model_unimorph_stepper *s, double scale)
{
    s->u.convection_scale = scale;
}

double model_unimorph_stepper_convection_scale(const model_unimorph_stepper *s)
{
    return s->u.convection_scale;
}
