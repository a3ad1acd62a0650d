/* score.c — error metrics of model-equations.md §2.16 (definitions: docs/scores.md). */
#include "score.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double *copy_or_nan(const double *src, size_t n)
{
    double *dst = malloc((n ? n : 1) * sizeof *dst);
    if (!dst)
        return NULL;
    for (size_t i = 0; i < n; i++)
        dst[i] = src ? src[i] : NAN;
    return dst;
}

static score_result *result_alloc(score_kind kind, size_t n_frames, size_t n_markers,
                                  const double *time_s, core_error *err)
{
    score_result *r = calloc(1, sizeof *r);
    if (!r) {
        core_error_set(err, CORE_EXIT_FAILURE, "score: out of memory");
        return NULL;
    }
    r->kind = kind;
    r->n_frames = n_frames;
    r->n_markers = n_markers;
    r->config_rmse_mm_mean = NAN;
    r->end_effector_rmse_mm = NAN;
    r->strain_rmse = NAN;
    r->strain_rmse_mm = NAN;
    r->time_s = copy_or_nan(time_s, n_frames);
    if (!r->time_s) {
        score_result_destroy(r);
        core_error_set(err, CORE_EXIT_FAILURE, "score: out of memory");
        return NULL;
    }
    return r;
}

/* Squared Euclidean distance of one marker pair; NaN when any coordinate is missing. */
static double distance2(double xe, double ye, double xm, double ym)
{
    double dx = xe - xm, dy = ye - ym;
    return dx * dx + dy * dy;
}

score_result *score_result_create_beam(size_t n_frames, size_t n_markers, const double *time_s,
                                       const double *tracked_x_mm, const double *tracked_y_mm,
                                       const double *model_x_mm, const double *model_y_mm,
                                       core_error *err)
{
    if (n_markers == 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "score: a beam needs at least one marker");
        return NULL;
    }
    score_result *r = result_alloc(SCORE_BEAM, n_frames, n_markers, time_s, err);
    if (!r)
        return NULL;
    r->config_rmse_mm = malloc((n_frames ? n_frames : 1) * sizeof(double));
    r->end_effector_error_mm = malloc((n_frames ? n_frames : 1) * sizeof(double));
    r->marker_rmse_mm = calloc(n_markers, sizeof(double));
    size_t *marker_count = calloc(n_markers, sizeof *marker_count);
    if (!r->config_rmse_mm || !r->end_effector_error_mm || !r->marker_rmse_mm || !marker_count) {
        free(marker_count);
        score_result_destroy(r);
        core_error_set(err, CORE_EXIT_FAILURE, "score: out of memory");
        return NULL;
    }

    double config_sum = 0, eee2_sum = 0;
    size_t tip = n_markers - 1;
    for (size_t f = 0; f < n_frames; f++) {
        double frame_sum = 0;
        size_t frame_count = 0;
        for (size_t j = 0; j < n_markers; j++) {
            size_t i = f * n_markers + j;
            double d2 = distance2(tracked_x_mm[i], tracked_y_mm[i], model_x_mm[i], model_y_mm[i]);
            if (!isfinite(d2))
                continue;
            frame_sum += d2;
            frame_count++;
            r->marker_rmse_mm[j] += d2;
            marker_count[j]++;
        }
        /* RMSE_cfg(t_k) = sqrt((1/N_m) sum_j |r_exp,j - r_model(s_j)|^2)  (§2.16) */
        r->config_rmse_mm[f] = frame_count ? sqrt(frame_sum / (double)frame_count) : NAN;
        if (frame_count) {
            config_sum += r->config_rmse_mm[f];
            r->frames_scored++;
        }
        /* EEE(t_k) = |r_exp,tip - r_model(l_b)|  (§2.16) */
        size_t i = f * n_markers + tip;
        double e2 = distance2(tracked_x_mm[i], tracked_y_mm[i], model_x_mm[i], model_y_mm[i]);
        r->end_effector_error_mm[f] = isfinite(e2) ? sqrt(e2) : NAN;
        if (isfinite(e2)) {
            eee2_sum += e2;
            r->end_effector_frames++;
        }
    }
    for (size_t j = 0; j < n_markers; j++)
        r->marker_rmse_mm[j] =
            marker_count[j] ? sqrt(r->marker_rmse_mm[j] / (double)marker_count[j]) : NAN;
    free(marker_count);
    if (r->frames_scored)
        r->config_rmse_mm_mean = config_sum / (double)r->frames_scored;
    if (r->end_effector_frames)
        r->end_effector_rmse_mm = sqrt(eee2_sum / (double)r->end_effector_frames);
    return r;
}

score_result *score_result_create_strain(size_t n_frames, const double *time_s,
                                         const double *measured_strain,
                                         const double *model_strain, double wire_length_mm,
                                         core_error *err)
{
    score_result *r = result_alloc(SCORE_STRAIN, n_frames, 0, time_s, err);
    if (!r)
        return NULL;
    r->strain_error = malloc((n_frames ? n_frames : 1) * sizeof(double));
    if (!r->strain_error) {
        score_result_destroy(r);
        core_error_set(err, CORE_EXIT_FAILURE, "score: out of memory");
        return NULL;
    }
    double sum2 = 0;
    for (size_t f = 0; f < n_frames; f++) {
        double e = measured_strain[f] - model_strain[f];
        r->strain_error[f] = isfinite(e) ? e : NAN;
        if (isfinite(e)) {
            sum2 += e * e;
            r->frames_scored++;
        }
    }
    /* (3.47) RMSE = sqrt(sum_i (eps_exp,i - eps_model,i)^2 / N_pts) */
    if (r->frames_scored)
        r->strain_rmse = sqrt(sum2 / (double)r->frames_scored);
    if (wire_length_mm > 0)
        r->strain_rmse_mm = r->strain_rmse * wire_length_mm;
    return r;
}

