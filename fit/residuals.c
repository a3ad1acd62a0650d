/* residuals.c — the weighted residuals of one recording under one set of
 * parameter values, and a small pool of threads that evaluates many such
 * (values, recording) jobs at once: the model functions are pure (each
 * simulation makes its own SUNDIALS context), so jobs share nothing but
 * their read-only inputs. */
#include "fit_internal.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* A failed simulation's residual: large against any tracking error, so the
 * trust region steps back from the values that broke the model. */
#define FAILED_RESIDUAL_MM 100.0

static int frame_modelled(const fit_recording *r, size_t k)
{
    return isfinite(r->time_s[k]) && isfinite(r->current_A[k]);
}

static double median_quality(const fit_recording *r)
{
    size_t n = 0, total = r->n_frames * r->n_markers;
    double *q = malloc((total + 1) * sizeof *q);
    if (!q)
        return NAN;
    for (size_t i = 0; i < total; i++)
        if (isfinite(r->quality_px[i]) && r->quality_px[i] > 0)
            q[n++] = r->quality_px[i];
    for (size_t i = 1; i < n; i++) /* insertion sort is fine for a one-off */
        for (size_t j = i; j > 0 && q[j - 1] > q[j]; j--) {
            double t = q[j];
            q[j] = q[j - 1];
            q[j - 1] = t;
        }
    double m = n ? q[n / 2] : NAN;
    free(q);
    return m;
}

/* The tracked strain anchored at a zero model strain is (span - span at the
 * anchor)/l0: exactly how a relative scale error moves it. */
static int strain_scale_derivative(fit_layout *L, const fit_recording *r)
{
    size_t nf = r->n_frames;
    double *zero = malloc(2 * nf * sizeof *zero + 1);
    L->dstrain_ds = malloc((L->n_samples + 1) * sizeof *L->dstrain_ds);
    if (!zero || !L->dstrain_ds) {
        free(zero);
        return -1;
    }
    for (size_t k = 0; k < nf; k++)
        zero[k] = frame_modelled(r, k) ? 0.0 : NAN;
    fit_frames f = fit_recording_frames(r);
    fit_measured_strain(&f, zero, r->actuator.wire_length_m * 1e3, zero + nf);
    for (size_t i = 0; i < L->n_samples; i++)
        L->dstrain_ds[i] = isfinite(zero[nf + L->frame[i]]) ? zero[nf + L->frame[i]] : 0.0;
    free(zero);
    return 0;
}

int fit_layout_init(fit_layout *L, const fit_recording *r)
{
    memset(L, 0, sizeof *L);
    L->is_linear = r->actuator.type == CORE_ACTUATOR_LINEAR;
    L->per_sample = L->is_linear ? 1 : 2 * r->n_markers;
    for (size_t k = 0; k < r->n_frames; k++)
        L->n_samples += frame_modelled(r, k);
    L->n = L->n_samples * L->per_sample;
    L->weight = malloc((L->n + 1) * sizeof *L->weight);
    L->frame = malloc((L->n_samples + 1) * sizeof *L->frame);
    if (!L->weight || !L->frame)
        return -1;
    double qm = median_quality(r);
    size_t i = 0, nm = r->n_markers;
    for (size_t k = 0; k < r->n_frames; k++) {
        if (!frame_modelled(r, k))
            continue;
        L->frame[i / L->per_sample] = k;
        for (size_t j = 0; j < L->per_sample; j++, i++) {
            if (L->is_linear) {
                L->weight[i] = 1.0; /* zeroed where the strain is not measured */
                continue;
            }
            size_t m = k * nm + j / 2;
            double q = r->quality_px[m], w = 1.0;
            if (isfinite(q) && q > 0 && isfinite(qm))
                w = fmin(10.0, fmax(0.1, qm / q));
            L->weight[i] = isfinite(r->x_mm[m]) && isfinite(r->y_mm[m]) ? w : 0.0;
        }
    }
    return L->is_linear ? strain_scale_derivative(L, r) : 0;
}

