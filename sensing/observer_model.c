/* The observer as a sensing model: its leave-one-waveform-out rows in the
 * comparison table, its refit on every recording, its predictions and its
 * parameters in sensing_model.json. */
#include "model_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static void add_row(sensing_cv_row *rows, size_t *n_rows, const char *held_out,
                    const sensing_score_sums *s, int has_angle)
{
    sensing_cv_row *r = &rows[(*n_rows)++];
    r->algorithm = SENSING_OBSERVER;
    snprintf(r->held_out, sizeof r->held_out, "%s", held_out);
    r->scores = sensing_score_final(s, has_angle);
}

int sensing_observer_cross_validate(sensing_model *m, const sensing_recording_ref *recs,
                                    size_t n_recs, const char (*groups)[NAME_SIZE],
                                    size_t n_groups, const core_actuator *const *fold_actuators,
                                    sensing_cv_row *rows, size_t *n_rows, double *pooled,
                                    double *worst, core_error *err)
{
    sensing_observer_data *data = calloc(n_recs ? n_recs : 1, sizeof *data);
    unsigned char *use = calloc(n_recs ? n_recs : 1, 1);
    int rc = !data || !use ? core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory") : 0;
    for (size_t i = 0; !rc && i < n_recs; i++) {
        char label[NAME_SIZE];
        sensing_recording_group(&recs[i], label, sizeof label);
        rc = sensing_observer_data_read(&recs[i], m->total, &data[i], err);
        data[i].group = -1;
        for (size_t g = 0; g < n_groups; g++)
            if (!strcmp(groups[g], label))
                data[i].group = (int)g;
    }
    sensing_score_sums all = {0};
    *worst = -INFINITY;
    for (size_t g = 0; !rc && g < n_groups; g++) {
        for (size_t i = 0; i < n_recs; i++)
            use[i] = data[i].group != (int)g;
        const core_actuator *a = fold_actuators[g];
        sensing_observer_params op;
        sensing_score_sums fold = {0};
        rc = sensing_observer_fit(a, m->ambient_C, data, n_recs, use, 1, &op, err);
        for (size_t i = 0; !rc && i < n_recs; i++)
            if (!use[i])
                rc = sensing_observer_score(a, m->ambient_C, &op, &data[i], &fold, err);
        if (rc) {
            core_error_prefix(err, "observer, held-out %s: ", groups[g]);
            break;
        }
        add_row(rows, n_rows, groups[g], &fold, m->has_angle);
        double tip = rows[*n_rows - 1].scores.tip_rmse_mm;
        if (!(tip <= *worst))
            *worst = tip;
        sensing_score_merge(&all, &fold);
        if (!m->options.quiet)
            fprintf(stderr, "sensing: %-8s held-out %-10s tip RMSE %.3f mm (q %g C^2/s)\n",
                    "observer", groups[g], tip, op.q_T_C2_s);
    }
    if (!rc) {
        add_row(rows, n_rows, "all", &all, m->has_angle);
        *pooled = rows[*n_rows - 1].scores.tip_rmse_mm;
        memset(use, 1, n_recs);
        rc = sensing_observer_fit(&m->actuator, m->ambient_C, data, n_recs, use, 1,
                                  &m->observer, err);
    }
    for (size_t i = 0; data && i < n_recs; i++)
        sensing_observer_data_free(&data[i]);
    free(data);
    free(use);
    return rc;
}

int sensing_observer_predict(const sensing_model *m, const sensing_table *signals,
                             const char *source, double *rows, core_error *err)
{
    long cf = sensing_table_column(signals, "frame"), ct = sensing_table_column(signals, "time_s");
    long ci = sensing_table_column(signals, "current_A");
    long cv = sensing_table_column(signals, m->total);
    if (cf < 0 || ct < 0 || ci < 0 || cv < 0)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: the observer needs the columns frame, "
                              "time_s, current_A and %s", source, m->total);
    sensing_observer_stream *os = sensing_observer_stream_create(m, err);
    if (!os)
        return -1;
    int rc = 0;
    for (size_t k = 0; !rc && k < signals->n_rows; k++) {
        const double *v = signals->values + k * signals->n_cols;
        double *r = rows + k * SENSING_PREDICTION_COLUMNS;
        rc = sensing_observer_stream_push(os, v[ct], v[ci], v[cv], r, err);
        r[0] = v[cf];
    }
    sensing_observer_stream_destroy(os);
    if (rc)
        core_error_prefix(err, "%s: observer: ", source);
    return rc;
}

/* ---------------------------------------------------------------- stream */

struct sensing_observer_stream {
    const sensing_model *m;
    sensing_physics_stream *ps;
};

sensing_observer_stream *sensing_observer_stream_create(const sensing_model *m, core_error *err)
{
    sensing_observer_stream *os = calloc(1, sizeof *os);
    if (!os) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    os->m = m;
    const core_actuator *a = &m->actuator;
    double s_m[64];
    size_t nm = m->observer.n_markers;
    for (size_t j = 0; j < nm; j++)
        s_m[j] = a->markers_mm[j] * 1e-3;
    os->ps = sensing_physics_stream_create(a, m->ambient_C, &m->observer, s_m, nm, err);
    if (!os->ps) {
        free(os);
        return NULL;
    }
    return os;
}

