/* trajectory.c — the actuator's motion and wire state on a uniform 1 ms
 * grid (wave time), from the project's model (model/model.h:
 * model_unimorph_simulate, model_linear_simulate) or, as a fallback, from
 * the kinematic stand-in of motion.c. Frames and log samples interpolate
 * in it. */
#include "samples_internal.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int samples_traj_alloc(samples_traj *t, size_t n, size_t n_markers, double t0_s, double dt_s)
{
    memset(t, 0, sizeof *t);
    t->n = n;
    t->n_markers = n_markers;
    t->t0_s = t0_s;
    t->dt_s = dt_s;
    t->mx = malloc(n * n_markers * sizeof(double));
    t->my = malloc(n * n_markers * sizeof(double));
    t->tip_angle_rad = malloc(n * sizeof(double));
    t->strain = malloc(n * sizeof(double));
    t->temperature_C = malloc(n * sizeof(double));
    t->stress_Pa = malloc(n * sizeof(double));
    t->xi = malloc(n * sizeof(double));
    return t->mx && t->my && t->tip_angle_rad && t->strain && t->temperature_C && t->stress_Pa &&
                   t->xi
               ? 0
               : -1;
}

void samples_traj_free(samples_traj *t)
{
    free(t->mx);
    free(t->my);
    free(t->tip_angle_rad);
    free(t->strain);
    free(t->temperature_C);
    free(t->stress_Pa);
    free(t->xi);
    memset(t, 0, sizeof *t);
}

/* Grid position of time t: index i and weight f of i + 1 (ends held). */
static void locate(const samples_traj *t, double time_s, size_t *i, double *f)
{
    double x = (time_s - t->t0_s) / t->dt_s;
    if (x <= 0) {
        *i = 0, *f = 0;
        return;
    }
    *i = (size_t)x;
    if (*i + 1 >= t->n) {
        *i = t->n - 1, *f = 0;
        return;
    }
    *f = x - (double)*i;
}

static double lerp(const double *v, size_t i, double f, size_t n_total)
{
    return f == 0 || i + 1 >= n_total ? v[i] : v[i] + f * (v[i + 1] - v[i]);
}

void samples_traj_at(const samples_traj *t, double time_s, samples_traj_state *s)
{
    size_t i;
    double f;
    locate(t, time_s, &i, &f);
    s->tip_angle_rad = lerp(t->tip_angle_rad, i, f, t->n);
    s->strain = lerp(t->strain, i, f, t->n);
    s->temperature_C = lerp(t->temperature_C, i, f, t->n);
    s->stress_Pa = lerp(t->stress_Pa, i, f, t->n);
    s->xi = lerp(t->xi, i, f, t->n);
    size_t m = t->n_markers;
    for (size_t j = 0; j < m; j++) {
        const double *x = t->mx + i * m + j, *y = t->my + i * m + j;
        int last = f == 0 || i + 1 >= t->n;
        s->mx[j] = last ? x[0] : x[0] + f * (x[m] - x[0]);
        s->my[j] = last ? y[0] : y[0] + f * (y[m] - y[0]);
    }
}

/* --- The kinematic stand-in ---------------------------------------------- */

static void arc_point(double kappa, double s, double *x, double *y)
{
    if (fabs(kappa * s) < 1e-9) {
        *x = s;
        *y = 0.5 * kappa * s * s;
        return;
    }
    *x = sin(kappa * s) / kappa;
    *y = (1.0 - cos(kappa * s)) / kappa;
}

/* Wire strain of the linear rig: martensite under the bias load
 * (eps_tr + sigma/E_M) to austenite (sigma/E_A): about 12 mm on 272 mm. */
static double standin_linear_strain(const core_actuator *a, double activation, double *sigma)
{
    const core_sma_params *m = &a->sma;
    double area = M_PI * m->diameter_m * m->diameter_m / 4;
    *sigma = a->bias_mass_kg * 9.81 / area;
    double eps_M = m->eps_tr + *sigma / m->E_M_Pa, eps_A = *sigma / m->E_A_Pa;
    return eps_M - activation * (eps_M - eps_A);
}

