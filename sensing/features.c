/* Tables, per-frame features from synced signals, and marker targets. */
#include "sensing.h"
#include "internal.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---------------------------------------------------------------- tables */

typedef struct table_reader {
    sensing_table *t;
    const char *path;
    size_t capacity_rows;
} table_reader;

static int parse_field(const char *text, double *out)
{
    const char *p = text;
    while (isspace((unsigned char)*p))
        p++;
    if (!strncasecmp(p, "nan", 3)) {
        p += 3;
        while (isspace((unsigned char)*p))
            p++;
        if (*p == '\0') {
            *out = NAN;
            return 0;
        }
        return -1;
    }
    return core_parse_double(text, out);
}

static int table_header(table_reader *r, size_t n_fields, const char *const *fields,
                        core_error *err)
{
    sensing_table *t = r->t;
    t->names = calloc(n_fields, sizeof *t->names);
    if (!t->names)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", r->path);
    t->n_cols = n_fields;
    for (size_t i = 0; i < n_fields; i++) {
        t->names[i] = strdup(fields[i]);
        if (!t->names[i])
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", r->path);
    }
    return 0;
}

static int table_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                     core_error *err)
{
    table_reader *r = user;
    sensing_table *t = r->t;
    if (!t->names)
        return table_header(r, n_fields, fields, err);
    if (n_fields == 1 && fields[0][0] == '\0')
        return 0; /* blank line */
    if (n_fields != t->n_cols)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: %zu fields, expected %zu (%s...)",
                              r->path, line, n_fields, t->n_cols, t->names[0]);
    if (t->n_rows == r->capacity_rows) {
        size_t cap = r->capacity_rows ? 2 * r->capacity_rows : 1024;
        double *v = realloc(t->values, cap * t->n_cols * sizeof *v);
        if (!v)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", r->path);
        t->values = v;
        r->capacity_rows = cap;
    }
    double *row = t->values + t->n_rows * t->n_cols;
    for (size_t i = 0; i < n_fields; i++)
        if (parse_field(fields[i], &row[i]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: column '%s': '%s' is not a number (or NaN)", r->path,
                                  line, t->names[i], fields[i]);
    t->n_rows++;
    return 0;
}

static int table_read(FILE *fp, const char *path, sensing_table *t, core_error *err)
{
    memset(t, 0, sizeof *t);
    table_reader r = {t, path, 0};
    if (fp ? core_csv_read_stream(fp, path, 0, table_row, &r, err)
           : core_csv_read(path, table_row, &r, err)) {
        sensing_table_free(t);
        return -1;
    }
    if (!t->names) {
        sensing_table_free(t);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: empty file, expected a header line",
                              path);
    }
    return 0;
}

int sensing_table_read(const char *path, sensing_table *t, core_error *err)
{
    return table_read(NULL, path, t, err);
}

int sensing_table_read_stream(FILE *fp, const char *name, sensing_table *t, core_error *err)
{
    return table_read(fp, name, t, err);
}

void sensing_table_free(sensing_table *t)
{
    if (!t)
        return;
    for (size_t i = 0; t->names && i < t->n_cols; i++)
        free(t->names[i]);
    free(t->names);
    free(t->values);
    memset(t, 0, sizeof *t);
}

long sensing_table_column(const sensing_table *t, const char *name)
{
    for (size_t i = 0; i < t->n_cols; i++)
        if (!strcmp(t->names[i], name))
            return (long)i;
    return -1;
}

static double cell(const sensing_table *t, size_t row, long col)
{
    return t->values[row * t->n_cols + (size_t)col];
}

/* -------------------------------------------------------------- features */

const double SENSING_LAGS_S[SENSING_N_LAGS] = {0.1, 0.2, 0.5, 1.0};
const double SENSING_MIN_CURRENT_A = 1e-3;  /* below: R = V/I undefined */
const double SENSING_ENERGY_TAU_S = 1.0;    /* leak of the running energy */
const double SENSING_TREND_WINDOW_S = 0.2;  /* current trend for "current change" */
const double SENSING_TREND_DEADBAND_A = 2e-3;
const double SENSING_DERIVATIVE_WINDOW_S = 0.1;

static int is_total_name(const char *name)
{
    static const char *const NAMES[] = {"total", "tot", "v_tot", "vtot", "v_total"};
    for (size_t i = 0; i < sizeof NAMES / sizeof NAMES[0]; i++)
        if (!strcasecmp(name, NAMES[i]))
            return 1;
    return 0;
}

/* Linear interpolation of y(t) at time `t` on increasing times, holding the
 * first value before the start. `*hint` walks forward with t. */
