/* pipeline_model.c — the model half of `smalab run`: the actuator model at
 * the frame times driven by the synced current, and the scores.
 *
 * The model runs only over the frames whose exposure lies inside the power
 * log (the current is known there); other frames are NaN in model.csv and
 * are not scored. How it is driven lives in fit/ (fit_predict), so that
 * `smalab fit` fits exactly what `run` computes. Outputs: model.csv, sma_state.csv (model stage);
 * errors.csv, scores.json (score stage).
 */
#include "app.h"
#include "core.h"
#include "fit.h"
#include "model.h"
#include "score.h"
#include "tracking.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void app_modelled_free(app_modelled *md)
{
    free(md->x_mm);
    free(md->y_mm);
    free(md->strain);
    free(md->measured_strain);
    free(md->temperature_C);
    free(md->martensite_fraction);
    free(md->frame_of_sample);
    score_result_destroy(md->score);
    memset(md, 0, sizeof *md);
}

static double *nan_array(size_t n)
{
    double *a = malloc((n ? n : 1) * sizeof *a);
    for (size_t i = 0; a && i < n; i++)
        a[i] = NAN;
    return a;
}

/* The wire's model state at the frames of the samples (for the figures). */
static void keep_sma_state(const model_sma_trace *sma, app_modelled *md)
{
    for (size_t i = 0; i < md->n_samples && i < sma->n; i++) {
        md->temperature_C[md->frame_of_sample[i]] = sma->temperature_C[i];
        md->martensite_fraction[md->frame_of_sample[i]] = sma->xi[i];
    }
}

/* Fewer than two frames inside the log leave nothing to drive the model
 * with; the frames' times come from the capture rate, so name it. */
static int check_frames_in_log(const app_measured *m, const char *log_path, core_error *err)
{
    size_t n = 0;
    for (size_t k = 0; k < m->n_frames; k++)
        n += isfinite(m->markers->time_s[k]) && isfinite(m->current_A[k]);
    if (n >= 2)
        return 0;
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "only %zu of %zu frame(s) lie inside the power log %s: nothing "
                          "to drive the model with (the frames' times come from the capture "
                          "rate, %g fps at the LED switch-on: check the sidecar's Frame Rate "
                          "or capture_fps, and the log)",
                          n, m->n_frames, log_path, m->capture_fps);
}

/* The measured frames as the model stage reads them. */
static fit_frames frames_of(const app_measured *m)
{
    const core_marker_table *t = m->markers;
    /* The tracker's rest window (still frames before the onset) bounds the
     * frame M_fab is fitted to. */
    long rest_last = m->calibration ? m->calibration->rest_last_frame : -1;
    fit_frames f = {m->n_frames, t->n_markers, t->time_s, m->current_A, t->x_mm, t->y_mm,
                    rest_last >= 0 ? (size_t)rest_last + 1 : 0};
    return f;
}

/* The frame of the rest configuration (fit_rest_frame: the one the model's
 * M_fab is fitted to) and the frame of maximum deformation (score/). */
static void pick_frames(const app_measured *m, app_modelled *md)
{
    const core_marker_table *t = m->markers;
    fit_frames f = frames_of(m);
    md->rest_frame = fit_rest_frame(&f);
    size_t max = score_max_deformation_frame(t->n_frames, t->n_markers, t->x_mm, t->y_mm);
    md->max_frame = max != (size_t)-1 ? max : md->rest_frame;
}

/* model.csv with the real frame index (the stage writers number samples). */
static int write_beam_csv(const char *path, const app_measured *m, const app_modelled *md,
                          core_error *err)
{
    static const char *const cols[] = {"frame", "time_s", "marker", "x_mm", "y_mm"};
    core_csv_writer w;
    if (core_csv_open(&w, path, cols, 5, err))
        return -1;
    for (size_t k = 0; k < md->n_frames; k++)
        for (size_t j = 0; j < md->n_markers; j++) {
            core_csv_integer(&w, (long long)k);
            core_csv_number(&w, m->markers->time_s[k]);
            core_csv_integer(&w, (long long)j);
            core_csv_number(&w, md->x_mm[k * md->n_markers + j]);
            core_csv_number(&w, md->y_mm[k * md->n_markers + j]);
            if (core_csv_end_row(&w, err))
                return core_csv_abort(&w), -1;
        }
    return core_csv_close(&w, err);
}

