/* unimorph_dynamic.c — model_unimorph_simulate: the coupled unimorph
 * (unimorph_coupled.c) stepped over a time span and sampled at the
 * requested times, and its model.csv. */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void model_unimorph_options_default(model_unimorph_options *o)
{
    memset(o, 0, sizeof *o);
    o->nodes = 101;
    o->dt_s = 0.025;
    o->alpha_B = -0.2;
    o->ambient_C = 21.0;
    o->T0_C = NAN;
    o->sigma0_Pa = NAN;
    o->moment_fab_Nm = 0.0;
    o->t0_s = NAN;
    o->dead_band = 1e-3;
    o->max_halvings = 4;
    o->tol_mm = 0.0;
}

void model_unimorph_result_destroy(model_unimorph_result *r)
{
    if (!r)
        return;
    free(r->time_s);
    free(r->marker_s_m);
    free(r->x_mm);
    free(r->y_mm);
    free(r->tip_x_mm);
    free(r->tip_y_mm);
    free(r->tip_angle_rad);
    free(r->max_curvature_per_m);
    free(r->resistance_ohm);
    for (size_t g = 1; r->group_sma && g < r->n_groups; g++)
        model_sma_trace_destroy(r->group_sma[g]);
    free(r->group_sma);
    model_sma_trace_destroy(r->sma);
    free(r);
}

static model_unimorph_result *result_create(size_t n, size_t n_markers, size_t n_groups)
{
    model_unimorph_result *r = calloc(1, sizeof *r);
    if (!r)
        return NULL;
    r->n_times = n;
    r->n_markers = n_markers;
    size_t nm = (n * n_markers) > 0 ? n * n_markers : 1;
    r->time_s = calloc(n ? n : 1, sizeof *r->time_s);
    r->marker_s_m = calloc(n_markers ? n_markers : 1, sizeof *r->marker_s_m);
    r->x_mm = calloc(nm, sizeof *r->x_mm);
    r->y_mm = calloc(nm, sizeof *r->y_mm);
    r->tip_x_mm = calloc(n ? n : 1, sizeof *r->tip_x_mm);
    r->tip_y_mm = calloc(n ? n : 1, sizeof *r->tip_y_mm);
    r->tip_angle_rad = calloc(n ? n : 1, sizeof *r->tip_angle_rad);
    r->max_curvature_per_m = calloc(n ? n : 1, sizeof *r->max_curvature_per_m);
    r->resistance_ohm = calloc(n ? n : 1, sizeof *r->resistance_ohm);
    r->sma = model_sma_trace_create(n);
    r->group_sma = calloc(n_groups, sizeof *r->group_sma);
    int groups_ok = r->group_sma != NULL;
    if (groups_ok) {
        r->n_groups = n_groups;
        r->group_sma[0] = r->sma;
        for (size_t g = 1; g < n_groups; g++)
            groups_ok &= (r->group_sma[g] = model_sma_trace_create(n)) != NULL;
    }
    if (!r->time_s || !r->marker_s_m || !r->x_mm || !r->y_mm || !r->tip_x_mm || !r->tip_y_mm ||
        !r->tip_angle_rad || !r->max_curvature_per_m || !r->resistance_ohm || !r->sma ||
        !groups_ok) {
        model_unimorph_result_destroy(r);
        return NULL;
    }
    return r;
}

/* One sampled level: marker positions, tip, SMA state. */
typedef struct level {
    double t;
    double *xy; /* 2 * (n_markers + 1): markers then the tip */
    double tip_angle, max_curvature, resistance;
    double T[MAX_GROUPS], sigma[MAX_GROUPS], xi[MAX_GROUPS];
    model_sma_mode mode[MAX_GROUPS];
} level;