static double interp_at(const double *time, const double *y, size_t n, double t, size_t *hint)
{
    if (t <= time[0])
        return y[0];
    size_t i = *hint;
    while (i + 1 < n && time[i + 1] < t)
        i++;
    while (i > 0 && time[i] >= t)
        i--;
    *hint = i;
    if (i + 1 >= n)
        return y[n - 1];
    double a = (t - time[i]) / (time[i + 1] - time[i]);
    return y[i] + a * (y[i + 1] - y[i]);
}

static size_t total_voltage(const sensing_table *s, size_t first_v)
{
    for (size_t c = first_v; c < s->n_cols; c++)
        if (is_total_name(s->names[c]))
            return c;
    size_t best = first_v;
    double best_mean = -1.0;
    for (size_t c = first_v; c < s->n_cols; c++) {
        double sum = 0.0;
        size_t n = 0;
        for (size_t k = 0; k < s->n_rows; k++) {
            double v = cell(s, k, (long)c);
            if (isfinite(v)) {
                sum += fabs(v);
                n++;
            }
        }
        double mean = n ? sum / (double)n : 0.0;
        if (mean > best_mean) {
            best_mean = mean;
            best = c;
        }
    }
    return best;
}

static void add_name(sensing_features *f, size_t *j, const char *a, const char *b)
{
    snprintf(f->names[*j], sizeof f->names[*j], "%s%s", a, b ? b : "");
    (*j)++;
}

/* Names in the order documented in sensing.h. */
static void feature_names(sensing_features *f, const sensing_table *s, size_t first_v,
                          size_t total)
{
    size_t j = 0;
    add_name(f, &j, "current_A", NULL);
    for (size_t c = first_v; c < s->n_cols; c++)
        add_name(f, &j, "V:", s->names[c]);
    for (size_t c = first_v; c < s->n_cols; c++)
        add_name(f, &j, "R:", s->names[c]);
    for (size_t c = first_v; c < s->n_cols; c++)
        if (c != total)
            add_name(f, &j, "ratio:", s->names[c]);
    static const char *const LAG_NAMES[SENSING_N_LAGS] = {"@-0.1s", "@-0.2s", "@-0.5s", "@-1s"};
    for (int l = 0; l < SENSING_N_LAGS; l++)
        add_name(f, &j, "R_tot", LAG_NAMES[l]);
    for (int l = 0; l < SENSING_N_LAGS; l++)
        add_name(f, &j, "current_A", LAG_NAMES[l]);
    add_name(f, &j, "dR_tot/dt", NULL);
    add_name(f, &j, "energy_J", NULL);
    add_name(f, &j, "R_tot-max", NULL);
    add_name(f, &j, "R_tot-min", NULL);
    add_name(f, &j, "t_since_change_s", NULL);
    f->n_features = j;
}

/* Leaky energy E_k = E_{k-1} exp(-dt/tau) + P dt, and the running R extrema
 * since the last change of the current's trend. */
static void history_features(sensing_features *f, const double *I, const double *R,
                             const double *P, size_t col)
{
    size_t n = f->n_frames, hint = 0;
    double energy = 0.0, r_max = NAN, r_min = NAN, t_change = f->time_s[0];
    int last_trend = 0;
    for (size_t k = 0; k < n; k++) {
        double t = f->time_s[k];
        if (k > 0) {
            double dt = t - f->time_s[k - 1];
            double p = isfinite(P[k]) ? 0.5 * (P[k] + P[k - 1]) : 0.0;
            energy = energy * exp(-dt / SENSING_ENERGY_TAU_S) + (isfinite(p) ? p : 0.0) * dt;
        }
        double dI = I[k] - interp_at(f->time_s, I, n, t - SENSING_TREND_WINDOW_S, &hint);
        int trend = dI > SENSING_TREND_DEADBAND_A ? 1 : dI < -SENSING_TREND_DEADBAND_A ? -1 : 0;
        if (k == 0 || (trend != 0 && trend != last_trend)) {
            r_max = r_min = R[k];
            t_change = t;
        }
        if (trend != 0)
            last_trend = trend;
        if (isfinite(R[k])) {
            r_max = isfinite(r_max) ? fmax(r_max, R[k]) : R[k];
            r_min = isfinite(r_min) ? fmin(r_min, R[k]) : R[k];
        }
        double *row = f->X + k * f->n_features + col;
        row[0] = energy;
        row[1] = R[k] - r_max;
        row[2] = R[k] - r_min;
        row[3] = t - t_change;
    }
}

static int features_alloc(sensing_features *f, size_t n_frames, size_t max_features)
{
    f->n_frames = n_frames;
    f->names = calloc(max_features, sizeof *f->names);
    f->frame = calloc(n_frames ? n_frames : 1, sizeof *f->frame);
    f->time_s = calloc(n_frames ? n_frames : 1, sizeof *f->time_s);
    f->X = calloc((n_frames ? n_frames : 1) * max_features, sizeof *f->X);
    f->valid = calloc(n_frames ? n_frames : 1, 1);
    return f->names && f->frame && f->time_s && f->X && f->valid ? 0 : -1;
}