void fit_layout_free(fit_layout *L)
{
    free(L->weight);
    free(L->frame);
    free(L->dstrain_ds);
    memset(L, 0, sizeof *L);
}

int fit_actuator_at(const fit_recording *r, const fit_param *params, size_t n,
                    const double *values, core_actuator *a, double *ambient_C, core_error *err)
{
    if (core_actuator_copy(a, &r->actuator))
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    *ambient_C = r->ambient_C;
    for (size_t i = 0; values && i < n; i++)
        if (fit_param_set(params[i].def, a, ambient_C, values[i], err)) {
            core_actuator_free(a);
            return -1;
        }
    return 0;
}

int fit_model_frames(const fit_recording *r, const fit_param *params, size_t n,
                     const double *values, double *x_mm, double *y_mm, double *strain,
                     double *measured_strain, core_error *err)
{
    core_actuator a;
    double ambient;
    if (fit_actuator_at(r, params, n, values, &a, &ambient, err))
        return -1;
    fit_frames f = fit_recording_frames(r);
    fit_prediction p;
    int rc = fit_predict(&a, ambient, &f, &p, err);
    if (!rc) {
        fit_prediction_frames(&p, &f, x_mm, y_mm, strain);
        if (strain && measured_strain)
            fit_measured_strain(&f, strain, a.wire_length_m * 1e3, measured_strain);
    }
    fit_prediction_free(&p);
    core_actuator_free(&a);
    return rc;
}

int fit_residuals(const fit_recording *r, const fit_layout *L, const fit_param *params, size_t n,
                  const double *values, double *out)
{
    size_t nf = r->n_frames, nm = r->n_markers;
    double *buf = malloc((L->is_linear ? 2 * nf : 2 * nf * nm) * sizeof *buf + 1);
    core_error err;
    core_error_clear(&err);
    int rc = buf ? 0 : -1;
    double *x = buf, *y = buf ? buf + nf * nm : NULL, *s = buf, *ms = buf ? buf + nf : NULL;
    if (!rc)
        rc = L->is_linear ? fit_model_frames(r, params, n, values, NULL, NULL, s, ms, &err)
                          : fit_model_frames(r, params, n, values, x, y, NULL, NULL, &err);
    size_t i = 0;
    for (size_t k = 0; k < nf; k++) {
        if (!frame_modelled(r, k))
            continue;
        for (size_t j = 0; j < L->per_sample; j++, i++) {
            double d;
            if (rc)
                d = FAILED_RESIDUAL_MM;
            else if (L->is_linear)
                d = ms[k] - s[k];
            else
                d = j % 2 == 0 ? x[k * nm + j / 2] - r->x_mm[k * nm + j / 2]
                               : y[k * nm + j / 2] - r->y_mm[k * nm + j / 2];
            out[i] = isfinite(d) ? L->weight[i] * d : 0.0;
        }
    }
    free(buf);
    return rc;
}

/* --- The pool ------------------------------------------------------------ */

typedef struct pool {
    fit_job *jobs;
    size_t n_jobs, next;
    pthread_mutex_t lock;
} pool;

static void *worker(void *arg)
{
    pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        size_t i = p->next++;
        pthread_mutex_unlock(&p->lock);
        if (i >= p->n_jobs)
            return NULL;
        fit_job *j = &p->jobs[i];
        j->failed = fit_residuals(j->rec, j->layout, j->params, j->n_params, j->values, j->out) != 0;
    }
}

void fit_run_jobs(fit_job *jobs, size_t n_jobs, int threads)
{
    pool p = {jobs, n_jobs, 0, PTHREAD_MUTEX_INITIALIZER};
    pthread_t t[16];
    int n_t = threads < 1 ? 1 : threads > 16 ? 16 : threads, started = 0;
    if ((size_t)n_t > n_jobs)
        n_t = (int)n_jobs;
    for (int i = 1; i < n_t; i++)
        started += pthread_create(&t[started], NULL, worker, &p) == 0;
    worker(&p); /* this thread works too */
    for (int i = 0; i < started; i++)
        pthread_join(t[i], NULL);
}