int samples_traj_standin(samples_traj *t, const core_actuator *a, const samples_wave *w,
                         double kappa_fab_per_mm, double kappa_act_per_mm, double t0_s,
                         double dt_s, size_t n, core_error *err)
{
    samples_motion m;
    if (samples_motion_run(&m, w, t0_s, dt_s, n, 21.0, err))
        return -1;
    if (samples_traj_alloc(t, n, a->n_markers, t0_s, dt_s)) {
        samples_motion_free(&m);
        samples_traj_free(t);
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory for the motion");
    }
    int linear = a->type == CORE_ACTUATOR_LINEAR;
    for (size_t i = 0; i < n; i++) {
        double act = m.activation[i];
        t->temperature_C[i] = m.temperature_C[i];
        t->xi[i] = 1.0 - act;
        double *mx = t->mx + i * a->n_markers, *my = t->my + i * a->n_markers;
        if (linear) {
            t->strain[i] = standin_linear_strain(a, act, &t->stress_Pa[i]);
            t->tip_angle_rad[i] = 0;
            for (size_t j = 0; j < a->n_markers; j++)
                mx[j] = a->markers_mm[j] * (1 + t->strain[i]), my[j] = 0;
        } else {
            double kappa = kappa_fab_per_mm + act * kappa_act_per_mm;
            t->strain[i] = NAN;
            t->stress_Pa[i] = NAN; /* the stand-in has no stress */
            t->tip_angle_rad[i] = kappa * a->length_m * 1e3;
            for (size_t j = 0; j < a->n_markers; j++)
                arc_point(kappa, a->markers_mm[j], &mx[j], &my[j]);
        }
    }
    samples_motion_free(&m);
    snprintf(t->model, sizeof t->model,
             "kinematic stand-in (samples/motion.c): %s following the Joule drive through a "
             "first-order lag",
             linear ? "wire strain" : "constant-curvature arcs");
    return 0;
}

/* --- The project's model -------------------------------------------------- */

int samples_traj_model(samples_traj *t, const core_actuator *a, const samples_wave *w,
                       double kappa_fab_per_mm, double ambient_C, double t0_s, double dt_s,
                       size_t n, core_error *err)
{
    const model_drive drive = w->drive;
    double *times = malloc(n * sizeof *times);
    if (!times || samples_traj_alloc(t, n, a->n_markers, t0_s, dt_s)) {
        free(times);
        samples_traj_free(t);
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory for the motion");
    }
    for (size_t i = 0; i < n; i++)
        times[i] = t0_s + (double)i * dt_s;
    int rc;
    const model_sma_trace *sma = NULL;
    model_unimorph_result *ur = NULL;
    model_linear_result *lr = NULL;
    if (a->type == CORE_ACTUATOR_LINEAR) {
        model_linear_params lp;
        model_linear_params_init(&lp, a, ambient_C);
        model_linear_options lo;
        model_linear_options_default(&lo);
        lo.t0_s = t0_s;
        rc = model_linear_simulate(&lp, &drive, times, n, &lo, &lr, err);
        if (!rc) {
            sma = lr->sma;
            for (size_t i = 0; i < n; i++) {
                t->strain[i] = lr->strain[i];
                t->tip_angle_rad[i] = 0;
                for (size_t j = 0; j < a->n_markers; j++) {
                    t->mx[i * a->n_markers + j] = a->markers_mm[j] * (1 + lr->strain[i]);
                    t->my[i * a->n_markers + j] = 0;
                }
            }
            snprintf(t->model, sizeof t->model,
                     "model_linear_simulate (model/model.h, seed ch. 3: hybrid SMA + bias mass)");
        }
    } else {
        model_unimorph_options uo;
        model_unimorph_options_default(&uo);
        uo.ambient_C = ambient_C;
        uo.t0_s = t0_s;
        uo.moment_fab_Nm =
            model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m) * kappa_fab_per_mm * 1e3;
        rc = model_unimorph_simulate(a, &drive, times, n, &uo, &ur, err);
        if (!rc) {
            sma = ur->sma;
            memcpy(t->mx, ur->x_mm, n * a->n_markers * sizeof(double));
            memcpy(t->my, ur->y_mm, n * a->n_markers * sizeof(double));
            memcpy(t->tip_angle_rad, ur->tip_angle_rad, n * sizeof(double));
            for (size_t i = 0; i < n; i++)
                t->strain[i] = NAN;
            snprintf(t->model, sizeof t->model,
                     "model_unimorph_simulate (model/model.h, seed ch. 3: dynamic Cosserat + "
                     "hybrid SMA), fabrication moment %.4g N m",
                     uo.moment_fab_Nm);
        }
    }
    if (!rc)
        for (size_t i = 0; i < n; i++) {
            t->temperature_C[i] = sma->temperature_C[i];
            t->stress_Pa[i] = sma->stress_Pa[i];
            t->xi[i] = sma->xi[i];
        }
    model_unimorph_result_destroy(ur);
    model_linear_result_destroy(lr);
    free(times);
    if (rc)
        samples_traj_free(t);
    return rc;
}

double samples_resistivity(const core_sma_params *p, double xi, double T_C)
{
    model_sma_params mp;
    model_sma_params_init(&mp, p, 21.0);
    return model_sma_resistivity(&mp, xi, T_C); /* (3.14)-(3.16) */
}
