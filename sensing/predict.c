/* Applying a sensing model: column checks, predictions per frame, the
 * sensing.csv writer and the comparison table. */
#include "model_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* How far beyond the training range of a feature (as a share of that range)
 * a frame may lie before it is flagged as extrapolated. */
static const double RANGE_MARGIN = 0.05;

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
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: lacks column(s) %s that the sensing model's features need "
                              "(trained on voltages named in its sensing_model.json)",
                              source, missing);
    if (m->algorithm == SENSING_OBSERVER) {
        double *rows = malloc((signals->n_rows ? signals->n_rows : 1) *
                              SENSING_PREDICTION_COLUMNS * sizeof *rows);
        if (!rows)
            return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        if (sensing_observer_predict(m, signals, source, rows, err)) {
            free(rows);
            return -1;
        }
        *rows_out = rows;
        *n_frames = signals->n_rows;
        return 0;
    }
    sensing_table sel;
    if (select_columns(m, signals, &sel, err))
        return -1;
    sensing_features f;
    int rc = sensing_features_compute(&sel, source, m->total, &f, err);
    sensing_table_free(&sel);
    if (rc)
        return -1;
    if (m->physics && sensing_features_add_physics(&f, &m->actuator, m->ambient_C, m->moment_fab_Nm,
                                                  source, err)) {
        sensing_features_free(&f);
        return -1;
    }
    if (f.n_features != m->n_features) {
        sensing_features_free(&f);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu features, the model has %zu",
                              source, f.n_features, m->n_features);
    }
    size_t n = f.n_frames, p = f.n_features, k = sensing_model_n_outputs(m), nv = 0;
    double *X = malloc(n * p * sizeof *X), *Y = malloc(n * k * sizeof *Y);
    double *S = malloc(n * k * sizeof *S), *rows = malloc(n * SENSING_PREDICTION_COLUMNS * sizeof *rows);
    size_t *which = malloc(n * sizeof *which);
    rc = -1;
    if (!X || !Y || !S || !rows || !which) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    for (size_t i = 0; i < n; i++) {
        double *r = rows + i * SENSING_PREDICTION_COLUMNS;
        r[0] = (double)f.frame[i];
        r[1] = f.time_s[i];
        r[2] = r[3] = r[4] = r[5] = NAN;
        r[6] = 1.0; /* flagged until predicted inside the training range */
        if (f.valid[i]) {
            memcpy(X + nv * p, f.X + i * p, p * sizeof *X);
            which[nv++] = i;
        }
    }
    double *R = m->reg_first ? malloc((nv ? nv : 1) * (p - m->reg_first) * sizeof *R) : NULL;
    if (m->reg_first && !R) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    rc = sensing_regressor_predict_spread(m->regressor, sensing_model_regressor_inputs(m, X, nv, R),
                                          nv, Y, S, err);
    free(R);
    if (rc)
        goto done;
    rc = -1;
    for (size_t a = 0; a < nv; a++)
        sensing_model_fill_row(m, X + a * p, Y + a * k, S + a * k,
                               rows + which[a] * SENSING_PREDICTION_COLUMNS);
    *rows_out = rows;
    rows = NULL;
    *n_frames = n;
    rc = 0;
done:
    free(X), free(Y), free(S), free(rows), free(which);
    sensing_features_free(&f);
    return rc;
}

void sensing_model_fill_row(const sensing_model *m, const double *x, double *y, const double *s,
                            double *row)
{
    sensing_model_restore_tip(m, x, y);
    row[2] = y[0];
    row[3] = y[1];
    row[4] = m->has_angle ? y[2] : NAN;
    /* The ensemble's spread where there is one, never below the held-out
     * error: a forest's trees agree on what they all miss. */
    double spread = isfinite(s[0]) && isfinite(s[1]) ? hypot(s[0], s[1]) : 0.0;
    row[5] = fmax(spread, m->heldout_tip_rmse_mm);
    row[6] = 0.0;
    for (size_t j = 0; j < m->n_features && m->feature_min; j++) {
        double margin = RANGE_MARGIN * (m->feature_max[j] - m->feature_min[j]);
        if (!(x[j] >= m->feature_min[j] - margin && x[j] <= m->feature_max[j] + margin))
            row[6] = 1.0;
    }
}

