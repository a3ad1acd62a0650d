/* predict.c — the actuator model at a recording's frames, driven by its
 * synced current exactly as `smalab run` drives it (app/pipeline_model.c
 * calls this too): the samples are the frames with a time and a current,
 * the drive is that current as a series, a unimorph's fabrication moment is
 * fitted to the rest frame after a 5 s pre-roll, and a linear wire's
 * tracked strain is anchored at the model's strain before the sync zero. */
#include "fit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int frame_complete(const fit_frames *f, size_t k)
{
    for (size_t j = 0; j < f->n_markers; j++)
        if (!isfinite(f->x_mm[k * f->n_markers + j]) || !isfinite(f->y_mm[k * f->n_markers + j]))
            return 0;
    return 1;
}

size_t fit_rest_frame(const fit_frames *f)
{
    size_t rest = (size_t)-1, first = (size_t)-1;
    for (size_t k = 0; k < f->n_frames; k++) {
        if (!frame_complete(f, k))
            continue;
        if (first == (size_t)-1)
            first = k;
        if (f->time_s[k] < 0 && (f->rest_end == 0 || k < f->rest_end))
            rest = k;
    }
    return rest != (size_t)-1 ? rest : first;
}

void fit_prediction_free(fit_prediction *p)
{
    model_unimorph_result_destroy(p->beam);
    model_linear_result_destroy(p->linear);
    free(p->frame_of_sample);
    memset(p, 0, sizeof *p);
}

/* The frames with a time and a current: the model's samples and its drive. */
static int samples(const fit_frames *f, fit_prediction *p, core_series **current, core_error *err)
{
    size_t n = 0;
    for (size_t k = 0; k < f->n_frames; k++)
        n += isfinite(f->time_s[k]) && isfinite(f->current_A[k]);
    if (n < 2)
        return core_error_set(err, CORE_EXIT_FAILURE, "only %zu frame(s) lie inside the power "
                              "log: nothing to drive the model with", n);
    *current = core_series_create(n);
    p->frame_of_sample = malloc(n * sizeof *p->frame_of_sample);
    if (!*current || !p->frame_of_sample)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    size_t i = 0;
    for (size_t k = 0; k < f->n_frames; k++) {
        if (!(isfinite(f->time_s[k]) && isfinite(f->current_A[k])))
            continue;
        (*current)->time_s[i] = f->time_s[k];
        (*current)->value[i] = f->current_A[k];
        p->frame_of_sample[i++] = k;
    }
    p->n_samples = n;
    return 0;
}

static int predict_beam(const core_actuator *a, double ambient_C, const fit_frames *f,
                        const model_drive *drive, const double *times, fit_prediction *p,
                        core_error *err)
{
    model_unimorph_options opt;
    model_unimorph_options_default(&opt);
    opt.ambient_C = ambient_C;
    /* A series actuator bends both ways: one rest moment does not describe
     * its rest shape, so it starts straight. */
    size_t r = p->rest_frame;
    if (a->type == CORE_ACTUATOR_UNIMORPH && r != (size_t)-1 && isfinite(f->time_s[r]) &&
        model_unimorph_fit_rest_moment(a, f->x_mm + r * f->n_markers, f->y_mm + r * f->n_markers,
                                       drive, f->time_s[r], MODEL_PREROLL_S, &opt,
                                       &p->moment_fab_Nm, err))
        return -1;
    opt.moment_fab_Nm = p->moment_fab_Nm;
    opt.t0_s = times[0] - MODEL_PREROLL_S;
    return model_unimorph_simulate(a, drive, times, p->n_samples, &opt, &p->beam, err);
}

int fit_predict(const core_actuator *a, double ambient_C, const fit_frames *f,
                fit_prediction *p, core_error *err)
{
    memset(p, 0, sizeof *p);
    p->rest_frame = fit_rest_frame(f);
    core_series *current = NULL;
    if (samples(f, p, &current, err)) {
        core_series_destroy(current);
        return -1;
    }
    model_drive drive;
    model_drive_from_series(&drive, current);
    int rc;
    if (a->type == CORE_ACTUATOR_LINEAR) {
        model_linear_params lp;
        model_linear_params_init(&lp, a, ambient_C);
        model_linear_options lo;
        model_linear_options_default(&lo);
        rc = model_linear_simulate(&lp, &drive, current->time_s, p->n_samples, &lo, &p->linear,
                                   err);
    } else {
        rc = predict_beam(a, ambient_C, f, &drive, current->time_s, p, err);
    }
    core_series_destroy(current);
    return rc;
}

void fit_prediction_frames(const fit_prediction *p, const fit_frames *f, double *x_mm,
                           double *y_mm, double *strain)
{
    size_t nm = f->n_markers;
    for (size_t k = 0; k < f->n_frames; k++) {
        if (strain)
            strain[k] = NAN;
        for (size_t j = 0; x_mm && j < nm; j++)
            x_mm[k * nm + j] = y_mm[k * nm + j] = NAN;
    }
    for (size_t i = 0; i < p->n_samples; i++) {
        size_t k = p->frame_of_sample[i];
        if (p->linear && strain)
            strain[k] = p->linear->strain[i];
        for (size_t j = 0; p->beam && x_mm && j < nm; j++) {
            x_mm[k * nm + j] = p->beam->x_mm[i * p->beam->n_markers + j];
            y_mm[k * nm + j] = p->beam->y_mm[i * p->beam->n_markers + j];
        }
    }
}

/* The distance between the two end markers of frame k. */
static double marker_span_mm(const fit_frames *f, size_t k)
{
    size_t nm = f->n_markers;
    return hypot(f->x_mm[k * nm + nm - 1] - f->x_mm[k * nm], f->y_mm[k * nm + nm - 1] - f->y_mm[k * nm]);
}

void fit_measured_strain(const fit_frames *f, const double *model_strain, double wire_length_mm,
                         double *measured)
{
    size_t anchor = (size_t)-1;
    for (size_t k = 0; k < f->n_frames; k++) {
        int usable = isfinite(marker_span_mm(f, k)) && isfinite(model_strain[k]);
        if (usable && (anchor == (size_t)-1 || f->time_s[k] < 0))
            anchor = k;
        if (usable && f->time_s[k] >= 0 && anchor != (size_t)-1)
            break;
    }
    for (size_t k = 0; k < f->n_frames; k++)
        measured[k] = NAN;
    if (anchor == (size_t)-1 || f->n_markers < 2)
        return;
    double rest_len = marker_span_mm(f, anchor);
    for (size_t k = 0; k < f->n_frames; k++)
        measured[k] = model_strain[anchor] + (marker_span_mm(f, k) - rest_len) / wire_length_mm;
}