int sensing_features_compute(const sensing_table *s, const char *source,
                             const char *total_column, sensing_features *f, core_error *err)
{
    memset(f, 0, sizeof *f);
    long c_frame = sensing_table_column(s, "frame"), c_time = sensing_table_column(s, "time_s"),
         c_cur = sensing_table_column(s, "current_A");
    if (c_frame < 0 || c_time < 0 || c_cur < 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: expected columns frame,time_s,current_A,<voltages> "
                              "(signals.csv, interfaces.md §3)", source);
    size_t first_v = (size_t)c_cur + 1;
    if (first_v >= s->n_cols)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: no voltage columns after current_A: self-sensing needs "
                              "channels.voltages in the manifest", source);
    if (s->n_rows < 2)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu data rows, need at least 2",
                              source, s->n_rows);
    size_t n = s->n_rows, n_v = s->n_cols - first_v;
    size_t total = total_voltage(s, first_v);
    if (total_column) {
        long c = sensing_table_column(s, total_column);
        if (c < (long)first_v)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: no voltage column '%s' (the model's total voltage)",
                                  source, total_column);
        total = (size_t)c;
    }
    size_t max_features = 1 + 3 * n_v + 2 * SENSING_N_LAGS + 5;
    double *I = malloc(n * sizeof *I), *R = malloc(n * sizeof *R), *P = malloc(n * sizeof *P);
    if (features_alloc(f, n, max_features) || !I || !R || !P) {
        free(I), free(R), free(P);
        sensing_features_free(f);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", source);
    }
    snprintf(f->total_column, sizeof f->total_column, "%s", s->names[total]);
    feature_names(f, s, first_v, total);
    for (size_t k = 0; k < n; k++) {
        f->frame[k] = (long)cell(s, k, c_frame);
        f->time_s[k] = cell(s, k, c_time);
        if (k > 0 && !(f->time_s[k] > f->time_s[k - 1])) {
            free(I), free(R), free(P);
            sensing_features_free(f);
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: time_s %.10g does not increase (previous %.10g)",
                                  source, k + 2, cell(s, k, c_time), cell(s, k - 1, c_time));
        }
        I[k] = cell(s, k, c_cur);
        double vt = cell(s, k, (long)total);
        R[k] = fabs(I[k]) >= SENSING_MIN_CURRENT_A ? vt / I[k] : NAN;
        P[k] = I[k] * vt;
    }
    size_t hint_r[SENSING_N_LAGS] = {0}, hint_i[SENSING_N_LAGS] = {0}, hint_d = 0;
    for (size_t k = 0; k < n; k++) {
        double *row = f->X + k * f->n_features;
        double t = f->time_s[k], vt = cell(s, k, (long)total);
        size_t j = 0;
        row[j++] = I[k];
        for (size_t c = first_v; c < s->n_cols; c++)
            row[j++] = cell(s, k, (long)c);
        for (size_t c = first_v; c < s->n_cols; c++)
            row[j++] = fabs(I[k]) >= SENSING_MIN_CURRENT_A ? cell(s, k, (long)c) / I[k] : NAN;
        for (size_t c = first_v; c < s->n_cols; c++)
            if (c != total)
                row[j++] = vt != 0.0 ? cell(s, k, (long)c) / vt : NAN;
        for (int l = 0; l < SENSING_N_LAGS; l++)
            row[j++] = interp_at(f->time_s, R, n, t - SENSING_LAGS_S[l], &hint_r[l]);
        for (int l = 0; l < SENSING_N_LAGS; l++)
            row[j++] = interp_at(f->time_s, I, n, t - SENSING_LAGS_S[l], &hint_i[l]);
        double r_past = interp_at(f->time_s, R, n, t - SENSING_DERIVATIVE_WINDOW_S, &hint_d);
        row[j++] = (R[k] - r_past) / SENSING_DERIVATIVE_WINDOW_S;
    }
    history_features(f, I, R, P, f->n_features - 4);
    for (size_t k = 0; k < n; k++) {
        int ok = 1;
        for (size_t j = 0; j < f->n_features; j++)
            ok &= isfinite(f->X[k * f->n_features + j]) != 0;
        f->valid[k] = (unsigned char)ok;
    }
    free(I), free(R), free(P);
    return 0;
}

void sensing_features_free(sensing_features *f)
{
    if (!f)
        return;
    free(f->names);
    free(f->frame);
    free(f->time_s);
    free(f->X);
    free(f->valid);
    memset(f, 0, sizeof *f);
}

/* --------------------------------------------------------------- targets */