static int write_strain_csv(const char *path, const app_measured *m, const app_modelled *md,
                            core_error *err)
{
    static const char *const cols[] = {"frame", "time_s", "strain"};
    core_csv_writer w;
    if (core_csv_open(&w, path, cols, 3, err))
        return -1;
    for (size_t k = 0; k < md->n_frames; k++) {
        core_csv_integer(&w, (long long)k);
        core_csv_number(&w, m->markers->time_s[k]);
        core_csv_number(&w, md->strain[k]);
        if (core_csv_end_row(&w, err))
            return core_csv_abort(&w), -1;
    }
    return core_csv_close(&w, err);
}

/* The model at the frames (fit/: exactly what `smalab fit` fits), its
 * per-frame copy in md and the stage's files. */
static int run_model(const core_recording *rec, const char *out_dir, const app_measured *m,
                     app_modelled *md, core_error *err)
{
    const core_actuator *a = &rec->actuator;
    if (check_frames_in_log(m, rec->power_log_path, err))
        return -1;
    fit_frames f = frames_of(m);
    fit_prediction p;
    if (fit_predict(a, rec->ambient_C, &f, &p, err)) {
        fit_prediction_free(&p);
        return -1;
    }
    md->n_samples = p.n_samples;
    md->moment_fab_Nm = p.moment_fab_Nm;
    fit_prediction_frames(&p, &f, md->is_linear ? NULL : md->x_mm, md->y_mm,
                          md->is_linear ? md->strain : NULL);
    md->frame_of_sample = p.frame_of_sample;
    p.frame_of_sample = NULL; /* md owns it now */
    keep_sma_state(md->is_linear ? p.linear->sma : p.beam->sma, md);
    if (md->is_linear)
        fit_measured_strain(&f, md->strain, md->wire_length_mm, md->measured_strain);
    char path[4200];
    int rc = app_path(path, sizeof path, out_dir, "model.csv", err) ||
                     (md->is_linear ? write_strain_csv(path, m, md, err)
                                    : write_beam_csv(path, m, md, err)) ||
                     app_path(path, sizeof path, out_dir, "sma_state.csv", err) ||
                     (md->is_linear ? model_sma_trace_write_csv(p.linear->sma, path, err)
                                    : model_sma_traces_write_csv(p.beam->group_sma,
                                                                 p.beam->n_groups, path, err))
                 ? -1
                 : 0;
    if (md->is_linear)
        snprintf(md->note, sizeof md->note, "linear actuator, %zu frames, %ld CVODE steps, %ld mode "
                 "switches", md->n_samples, p.linear->cvode_steps, p.linear->mode_switches);
    else
        snprintf(md->note, sizeof md->note,
                 "dynamic Cosserat %s, %zu frames, %ld steps, %ld mode switches, M_fab %.3g N m",
                 a->type == CORE_ACTUATOR_SERIES ? "series" : "unimorph", md->n_samples,
                 p.beam->steps, p.beam->mode_switches, md->moment_fab_Nm);
    fit_prediction_free(&p);
    return rc;
}

/* A model that fails (a step that does not converge, no equilibrium) was
 * driven by inputs from three files: the message names them, with the
 * current's peak and where it came from, so that a user can tell a wrong
 * channel or a unit slip from a model limit. */
static void name_model_inputs(const core_recording *rec, const app_measured *m, core_error *err)
{
    size_t peak = 0;
    for (size_t k = 0; k < m->n_frames; k++)
        if (isfinite(m->current_A[k]) &&
            !(fabs(m->current_A[k]) <= fabs(m->current_A[peak])))
            peak = k;
    char channel[160];
    const core_channel_ref *c = &rec->current;
    if (c->output > 0)
        snprintf(channel, sizeof channel, "output %d", c->output);
    else
        snprintf(channel, sizeof channel, "column '%s'", c->name);
    size_t used = strlen(err->message);
    snprintf(err->message + used, sizeof err->message - used,
             " (the model's inputs: actuator %s; current from %s, channels.current %s, peak "
             "%.4g A at frame %zu; ambient_C %g from %s)",
             rec->actuator.source_path, rec->power_log_path, channel, m->current_A[peak], peak,
             rec->ambient_C, rec->manifest_path);
}