size_t score_max_deformation_frame(size_t n_frames, size_t n_markers, const double *x_mm,
                                   const double *y_mm)
{
    size_t best = (size_t)-1, tip = n_markers - 1;
    double x0 = NAN, y0 = NAN, best_d2 = -1;
    if (n_markers == 0)
        return best;
    for (size_t f = 0; f < n_frames; f++) {
        double x = x_mm[f * n_markers + tip], y = y_mm[f * n_markers + tip];
        if (!isfinite(x) || !isfinite(y))
            continue;
        if (!isfinite(x0)) {
            x0 = x;
            y0 = y;
            continue;
        }
        double d2 = distance2(x, y, x0, y0);
        if (d2 > best_d2) {
            best_d2 = d2;
            best = f;
        }
    }
    return best;
}

void score_result_set_static(score_result *r, const score_static *s)
{
    if (r && s)
        r->static_scores = *s;
}

void score_result_destroy(score_result *r)
{
    if (!r)
        return;
    free(r->time_s);
    free(r->config_rmse_mm);
    free(r->end_effector_error_mm);
    free(r->marker_rmse_mm);
    free(r->strain_error);
    free(r);
}

int score_write_errors_csv(const score_result *r, const char *path, core_error *err)
{
    static const char *const beam_columns[] = {"frame", "time_s", "config_rmse_mm",
                                               "end_effector_error_mm"};
    static const char *const strain_columns[] = {"frame", "time_s", "strain_error"};
    int beam = r->kind == SCORE_BEAM;
    core_csv_writer w;
    if (core_csv_open(&w, path, beam ? beam_columns : strain_columns, beam ? 4 : 3, err))
        return -1;
    for (size_t f = 0; f < r->n_frames; f++) {
        core_csv_integer(&w, (long long)f);
        core_csv_number(&w, r->time_s[f]);
        if (beam) {
            core_csv_number(&w, r->config_rmse_mm[f]);
            core_csv_number(&w, r->end_effector_error_mm[f]);
        } else {
            core_csv_number(&w, r->strain_error[f]);
        }
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

static int add_static(cJSON *root, const score_static *s)
{
    if (!s->present)
        return cJSON_AddNullToObject(root, "static") ? 0 : -1;
    cJSON *obj = cJSON_AddObjectToObject(root, "static");
    if (!obj)
        return -1;
    core_json_add_number(obj, "length_mm", s->length_mm);
    core_json_add_number(obj, "moment_fab_Nm", s->moment_fab_Nm);
    core_json_add_number(obj, "initial_rms_mm", s->initial_rms_mm);
    core_json_add_number(obj, "initial_mean_mm", s->initial_mean_mm);
    core_json_add_number(obj, "initial_percent", s->initial_percent);
    core_json_add_number(obj, "initial_markers", (double)s->initial_markers);
    core_json_add_number(obj, "deformed_rms_mm", s->deformed_rms_mm);
    core_json_add_number(obj, "deformed_mean_mm", s->deformed_mean_mm);
    core_json_add_number(obj, "deformed_percent", s->deformed_percent);
    core_json_add_number(obj, "deformed_markers", (double)s->deformed_markers);
    return 0;
}

static int add_number_list(cJSON *root, const char *key, const double *v, size_t n)
{
    cJSON *list = cJSON_AddArrayToObject(root, key);
    if (!list)
        return -1;
    for (size_t i = 0; i < n; i++) {
        cJSON *item = isfinite(v[i]) ? cJSON_CreateNumber(v[i]) : cJSON_CreateNull();
        if (!item || !cJSON_AddItemToArray(list, item))
            return -1;
    }
    return 0;
}

int score_write_json(const score_result *r, const char *path, core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    int failed = !root;
    if (!failed) {
        int beam = r->kind == SCORE_BEAM;
        failed |= !cJSON_AddStringToObject(root, "kind", beam ? "beam" : "strain");
        if (beam) {
            failed |= add_number_list(root, "marker_rmse_mm", r->marker_rmse_mm, r->n_markers);
            core_json_add_number(root, "config_rmse_mm_mean", r->config_rmse_mm_mean);
            core_json_add_number(root, "end_effector_rmse_mm", r->end_effector_rmse_mm);
            core_json_add_number(root, "end_effector_frames", (double)r->end_effector_frames);
        } else {
            core_json_add_number(root, "strain_rmse", r->strain_rmse);
            core_json_add_number(root, "strain_rmse_mm", r->strain_rmse_mm);
        }
        core_json_add_number(root, "frames", (double)r->n_frames);
        core_json_add_number(root, "frames_scored", (double)r->frames_scored);
        failed |= add_static(root, &r->static_scores);
    }
    if (failed) {
        cJSON_Delete(root);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory building scores", path);
    }
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}
