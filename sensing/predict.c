/* Applying a sensing model: column checks, predictions per frame, the
 * sensing.csv writer and the comparison table. */
#include "model_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The signals.csv columns every model needs before its voltages. */
static const char *const REQUIRED[N_REQUIRED] = {"frame", "time_s", "current_A"};

/* ------------------------------------------------------------ predict */

size_t sensing_model_missing_columns(const sensing_model *m, const sensing_table *signals,
                                     char *missing, size_t size)
{
    size_t n = 0, used = 0;
    if (size)
        missing[0] = '\0';
    for (size_t i = 0; i < N_REQUIRED + m->n_voltages; i++) {
        const char *name = i < N_REQUIRED ? REQUIRED[i] : m->voltages[i - N_REQUIRED];
        if (sensing_table_column(signals, name) >= 0)
            continue;
        if (used < size)
            used += (size_t)snprintf(missing + used, size - used, "%s%s", n ? ", " : "", name);
        n++;
    }
    return n;
}

/* The model's columns only, in its order, so that the features line up. */
static int select_columns(const sensing_model *m, const sensing_table *s, sensing_table *out,
                          core_error *err)
{
    memset(out, 0, sizeof *out);
    size_t nc = N_REQUIRED + m->n_voltages;
    long *src = malloc(nc * sizeof *src);
    out->names = calloc(nc, sizeof *out->names);
    out->values = malloc((s->n_rows ? s->n_rows : 1) * nc * sizeof *out->values);
    if (!src || !out->names || !out->values) {
        free(src);
        sensing_table_free(out);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    }
    out->n_cols = nc;
    out->n_rows = s->n_rows;
    for (size_t i = 0; i < nc; i++) {
        const char *name = i < N_REQUIRED ? REQUIRED[i] : m->voltages[i - N_REQUIRED];
        out->names[i] = strdup(name);
        src[i] = sensing_table_column(s, name);
    }
    for (size_t r = 0; r < s->n_rows; r++)
        for (size_t i = 0; i < nc; i++)
            out->values[r * nc + i] = s->values[r * s->n_cols + (size_t)src[i]];
    free(src);
    return 0;
}

int sensing_model_predict(const sensing_model *m, const sensing_table *signals,
                          const char *source, double **rows_out, size_t *n_frames,
                          core_error *err)
{
    char missing[1024];
    *rows_out = NULL;
    *n_frames = 0;
    if (sensing_model_missing_columns(m, signals, missing, sizeof missing))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: lacks column(s) %s that the sensing model's features need "
                              "(trained on voltages named in its sensing_model.json)",
                              source, missing);
    sensing_table sel;
    if (select_columns(m, signals, &sel, err))
        return -1;
    sensing_features f;
    int rc = sensing_features_compute(&sel, source, m->total, &f, err);
    sensing_table_free(&sel);
    if (rc)
        return -1;
    if (f.n_features != m->n_features) {
        sensing_features_free(&f);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu features, the model has %zu",
                              source, f.n_features, m->n_features);
    }
    size_t n = f.n_frames, p = f.n_features, k = sensing_model_n_outputs(m), nv = 0;
    double *X = malloc(n * p * sizeof *X), *Y = malloc(n * k * sizeof *Y);
    double *rows = malloc(n * 5 * sizeof *rows);
    size_t *which = malloc(n * sizeof *which);
    rc = -1;
    if (!X || !Y || !rows || !which) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        if (f.valid[i]) {
            memcpy(X + nv * p, f.X + i * p, p * sizeof *X);
            which[nv++] = i;
        }
    if (sensing_regressor_predict(m->regressor, X, nv, Y, err))
        goto done;
    for (size_t i = 0; i < n; i++) {
        rows[i * 5] = (double)f.frame[i];
        rows[i * 5 + 1] = f.time_s[i];
        rows[i * 5 + 2] = rows[i * 5 + 3] = rows[i * 5 + 4] = NAN;
    }
    for (size_t a = 0; a < nv; a++) {
        double *r = rows + which[a] * 5;
        r[2] = Y[a * k];
        r[3] = Y[a * k + 1];
        r[4] = m->has_angle ? Y[a * k + 2] : NAN;
    }
    *rows_out = rows;
    rows = NULL;
    *n_frames = n;
    rc = 0;
done:
    free(X), free(Y), free(rows), free(which);
    sensing_features_free(&f);
    return rc;
}

int sensing_predict_file(const char *model_path, const char *signals_csv,
                         const char *sensing_csv, core_error *err)
{
    sensing_model *m = sensing_model_load(model_path, err);
    if (!m)
        return -1;
    sensing_table s;
    if (sensing_table_read(signals_csv, &s, err)) {
        sensing_model_destroy(m);
        return -1;
    }
    double *rows;
    size_t n;
    int rc = sensing_model_predict(m, &s, signals_csv, &rows, &n, err);
    sensing_table_free(&s);
    sensing_model_destroy(m);
    if (rc)
        return -1;
    static const char *const COLUMNS[] = {"frame", "time_s", "tip_x_mm", "tip_y_mm",
                                          "tip_angle_deg"};
    core_csv_writer w;
    rc = core_csv_open(&w, sensing_csv, COLUMNS, 5, err);
    for (size_t i = 0; !rc && i < n; i++) {
        core_csv_integer(&w, (long long)rows[i * 5]);
        for (int c = 1; c < 5; c++)
            core_csv_number(&w, rows[i * 5 + c]);
        rc = core_csv_end_row(&w, err);
    }
    if (rc)
        core_csv_abort(&w);
    else
        rc = core_csv_close(&w, err);
    free(rows);
    return rc;
}

/* -------------------------------------------------------------- table */

int sensing_cv_table_write(const char *path, const sensing_cv_row *rows, size_t n_rows,
                           core_error *err)
{
    static const char *const COLUMNS[] = {"algorithm",          "held_out",       "tip_rmse_mm",
                                          "tip_angle_rmse_deg", "config_rmse_mm", "frames"};
    core_csv_writer w;
    if (core_csv_open(&w, path, COLUMNS, 6, err))
        return -1;
    for (size_t i = 0; i < n_rows; i++) {
        core_csv_text(&w, sensing_algorithm_name(rows[i].algorithm));
        core_csv_text(&w, rows[i].held_out);
        core_csv_number(&w, rows[i].scores.tip_rmse_mm);
        core_csv_number(&w, rows[i].scores.angle_rmse_deg);
        core_csv_number(&w, rows[i].scores.config_rmse_mm);
        core_csv_integer(&w, (long long)rows[i].scores.frames);
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

void sensing_cv_table_print(FILE *out, const sensing_cv_row *rows, size_t n_rows)
{
    fprintf(out, "%-9s %-12s %13s %14s %15s %8s\n", "algorithm", "held-out", "tip RMSE mm",
            "angle RMSE deg", "config RMSE mm", "frames");
    for (size_t i = 0; i < n_rows; i++)
        fprintf(out, "%-9s %-12s %13.3f %14.3f %15.3f %8zu\n",
                sensing_algorithm_name(rows[i].algorithm), rows[i].held_out,
                rows[i].scores.tip_rmse_mm, rows[i].scores.angle_rmse_deg,
                rows[i].scores.config_rmse_mm, rows[i].scores.frames);
}