int app_model_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                  app_modelled *md, core_error *err)
{
    memset(md, 0, sizeof *md);
    const core_actuator *a = &rec->actuator;
    md->n_frames = m->n_frames;
    md->n_markers = m->markers->n_markers;
    md->wire_length_mm = a->wire_length_m * 1e3;
    md->is_linear = a->type == CORE_ACTUATOR_LINEAR;
    pick_frames(m, md);
    size_t n = md->n_frames * (md->is_linear ? 1 : md->n_markers);
    md->x_mm = nan_array(md->is_linear ? 0 : n);
    md->y_mm = nan_array(md->is_linear ? 0 : n);
    md->strain = nan_array(md->n_frames);
    md->measured_strain = nan_array(md->n_frames);
    md->temperature_C = nan_array(md->n_frames);
    md->martensite_fraction = nan_array(md->n_frames);
    if (!md->x_mm || !md->y_mm || !md->strain || !md->measured_strain || !md->temperature_C ||
        !md->martensite_fraction)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    int rc = run_model(rec, out_dir, m, md, err);
    if (rc && err->status == CORE_EXIT_FAILURE)
        name_model_inputs(rec, m, err);
    return rc;
}

/* The Table 2.2 comparison: rest frame vs the fitted bend, maximum
 * deformation vs the static model. */
static void static_scores(const core_recording *rec, const app_measured *m, app_modelled *md)
{
    const core_marker_table *t = m->markers;
    size_t nm = t->n_markers;
    if (md->rest_frame == (size_t)-1)
        return;
    model_static_score s;
    core_error err;
    core_error_clear(&err);
    if (model_static_compare(&rec->actuator, t->x_mm + md->rest_frame * nm,
                             t->y_mm + md->rest_frame * nm, t->x_mm + md->max_frame * nm,
                             t->y_mm + md->max_frame * nm, &s, &err)) {
        fprintf(stderr, "smalab run: static comparison skipped: %s\n", err.message);
        return;
    }
    score_static st = {
        .present = 1,
        .length_mm = rec->actuator.length_m * 1e3,
        .moment_fab_Nm = s.moment_fab_Nm,
        .initial_rms_mm = s.initial_rms_mm,
        .initial_mean_mm = s.initial_mean_mm,
        .initial_percent = s.initial_percent,
        .deformed_rms_mm = s.deformed_rms_mm,
        .deformed_mean_mm = s.deformed_mean_mm,
        .deformed_percent = s.deformed_percent,
        .initial_markers = s.initial_markers,
        .deformed_markers = s.deformed_markers,
    };
    score_result_set_static(md->score, &st);
}

int app_score_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                  app_modelled *md, core_error *err)
{
    const core_marker_table *t = m->markers;
    md->score = md->is_linear
                    ? score_result_create_strain(md->n_frames, t->time_s, md->measured_strain,
                                                 md->strain, md->wire_length_mm, err)
                    : score_result_create_beam(md->n_frames, md->n_markers, t->time_s, t->x_mm,
                                               t->y_mm, md->x_mm, md->y_mm, err);
    if (!md->score)
        return -1;
    if (!md->is_linear)
        static_scores(rec, m, md);
    if (md->score->frames_scored == 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "no frame has both tracked markers and "
                              "the model: nothing to score");
    char path[4200];
    if (app_path(path, sizeof path, out_dir, "errors.csv", err) ||
        score_write_errors_csv(md->score, path, err) ||
        app_path(path, sizeof path, out_dir, "scores.json", err) ||
        score_write_json(md->score, path, err))
        return -1;
    if (md->is_linear)
        snprintf(md->note, sizeof md->note, "strain RMSE %.3g over %zu frames",
                 md->score->strain_rmse, md->score->frames_scored);
    else
        snprintf(md->note, sizeof md->note, "mean configuration RMSE %.3g mm, end-effector RMSE "
                 "%.3g mm over %zu frames", md->score->config_rmse_mm_mean,
                 md->score->end_effector_rmse_mm, md->score->frames_scored);
    return 0;
}
