/* pipeline_model.c — the model half of `smalab run`: the actuator model at
 * the frame times driven by the synced current, and the scores.
 *
 * The model runs only over the frames whose exposure lies inside the power
 * log (the current is known there); other frames are NaN in model.csv and
 * are not scored. Outputs: model.csv, sma_state.csv (model stage);
 * errors.csv, scores.json (score stage).
 */
#include "app.h"
#include "core.h"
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

/* The frames with a time and a current: the model's samples. */
static int model_samples(const app_measured *m, app_modelled *md, core_series **current,
                         core_error *err)
{
    size_t n = 0;
    for (size_t k = 0; k < m->n_frames; k++)
        n += isfinite(m->markers->time_s[k]) && isfinite(m->current_A[k]);
    if (n < 2)
        return core_error_set(err, CORE_EXIT_FAILURE, "only %zu frame(s) lie inside the power "
                              "log: nothing to drive the model with", n);
    *current = core_series_create(n);
    md->frame_of_sample = malloc(n * sizeof *md->frame_of_sample);
    if (!*current || !md->frame_of_sample)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    size_t i = 0;
    for (size_t k = 0; k < m->n_frames; k++) {
        if (!(isfinite(m->markers->time_s[k]) && isfinite(m->current_A[k])))
            continue;
        (*current)->time_s[i] = m->markers->time_s[k];
        (*current)->value[i] = m->current_A[k];
        md->frame_of_sample[i++] = k;
    }
    md->n_samples = n;
    return 0;
}

/* The frame of the rest configuration: the last complete frame of the
 * tracker's rest frames (still, before the onset); else the last frame
 * before the sync zero with every marker tracked (else the first complete
 * frame); and the frame of maximum deformation (score/). */