static void sample_level(const unimorph *u, const model_unimorph_result *res, double t,
                         level *lv)
{
    size_t nm = res->n_markers;
    lv->t = t;
    for (size_t j = 0; j < nm; j++)
        model_cosserat_point(u->rod, res->marker_s_m[j], &lv->xy[2 * j], &lv->xy[2 * j + 1],
                             NULL);
    model_cosserat_point(u->rod, u->lb, &lv->xy[2 * nm], &lv->xy[2 * nm + 1], &lv->tip_angle);
    lv->max_curvature = 0.0;
    for (size_t k = 0; k < u->rod->n; k++) {
        double a = fabs(u->rod->u[k]);
        lv->max_curvature = a > lv->max_curvature ? a : lv->max_curvature;
    }
    lv->resistance = 0.0;
    for (size_t k = 0; k < u->n_groups; k++) {
        const wire_group *g = &u->g[k];
        lv->T[k] = g->hist[H_T].h1;
        lv->sigma[k] = g->hist[H_SIGMA].h1;
        lv->xi[k] = g->hist[H_XI].h1;
        lv->mode[k] = g->mode;
        /* R = n_w rho_e l / A_cs per group (runs in series), R_total the sum (§4.3) */
        lv->resistance += u->runs * model_sma_resistivity(&u->sp, g->xi, g->T) * g->l0 *
                          (1.0 + g->eps) / g->area;
    }
}

/* Writes output k by linear interpolation between levels a and b. */
static void emit(model_unimorph_result *res, size_t k, double t, const level *a, const level *b)
{
    double w = b->t > a->t ? (t - a->t) / (b->t - a->t) : 1.0;
    w = w < 0 ? 0 : (w > 1 ? 1 : w);
    size_t nm = res->n_markers;
    for (size_t j = 0; j < nm; j++) {
        res->x_mm[k * nm + j] = 1e3 * ((1 - w) * a->xy[2 * j] + w * b->xy[2 * j]);
        res->y_mm[k * nm + j] = 1e3 * ((1 - w) * a->xy[2 * j + 1] + w * b->xy[2 * j + 1]);
    }
    res->tip_x_mm[k] = 1e3 * ((1 - w) * a->xy[2 * nm] + w * b->xy[2 * nm]);
    res->tip_y_mm[k] = 1e3 * ((1 - w) * a->xy[2 * nm + 1] + w * b->xy[2 * nm + 1]);
    res->tip_angle_rad[k] = (1 - w) * a->tip_angle + w * b->tip_angle;
    res->max_curvature_per_m[k] = (1 - w) * a->max_curvature + w * b->max_curvature;
    res->resistance_ohm[k] = (1 - w) * a->resistance + w * b->resistance;
    for (size_t g = 0; g < res->n_groups; g++) {
        model_sma_trace *tr = res->group_sma[g];
        tr->time_s[k] = t;
        tr->temperature_C[k] = (1 - w) * a->T[g] + w * b->T[g];
        tr->stress_Pa[k] = (1 - w) * a->sigma[g] + w * b->sigma[g];
        tr->xi[k] = (1 - w) * a->xi[g] + w * b->xi[g];
        tr->mode[k] = w < 1 ? a->mode[g] : b->mode[g];
    }
}

/* Output k, and the caller told of it (options->on_sample). */
static void output(model_unimorph_result *res, const model_unimorph_options *o, size_t k,
                   double t, const level *a, const level *b)
{
    emit(res, k, t, a, b);
    size_t nm = res->n_markers;
    if (o->on_sample)
        o->on_sample(o->on_sample_user, k, res->x_mm + k * nm, res->y_mm + k * nm, nm);
}