void sensing_observer_stream_destroy(sensing_observer_stream *os)
{
    if (!os)
        return;
    sensing_physics_stream_destroy(os->ps);
    free(os);
}

int sensing_observer_stream_push(sensing_observer_stream *os, double t, double current_A,
                                 double v_total_V, double *row, core_error *err)
{
    double r = fabs(current_A) >= SENSING_MIN_CURRENT_A ? v_total_V / current_A : NAN;
    sensing_physics_out o;
    row[1] = t;
    row[2] = row[3] = row[4] = row[5] = NAN;
    row[6] = 1.0;
    int rc = sensing_physics_stream_push(os->ps, t, current_A, r, &o, err);
    if (rc < 0)
        return -1;
    if (rc == 0)
        sensing_observer_fill_row(&os->m->observer, &o, current_A, r, row);
    return 0;
}

/* ------------------------------------------------------------------ JSON */

void sensing_observer_to_json(const sensing_observer_params *op, struct cJSON *root)
{
    cJSON *o = cJSON_AddObjectToObject(root, "observer");
    cJSON_AddStringToObject(o, "filter", "extended Kalman filter of the wire's (T, xi) from "
                            "R_tot = V_tot/I, the hybrid model as its state transition");
    cJSON_AddItemToObject(o, "measurement_variance_ohm2", sensing_json_numbers(&op->r_var_ohm2, 1));
    cJSON_AddItemToObject(o, "bias_ohm", sensing_json_numbers(&op->bias_ohm, 1));
    cJSON_AddItemToObject(o, "q_temperature_C2_per_s", sensing_json_numbers(&op->q_T_C2_s, 1));
    cJSON_AddItemToObject(o, "q_convection_scale_per_s", sensing_json_numbers(&op->q_scale_s, 1));
    cJSON_AddItemToObject(o, "moment_fab_Nm", sensing_json_numbers(&op->moment_fab_Nm, 1));
    cJSON_AddItemToObject(o, "train_tip_rmse_mm", sensing_json_numbers(&op->train_tip_rmse_mm, 1));
    cJSON_AddNumberToObject(o, "n_markers", (double)op->n_markers);
    cJSON_AddItemToObject(o, "offsets", sensing_json_numbers(op->offset, 3 + 2 * op->n_markers));
    double range[4] = {op->current_min_A, op->current_max_A, op->r_min_ohm, op->r_max_ohm};
    cJSON_AddItemToObject(o, "range_current_A_r_ohm", sensing_json_numbers(range, 4));
}

static int one_number(const cJSON *o, const char *key, double *out, const char *path,
                      core_error *err)
{
    double *v = NULL;
    int rc = sensing_json_read_numbers(o, key, 1, &v, path, err);
    if (!rc)
        *out = v[0];
    free(v);
    return rc;
}

int sensing_observer_from_json(sensing_observer_params *op, const struct cJSON *root,
                               const char *path, core_error *err)
{
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(root, "observer");
    const cJSON *nm = o ? cJSON_GetObjectItemCaseSensitive(o, "n_markers") : NULL;
    memset(op, 0, sizeof *op);
    if (!cJSON_IsObject(o) || !cJSON_IsNumber(nm) || nm->valuedouble < 0 || nm->valuedouble > 64)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: an observer model needs 'observer' "
                              "with n_markers 0..64", path);
    op->enabled = 1;
    op->n_markers = (size_t)nm->valuedouble;
    double *off = NULL, *range = NULL;
    if (one_number(o, "measurement_variance_ohm2", &op->r_var_ohm2, path, err) ||
        one_number(o, "bias_ohm", &op->bias_ohm, path, err) ||
        one_number(o, "q_temperature_C2_per_s", &op->q_T_C2_s, path, err) ||
        one_number(o, "q_convection_scale_per_s", &op->q_scale_s, path, err) ||
        one_number(o, "moment_fab_Nm", &op->moment_fab_Nm, path, err) ||
        one_number(o, "train_tip_rmse_mm", &op->train_tip_rmse_mm, path, err) ||
        sensing_json_read_numbers(o, "offsets", 3 + 2 * op->n_markers, &off, path, err) ||
        sensing_json_read_numbers(o, "range_current_A_r_ohm", 4, &range, path, err)) {
        free(off);
        free(range);
        return -1;
    }
    memcpy(op->offset, off, (3 + 2 * op->n_markers) * sizeof *off);
    op->current_min_A = range[0], op->current_max_A = range[1];
    op->r_min_ohm = range[2], op->r_max_ohm = range[3];
    free(off);
    free(range);
    if (!(op->r_var_ohm2 > 0))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: observer measurement_variance_ohm2 "
                              "must be > 0", path);
    return 0;
}