int sensing_predict_file(const char *model_path, const char *signals_csv,
                         const char *sensing_csv, double *flagged_share, core_error *err)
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
    static const char *const COLUMNS[SENSING_PREDICTION_COLUMNS] = {
        "frame", "time_s", "tip_x_mm", "tip_y_mm", "tip_angle_deg", "tip_sigma_mm",
        "out_of_range"};
    core_csv_writer w;
    rc = core_csv_open(&w, sensing_csv, COLUMNS, SENSING_PREDICTION_COLUMNS, err);
    size_t flagged = 0;
    for (size_t i = 0; !rc && i < n; i++) {
        const double *r = rows + i * SENSING_PREDICTION_COLUMNS;
        core_csv_integer(&w, (long long)r[0]);
        for (int c = 1; c < 6; c++)
            core_csv_number(&w, r[c]);
        core_csv_integer(&w, (long long)r[6]);
        flagged += r[6] != 0.0;
        rc = core_csv_end_row(&w, err);
    }
    if (flagged_share)
        *flagged_share = n ? (double)flagged / (double)n : NAN;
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
                                          "tip_angle_rmse_deg", "config_rmse_mm", "frames",
                                          "tip_max_mm"};
    core_csv_writer w;
    if (core_csv_open(&w, path, COLUMNS, 7, err))
        return -1;
    for (size_t i = 0; i < n_rows; i++) {
        core_csv_text(&w, sensing_algorithm_name(rows[i].algorithm));
        core_csv_text(&w, rows[i].held_out);
        core_csv_number(&w, rows[i].scores.tip_rmse_mm);
        core_csv_number(&w, rows[i].scores.angle_rmse_deg);
        core_csv_number(&w, rows[i].scores.config_rmse_mm);
        core_csv_integer(&w, (long long)rows[i].scores.frames);
        core_csv_number(&w, rows[i].scores.tip_max_mm);
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

void sensing_cv_table_print(FILE *out, const sensing_cv_row *rows, size_t n_rows)
{
    fprintf(out, "%-9s %-12s %13s %14s %15s %8s %12s\n", "algorithm", "held-out",
            "tip RMSE mm", "angle RMSE deg", "config RMSE mm", "frames", "tip max mm");
    for (size_t i = 0; i < n_rows; i++)
        fprintf(out, "%-9s %-12s %13.3f %14.3f %15.3f %8zu %12.3f\n",
                sensing_algorithm_name(rows[i].algorithm), rows[i].held_out,
                rows[i].scores.tip_rmse_mm, rows[i].scores.angle_rmse_deg,
                rows[i].scores.config_rmse_mm, rows[i].scores.frames, rows[i].scores.tip_max_mm);
}

/* The worst held-out row of `a` (NULL when none). */
static const sensing_cv_row *worst_fold(const sensing_cv_row *rows, size_t n_rows,
                                        sensing_algorithm a)
{
    const sensing_cv_row *w = NULL;
    for (size_t i = 0; i < n_rows; i++)
        if (rows[i].algorithm == a && strcmp(rows[i].held_out, "all") &&
            (!w || !(rows[i].scores.tip_rmse_mm <= w->scores.tip_rmse_mm)))
            w = &rows[i];
    return w;
}

double sensing_cv_worst_ratio(const sensing_cv_row *rows, size_t n_rows, sensing_algorithm a)
{
    double worst = -INFINITY;
    for (size_t i = 0; i < n_rows; i++) {
        double q = rows[i].scores.tip_max_mm / rows[i].scores.tip_rmse_mm;
        if (rows[i].algorithm == a && strcmp(rows[i].held_out, "all") && !(q <= worst))
            worst = q; /* NaN is worst */
    }
    return worst;
}

void sensing_cv_ranking_print(FILE *out, const sensing_cv_row *rows, size_t n_rows,
                              sensing_algorithm selected)
{
    fprintf(out, "%-9s %16s %16s %16s %9s  %s\n", "algorithm", "pooled tip mm", "worst tip mm",
            "worst max mm", "max/RMSE", "worst held-out");
    for (size_t i = 0; i < n_rows; i++) {
        if (strcmp(rows[i].held_out, "all"))
            continue;
        const sensing_cv_row *w = worst_fold(rows, n_rows, rows[i].algorithm);
        fprintf(out, "%-9s %16.3f %16.3f %16.3f %9.2f  %s%s\n",
                sensing_algorithm_name(rows[i].algorithm), rows[i].scores.tip_rmse_mm,
                w ? w->scores.tip_rmse_mm : NAN, rows[i].scores.tip_max_mm,
                sensing_cv_worst_ratio(rows, n_rows, rows[i].algorithm), w ? w->held_out : "-",
                rows[i].algorithm == selected ? "  <- saved" : "");
    }
}