static void pick_frames(const core_marker_table *t, long rest_last, app_modelled *md)
{
    size_t nm = t->n_markers, rest = (size_t)-1, first = (size_t)-1;
    for (size_t k = 0; k < t->n_frames; k++) {
        int complete = 1;
        for (size_t j = 0; j < nm && complete; j++)
            complete = isfinite(t->x_mm[k * nm + j]) && isfinite(t->y_mm[k * nm + j]);
        if (!complete)
            continue;
        if (first == (size_t)-1)
            first = k;
        if (t->time_s[k] < 0 && (rest_last < 0 || (long)k <= rest_last))
            rest = k;
    }
    md->rest_frame = rest != (size_t)-1 ? rest : first;
    size_t max = score_max_deformation_frame(t->n_frames, nm, t->x_mm, t->y_mm);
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

/* The model starts this long before its first frame, at the current of
 * that frame, so that the wire has reached its steady state under the floor
 * current when the first frame is compared (spec §3.3: "pre-roll a few
 * seconds at the recorded initial current"); 5 s is several thermal time
 * constants of a 0.1 mm wire. */
#define PREROLL_S 5.0

static int run_unimorph(const core_recording *rec, const char *out_dir, const app_measured *m,
                        app_modelled *md, const model_drive *drive, const double *times,
                        core_error *err)
{
    const core_actuator *a = &rec->actuator;
    model_unimorph_options opt;
    model_unimorph_options_default(&opt);
    opt.ambient_C = rec->ambient_C;
    /* A series actuator bends both ways: one rest moment does not describe
     * its rest shape, so it starts straight. */
    if (a->type == CORE_ACTUATOR_UNIMORPH && md->rest_frame != (size_t)-1 &&
        isfinite(m->markers->time_s[md->rest_frame]) &&
        model_unimorph_fit_rest_moment(
            a, m->markers->x_mm + md->rest_frame * m->markers->n_markers,
            m->markers->y_mm + md->rest_frame * m->markers->n_markers, drive,
            m->markers->time_s[md->rest_frame], PREROLL_S, &opt, &md->moment_fab_Nm, err))
        return -1;
    opt.moment_fab_Nm = md->moment_fab_Nm;
    opt.t0_s = times[0] - PREROLL_S;
    model_unimorph_result *r = NULL;
    if (model_unimorph_simulate(a, drive, times, md->n_samples, &opt, &r, err))
        return -1;
    for (size_t i = 0; i < md->n_samples; i++)
        for (size_t j = 0; j < md->n_markers; j++) {
            size_t dst = md->frame_of_sample[i] * md->n_markers + j;
            md->x_mm[dst] = r->x_mm[i * r->n_markers + j];
            md->y_mm[dst] = r->y_mm[i * r->n_markers + j];
        }
    char path[4200];
    int rc = app_path(path, sizeof path, out_dir, "model.csv", err) ||
                     write_beam_csv(path, m, md, err) ||
                     app_path(path, sizeof path, out_dir, "sma_state.csv", err) ||
                     model_sma_traces_write_csv(r->group_sma, r->n_groups, path, err)
                 ? -1
                 : 0;
    snprintf(md->note, sizeof md->note,
             "dynamic Cosserat %s, %zu frames, %ld steps, %ld mode switches, M_fab %.3g N m",
             a->type == CORE_ACTUATOR_SERIES ? "series" : "unimorph", md->n_samples, r->steps,
             r->mode_switches, md->moment_fab_Nm);
    model_unimorph_result_destroy(r);
    return rc;
}

/* Tracked wire strain of a linear actuator: the distance between its two
 * end markers, anchored at the model's strain in the last modelled frame
 * before the sync zero (the video measures length changes; the absolute
 * wire length is the model's l0). */
static double marker_span_mm(const core_marker_table *t, size_t k)
{
    size_t nm = t->n_markers;
    return hypot(t->x_mm[k * nm + nm - 1] - t->x_mm[k * nm], t->y_mm[k * nm + nm - 1] - t->y_mm[k * nm]);
}

static void measured_strain(const app_measured *m, app_modelled *md)
{
    const core_marker_table *t = m->markers;
    size_t anchor = (size_t)-1;
    for (size_t k = 0; k < md->n_frames; k++) {
        int usable = isfinite(marker_span_mm(t, k)) && isfinite(md->strain[k]);
        if (usable && (anchor == (size_t)-1 || t->time_s[k] < 0))
            anchor = k;
        if (usable && t->time_s[k] >= 0 && anchor != (size_t)-1)
            break;
    }
    if (anchor == (size_t)-1 || t->n_markers < 2)
        return;
    double rest_len = marker_span_mm(t, anchor);
    for (size_t k = 0; k < md->n_frames; k++)
        md->measured_strain[k] = md->strain[anchor] + (marker_span_mm(t, k) - rest_len) / md->wire_length_mm;
}

static int run_linear(const core_recording *rec, const char *out_dir, const app_measured *m,
                      app_modelled *md, const model_drive *drive, const double *times,
                      core_error *err)
{
    model_linear_params p;
    model_linear_params_init(&p, &rec->actuator, rec->ambient_C);
    model_linear_options opt;
    model_linear_options_default(&opt);
    model_linear_result *r = NULL;
    if (model_linear_simulate(&p, drive, times, md->n_samples, &opt, &r, err))
        return -1;
    for (size_t i = 0; i < md->n_samples; i++)
        md->strain[md->frame_of_sample[i]] = r->strain[i];
    measured_strain(m, md);
    char path[4200];
    int rc = app_path(path, sizeof path, out_dir, "model.csv", err) ||
                     write_strain_csv(path, m, md, err) ||
                     app_path(path, sizeof path, out_dir, "sma_state.csv", err) ||
                     model_sma_trace_write_csv(r->sma, path, err)
                 ? -1
                 : 0;
    snprintf(md->note, sizeof md->note, "linear actuator, %zu frames, %ld CVODE steps, %ld mode "
             "switches", md->n_samples, r->cvode_steps, r->mode_switches);
    model_linear_result_destroy(r);
    return rc;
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
    pick_frames(m->markers, m->calibration ? m->calibration->rest_last_frame : -1, md);
    size_t n = md->n_frames * (md->is_linear ? 1 : md->n_markers);
    md->x_mm = nan_array(md->is_linear ? 0 : n);
    md->y_mm = nan_array(md->is_linear ? 0 : n);
    md->strain = nan_array(md->n_frames);
    md->measured_strain = nan_array(md->n_frames);
    if (!md->x_mm || !md->y_mm || !md->strain || !md->measured_strain)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    core_series *current = NULL;
    if (model_samples(m, md, &current, err))
        return core_series_destroy(current), -1;
    model_drive drive;
    model_drive_from_series(&drive, current);
    int rc = md->is_linear ? run_linear(rec, out_dir, m, md, &drive, current->time_s, err)
                           : run_unimorph(rec, out_dir, m, md, &drive, current->time_s, err);
    core_series_destroy(current);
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