int model_unimorph_simulate(const core_actuator *a, const model_drive *drive,
                            const double *times_s, size_t n,
                            const model_unimorph_options *options,
                            model_unimorph_result **out, core_error *err)
{
    model_unimorph_options o;
    if (options)
        o = *options;
    else
        model_unimorph_options_default(&o);
    *out = NULL;
    if (unimorph_check_inputs(a, times_s, n, &o, err))
        return -1;
    unimorph u;
    if (unimorph_open(&u, a, &o, err))
        return -1;
    model_unimorph_result *res = result_create(n, a->n_markers, u.n_groups);
    size_t nm = a->n_markers;
    double *levels = malloc(4 * (nm + 1) * sizeof *levels);
    int rc = -1;
    if (!res || !levels) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        goto done;
    }
    for (size_t j = 0; j < nm; j++)
        res->marker_s_m[j] = a->markers_mm[j] * 1e-3;
    double t0 = isfinite(o.t0_s) ? o.t0_s : (n && times_s[0] < 0 ? times_s[0] : 0.0);
    double t_end = n ? times_s[n - 1] : t0;
    level prev = {.xy = levels}, cur = {.xy = levels + 2 * (nm + 1)};
    sample_level(&u, res, t0, &prev);
    size_t k = 0;
    for (; k < n && times_s[k] <= t0; k++) {
        res->time_s[k] = times_s[k];
        output(res, &o, k, times_s[k], &prev, &prev);
    }
    counters c = {0, 0, 0, 0, 0};
    double bp[8];
    size_t n_bp = model_drive_breakpoints(drive, bp, 8);
    n_bp = n_bp > 8 ? 8 : n_bp;
    long total_steps = (long)ceil((t_end - t0) / o.dt_s - 1e-9);
    for (long i = 1; i <= total_steps; i++) {
        double t_prev = t0 + (double)(i - 1) * o.dt_s, t_new = t0 + (double)i * o.dt_s;
        double t_fail = t_new;
        if (unimorph_advance_step(&u, drive, t_prev, t_new, bp, n_bp, &o, &c, &t_fail)) {
            core_error_set(err, CORE_EXIT_FAILURE,
                           "unimorph: time step did not converge at t = %.6g s (dt down to "
                           "%g s; I = %g A, T = %.6g C, sigma = %.6g MPa, mode %s)", t_fail,
                           o.dt_s / (double)(1 << o.max_halvings),
                           model_drive_current(drive, t_fail), u.g[0].hist[H_T].h1,
                           u.g[0].hist[H_SIGMA].h1 * 1e-6, model_sma_mode_name(u.g[0].mode));
            goto done;
        }
        sample_level(&u, res, t_new, &cur);
        for (; k < n && times_s[k] <= t_new + 1e-12; k++) {
            res->time_s[k] = times_s[k];
            output(res, &o, k, times_s[k], &prev, &cur);
        }
        level tmp = prev;
        prev = cur;
        cur = tmp;
    }
    res->steps = c.steps;
    res->newton_iterations = c.iterations;
    res->mode_switches = c.switches;
    res->retries = c.retries;
    res->refined = c.refined;
    res->evaluations = model_cosserat_evaluations(u.rod);
    *out = res;
    res = NULL;
    rc = 0;
done:
    unimorph_close(&u);
    model_unimorph_result_destroy(res);
    free(levels);
    return rc;
}

int model_unimorph_csv_open(core_csv_writer *w, const char *path, core_error *err)
{
    static const char *const cols[] = {"frame", "time_s", "marker", "x_mm", "y_mm"};
    return core_csv_open(w, path, cols, 5, err);
}

int model_unimorph_csv_rows(core_csv_writer *w, const double *time_s, const double *x_mm,
                            const double *y_mm, size_t n_markers, size_t k0, size_t k1,
                            core_error *err)
{
    for (size_t k = k0; k < k1; k++)
        for (size_t j = 0; j < n_markers; j++) {
            core_csv_integer(w, (long long)k);
            core_csv_number(w, time_s[k]);
            core_csv_integer(w, (long long)j);
            core_csv_number(w, x_mm[k * n_markers + j]);
            core_csv_number(w, y_mm[k * n_markers + j]);
            if (core_csv_end_row(w, err))
                return -1;
        }
    return 0;
}

int model_unimorph_write_csv(const model_unimorph_result *r, const char *path, core_error *err)
{
    core_csv_writer w;
    if (model_unimorph_csv_open(&w, path, err))
        return -1;
    if (model_unimorph_csv_rows(&w, r->time_s, r->x_mm, r->y_mm, r->n_markers, 0, r->n_times,
                                err)) {
        core_csv_abort(&w);
        return -1;
    }
    return core_csv_close(&w, err);
}