static int targets_from_table(const sensing_table *m, const char *path, sensing_targets *t,
                              core_error *err)
{
    long c_frame = sensing_table_column(m, "frame"), c_time = sensing_table_column(m, "time_s"),
         c_marker = sensing_table_column(m, "marker"), c_x = sensing_table_column(m, "x_mm"),
         c_y = sensing_table_column(m, "y_mm");
    if (c_frame < 0 || c_time < 0 || c_marker < 0 || c_x < 0 || c_y < 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: expected columns frame,time_s,marker,x_px,y_px,x_mm,y_mm,"
                              "quality (markers.csv, interfaces.md §3)", path);
    long max_frame = -1, min_frame = -1, max_marker = -1;
    for (size_t k = 0; k < m->n_rows; k++) {
        double fr = cell(m, k, c_frame), mk = cell(m, k, c_marker);
        if (!isfinite(fr) || fr < 0 || !isfinite(mk) || mk < 0 || mk > 4096)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: frame and marker must be non-negative integers", path,
                                  k + 2);
        if ((long)fr > max_frame)
            max_frame = (long)fr;
        if (min_frame < 0 || (long)fr < min_frame)
            min_frame = (long)fr;
        if ((long)mk > max_marker)
            max_marker = (long)mk;
    }
    if (max_frame < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: no marker rows", path);
    size_t nf = (size_t)(max_frame - min_frame + 1), nm = (size_t)max_marker + 1;
    t->n_frames = nf;
    t->n_markers = nm;
    t->frame = malloc(nf * sizeof *t->frame);
    t->time_s = malloc(nf * sizeof *t->time_s);
    t->x_mm = malloc(nf * nm * sizeof *t->x_mm);
    t->y_mm = malloc(nf * nm * sizeof *t->y_mm);
    t->tip_x_mm = malloc(nf * sizeof(double));
    t->tip_y_mm = malloc(nf * sizeof(double));
    t->tip_angle_deg = malloc(nf * sizeof(double));
    if (!t->frame || !t->time_s || !t->x_mm || !t->y_mm || !t->tip_x_mm || !t->tip_y_mm ||
        !t->tip_angle_deg)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    for (size_t i = 0; i < nf; i++) {
        t->frame[i] = min_frame + (long)i;
        t->time_s[i] = NAN;
    }
    for (size_t i = 0; i < nf * nm; i++)
        t->x_mm[i] = t->y_mm[i] = NAN;
    for (size_t k = 0; k < m->n_rows; k++) {
        size_t i = (size_t)((long)cell(m, k, c_frame) - min_frame), j = (size_t)cell(m, k, c_marker);
        t->time_s[i] = cell(m, k, c_time);
        t->x_mm[i * nm + j] = cell(m, k, c_x);
        t->y_mm[i * nm + j] = cell(m, k, c_y);
    }
    for (size_t i = 0; i < nf; i++) {
        const double *x = t->x_mm + i * nm, *y = t->y_mm + i * nm;
        t->tip_x_mm[i] = x[nm - 1];
        t->tip_y_mm[i] = y[nm - 1];
        t->tip_angle_deg[i] = nm >= 2 ? atan2(y[nm - 1] - y[nm - 2], x[nm - 1] - x[nm - 2]) *
                                            (180.0 / M_PI)
                                      : NAN;
    }
    return 0;
}

int sensing_targets_read(const char *markers_csv, sensing_targets *t, core_error *err)
{
    memset(t, 0, sizeof *t);
    sensing_table m;
    if (sensing_table_read(markers_csv, &m, err))
        return -1;
    int rc = targets_from_table(&m, markers_csv, t, err);
    sensing_table_free(&m);
    if (rc)
        sensing_targets_free(t);
    return rc;
}

void sensing_targets_free(sensing_targets *t)
{
    if (!t)
        return;
    free(t->frame);
    free(t->time_s);
    free(t->x_mm);
    free(t->y_mm);
    free(t->tip_x_mm);
    free(t->tip_y_mm);
    free(t->tip_angle_deg);
    memset(t, 0, sizeof *t);
}

int sensing_measured_read(const char *out_dir, sensing_measured *m, core_error *err)
{
    snprintf(m->signals_path, sizeof m->signals_path, "%s/signals.csv", out_dir);
    snprintf(m->markers_path, sizeof m->markers_path, "%s/markers.csv", out_dir);
    if (sensing_table_read(m->signals_path, &m->signals, err))
        return -1;
    if (sensing_targets_read(m->markers_path, &m->targets, err)) {
        sensing_table_free(&m->signals);
        return -1;
    }
    return 0;
}

void sensing_measured_free(sensing_measured *m)
{
    sensing_table_free(&m->signals);
    sensing_targets_free(&m->targets);
}
