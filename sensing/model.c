/* Training data from recordings, leave-one-waveform-out cross-validation, the
 * saved sensing model and its predictions. */
#include "sensing.h"
#include "internal.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <xgboost/c_api.h>

#ifndef SMALAB_VERSION
#define SMALAB_VERSION "unknown"
#endif

enum { MAX_COMPONENTS = 6, NAME_SIZE = 64, N_REQUIRED = 3 };
/* The signals.csv columns every model needs before its voltages. */
static const char *const REQUIRED[N_REQUIRED] = {"frame", "time_s", "current_A"};
static const double COMPONENT_VARIANCE = 0.999; /* share of configuration variance kept */

struct sensing_model {
    sensing_algorithm algorithm;
    sensing_regressor *regressor;
    size_t n_features;
    char (*features)[NAME_SIZE];
    size_t n_voltages;
    char (*voltages)[NAME_SIZE];
    char total[NAME_SIZE];
    /* targets: tip x, y, (angle), then n_pc principal components of the
     * marker configuration (x0, y0, x1, y1, ...) about its mean */
    size_t n_markers;
    int has_angle;
    size_t n_pc;
    double *cfg_mean;   /* 2 n_markers */
    double *components; /* n_pc x 2 n_markers, orthonormal rows */
    size_t n_recordings;
    char (*recording_names)[256];
    char (*recording_groups)[NAME_SIZE];
    size_t *recording_frames;
    sensing_cv_row *rows;
    size_t n_rows;
    sensing_train_options options;
};

void sensing_train_defaults(sensing_train_options *o)
{
    memset(o, 0, sizeof *o);
    o->seed = 1;
    o->train_rate_hz = 25.0;
}

sensing_algorithm sensing_model_algorithm(const sensing_model *m) { return m->algorithm; }

void sensing_model_destroy(sensing_model *m)
{
    if (!m)
        return;
    sensing_regressor_destroy(m->regressor);
    free(m->features), free(m->voltages), free(m->cfg_mean), free(m->components);
    free(m->recording_names), free(m->recording_groups), free(m->recording_frames);
    free(m->rows);
    free(m);
}

/* ---------------------------------------------------------- waveforms */

static int contains_ci(const char *text, const char *word)
{
    size_t n = strlen(word);
    for (const char *p = text; *p; p++)
        if (!strncasecmp(p, word, n))
            return 1;
    return 0;
}

void sensing_waveform_label(const char *name, char *label, size_t size)
{
    const char *l = contains_ci(name, "step")   ? "step"
                    : contains_ci(name, "sin")  ? "sine"
                    : contains_ci(name, "trap") ? "trapezoid"
                                                : name;
    snprintf(label, size, "%s", l);
}

void sensing_grouped_split(const int *group_of_row, size_t n_rows, int held_out, size_t *train,
                           size_t *n_train, size_t *test, size_t *n_test)
{
    *n_train = *n_test = 0;
    for (size_t i = 0; i < n_rows; i++) {
        if (group_of_row[i] == held_out)
            test[(*n_test)++] = i;
        else
            train[(*n_train)++] = i;
    }
}

/* ------------------------------------------------------------ dataset */

/* Every usable frame of every recording: features, tip and configuration. */
typedef struct dataset {
    size_t n, capacity, n_features, n_markers;
    int has_angle;
    double *X, *tip, *cfg; /* n x p, n x 3, n x 2 n_markers */
    int *group;
    unsigned char *for_training; /* decimated to train_rate_hz */
    char (*features)[NAME_SIZE];
    size_t n_voltages;
    char (*voltages)[NAME_SIZE];
    char total[NAME_SIZE];
    size_t n_groups;
    char groups[64][NAME_SIZE];
} dataset;

static void dataset_free(dataset *d)
{
    free(d->X), free(d->tip), free(d->cfg), free(d->group), free(d->for_training);
    free(d->features), free(d->voltages);
    memset(d, 0, sizeof *d);
}

static int dataset_reserve(dataset *d, size_t more, core_error *err)
{
    if (d->n + more <= d->capacity)
        return 0;
    size_t cap = d->capacity ? d->capacity : 4096;
    while (cap < d->n + more)
        cap *= 2;
    size_t c2 = 2 * d->n_markers;
    double *X = realloc(d->X, cap * d->n_features * sizeof *X);
    if (X)
        d->X = X;
    double *tip = realloc(d->tip, cap * 3 * sizeof *tip);
    if (tip)
        d->tip = tip;
    double *cfg = realloc(d->cfg, cap * c2 * sizeof *cfg);
    if (cfg)
        d->cfg = cfg;
    int *group = realloc(d->group, cap * sizeof *group);
    if (group)
        d->group = group;
    unsigned char *ft = realloc(d->for_training, cap);
    if (ft)
        d->for_training = ft;
    if (!X || !tip || !cfg || !group || !ft)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu rows)", cap);
    d->capacity = cap;
    return 0;
}

static int group_index(dataset *d, const char *label)
{
    for (size_t g = 0; g < d->n_groups; g++)
        if (!strcmp(d->groups[g], label))
            return (int)g;
    if (d->n_groups == sizeof d->groups / sizeof d->groups[0])
        return -1;
    snprintf(d->groups[d->n_groups], NAME_SIZE, "%s", label);
    return (int)d->n_groups++;
}

/* The first recording fixes the voltage columns, V_tot and the features;
 * every later one must match them. */
static int dataset_columns(dataset *d, const sensing_table *s, const sensing_features *f,
                           const char *source, core_error *err)
{
    long c_cur = sensing_table_column(s, "current_A");
    size_t n_v = s->n_cols - (size_t)c_cur - 1;
    if (!d->features) {
        d->n_features = f->n_features;
        d->features = malloc(f->n_features * sizeof *d->features);
        d->voltages = malloc(n_v * sizeof *d->voltages);
        if (!d->features || !d->voltages)
            return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        memcpy(d->features, f->names, f->n_features * sizeof *d->features);
        d->n_voltages = n_v;
        for (size_t i = 0; i < n_v; i++)
            snprintf(d->voltages[i], NAME_SIZE, "%s", s->names[(size_t)c_cur + 1 + i]);
        snprintf(d->total, NAME_SIZE, "%s", f->total_column);
        return 0;
    }
    int same = n_v == d->n_voltages && f->n_features == d->n_features;
    for (size_t i = 0; same && i < n_v; i++)
        same = !strcmp(d->voltages[i], s->names[(size_t)c_cur + 1 + i]);
    if (!same)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: voltage columns differ from the first recording's (expected "
                              "%zu columns starting with '%s' after current_A)",
                              source, d->n_voltages, d->voltages[0]);
    return 0;
}

static int append_recording(dataset *d, const sensing_recording_ref *rec, double rate_hz,
                            size_t *frames_used, core_error *err)
{
    char sig_path[4200], mk_path[4200];
    snprintf(sig_path, sizeof sig_path, "%s/signals.csv", rec->out_dir);
    snprintf(mk_path, sizeof mk_path, "%s/markers.csv", rec->out_dir);
    sensing_table s;
    sensing_features f;
    sensing_targets t;
    if (sensing_table_read(sig_path, &s, err))
        return -1;
    int rc = sensing_features_compute(&s, sig_path, d->features ? d->total : NULL, &f, err);
    if (rc) {
        sensing_table_free(&s);
        return -1;
    }
    rc = dataset_columns(d, &s, &f, sig_path, err);
    sensing_table_free(&s);
    if (rc || sensing_targets_read(mk_path, &t, err)) {
        sensing_features_free(&f);
        return -1;
    }
    if (!d->n_markers) {
        d->n_markers = t.n_markers;
        d->has_angle = t.n_markers >= 2;
    } else if (d->n_markers != t.n_markers) {
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu markers, the first recording has %zu",
                            mk_path, t.n_markers, d->n_markers);
    }
    char label[NAME_SIZE];
    sensing_waveform_label(rec->name, label, sizeof label);
    int g = rc ? -1 : group_index(d, label);
    if (!rc && g < 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "sensing: more than 64 waveform groups");
    if (!rc)
        rc = dataset_reserve(d, f.n_frames, err);
    size_t nm = d->n_markers, used = 0;
    double last_kept = -INFINITY;
    for (size_t k = 0; !rc && k < f.n_frames; k++) {
        long i = f.frame[k] - t.frame[0];
        if (!f.valid[k] || i < 0 || (size_t)i >= t.n_frames)
            continue;
        const double *x = t.x_mm + (size_t)i * nm, *y = t.y_mm + (size_t)i * nm;
        int ok = !d->has_angle || isfinite(t.tip_angle_deg[i]);
        for (size_t j = 0; j < nm; j++)
            ok &= isfinite(x[j]) && isfinite(y[j]);
        if (!ok)
            continue;
        size_t r = d->n++;
        memcpy(d->X + r * d->n_features, f.X + k * f.n_features, f.n_features * sizeof(double));
        d->tip[r * 3] = t.tip_x_mm[i];
        d->tip[r * 3 + 1] = t.tip_y_mm[i];
        d->tip[r * 3 + 2] = d->has_angle ? t.tip_angle_deg[i] : 0.0;
        for (size_t j = 0; j < nm; j++) {
            d->cfg[r * 2 * nm + 2 * j] = x[j];
            d->cfg[r * 2 * nm + 2 * j + 1] = y[j];
        }
        d->group[r] = g;
        d->for_training[r] = f.time_s[k] >= last_kept + 1.0 / rate_hz;
        if (d->for_training[r])
            last_kept = f.time_s[k];
        used++;
    }
    if (!rc && used == 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: no frame has both finite features (current >= 1 mA) and every "
                            "marker tracked in %s", sig_path, mk_path);
    *frames_used = used;
    sensing_features_free(&f);
    sensing_targets_free(&t);
    return rc;
}

/* ------------------------------------------------------------ targets */

/* Principal components of the configurations of rows `idx`, keeping the
 * fewest that explain COMPONENT_VARIANCE of the variance (LAPACKE_dsyev). */
static int fit_components(sensing_model *m, const dataset *d, const size_t *idx, size_t n,
                          core_error *err)
{
    size_t dim = 2 * d->n_markers;
    double *C = calloc(dim * dim, sizeof *C), *w = malloc(dim * sizeof *w);
    free(m->cfg_mean), free(m->components);
    m->cfg_mean = calloc(dim, sizeof *m->cfg_mean);
    m->components = calloc(MAX_COMPONENTS * dim, sizeof *m->components);
    if (!C || !w || !m->cfg_mean || !m->components) {
        free(C), free(w);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    }
    for (size_t a = 0; a < n; a++)
        for (size_t j = 0; j < dim; j++)
            m->cfg_mean[j] += d->cfg[idx[a] * dim + j] / (double)n;
    for (size_t a = 0; a < n; a++) {
        const double *c = d->cfg + idx[a] * dim;
        for (size_t i = 0; i < dim; i++)
            for (size_t j = i; j < dim; j++)
                C[i * dim + j] += (c[i] - m->cfg_mean[i]) * (c[j] - m->cfg_mean[j]);
    }
    lapack_int info = LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', (lapack_int)dim, C,
                                    (lapack_int)dim, w);
    if (info != 0) {
        free(C), free(w);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: eigen decomposition failed (%d)",
                              (int)info);
    }
    double total = 0.0, kept = 0.0;
    for (size_t i = 0; i < dim; i++)
        total += fmax(w[i], 0.0);
    m->n_pc = 0;
    /* Eigenvalues ascend: take columns from the last. */
    while (m->n_pc < MAX_COMPONENTS && m->n_pc < dim &&
           (m->n_pc == 0 || kept < COMPONENT_VARIANCE * total)) {
        size_t col = dim - 1 - m->n_pc;
        for (size_t j = 0; j < dim; j++)
            m->components[m->n_pc * dim + j] = C[j * dim + col];
        kept += fmax(w[col], 0.0);
        m->n_pc++;
    }
    free(C), free(w);
    return 0;
}

static size_t n_outputs(const sensing_model *m)
{
    return 2 + (size_t)m->has_angle + m->n_pc;
}

static void encode_targets(const sensing_model *m, const dataset *d, size_t row, double *y)
{
    size_t dim = 2 * m->n_markers, o = 0;
    y[o++] = d->tip[row * 3];
    y[o++] = d->tip[row * 3 + 1];
    if (m->has_angle)
        y[o++] = d->tip[row * 3 + 2];
    for (size_t c = 0; c < m->n_pc; c++) {
        double s = 0.0;
        for (size_t j = 0; j < dim; j++)
            s += (d->cfg[row * dim + j] - m->cfg_mean[j]) * m->components[c * dim + j];
        y[o++] = s;
    }
}

static void decode_configuration(const sensing_model *m, const double *y, double *cfg)
{
    size_t dim = 2 * m->n_markers, first = 2 + (size_t)m->has_angle;
    for (size_t j = 0; j < dim; j++) {
        cfg[j] = m->cfg_mean[j];
        for (size_t c = 0; c < m->n_pc; c++)
            cfg[j] += y[first + c] * m->components[c * dim + j];
    }
}

/* Sums for pooled scores over held-out frames. */
typedef struct score_sums {
    double tip_se, angle_se, cfg_sum;
    size_t n;
} score_sums;

static void score_add(score_sums *s, const sensing_model *m, const dataset *d, size_t row,
                      const double *y, double *cfg)
{
    size_t nm = m->n_markers;
    double dx = y[0] - d->tip[row * 3], dy = y[1] - d->tip[row * 3 + 1];
    s->tip_se += dx * dx + dy * dy; /* EEE^2 (§2.16) */
    if (m->has_angle)
        s->angle_se += (y[2] - d->tip[row * 3 + 2]) * (y[2] - d->tip[row * 3 + 2]);
    decode_configuration(m, y, cfg);
    double se = 0.0;
    for (size_t j = 0; j < 2 * nm; j++)
        se += (cfg[j] - d->cfg[row * 2 * nm + j]) * (cfg[j] - d->cfg[row * 2 * nm + j]);
    s->cfg_sum += sqrt(se / (double)nm); /* RMSE_cfg(t_k) (§2.16) */
    s->n++;
}

static sensing_scores score_final(const score_sums *s, int has_angle)
{
    sensing_scores r;
    r.frames = s->n;
    r.tip_rmse_mm = s->n ? sqrt(s->tip_se / (double)s->n) : NAN;
    r.angle_rmse_deg = s->n && has_angle ? sqrt(s->angle_se / (double)s->n) : NAN;
    r.config_rmse_mm = s->n ? s->cfg_sum / (double)s->n : NAN;
    return r;
}

/* Fits components and the regressor on `train` rows (those marked for
 * training) and, when n_test > 0, adds the held-out rows' errors to `sums`. */
static int fit_and_score(sensing_model *m, const dataset *d, const size_t *train, size_t n_train,
                         const size_t *test, size_t n_test, score_sums *sums, core_error *err)
{
    size_t p = d->n_features, k;
    size_t *rows = malloc((n_train ? n_train : 1) * sizeof *rows), n = 0;
    if (!rows)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    for (size_t a = 0; a < n_train; a++)
        if (d->for_training[train[a]])
            rows[n++] = train[a];
    if (n < 2) {
        free(rows);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: %zu training rows, need >= 2", n);
    }
    if (fit_components(m, d, rows, n, err)) {
        free(rows);
        return -1;
    }
    k = n_outputs(m);
    double *X = malloc(n * p * sizeof *X), *Y = malloc(n * k * sizeof *Y);
    size_t nt = n_test ? n_test : 1;
    double *Xt = malloc(nt * p * sizeof *Xt), *Yt = malloc(nt * k * sizeof *Yt);
    double *cfg = malloc(2 * d->n_markers * sizeof *cfg);
    int rc = -1;
    if (!X || !Y || !Xt || !Yt || !cfg) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    for (size_t a = 0; a < n; a++) {
        memcpy(X + a * p, d->X + rows[a] * p, p * sizeof *X);
        encode_targets(m, d, rows[a], Y + a * k);
    }
    sensing_regressor_params params;
    sensing_regressor_defaults(&params, m->algorithm);
    params.seed = m->options.seed;
    sensing_regressor_destroy(m->regressor);
    m->regressor = sensing_regressor_create(&params, err);
    if (!m->regressor || sensing_regressor_fit(m->regressor, X, n, p, Y, k, err))
        goto done;
    for (size_t a = 0; a < n_test; a++)
        memcpy(Xt + a * p, d->X + test[a] * p, p * sizeof *Xt);
    if (n_test && sensing_regressor_predict(m->regressor, Xt, n_test, Yt, err))
        goto done;
    for (size_t a = 0; a < n_test; a++)
        score_add(sums, m, d, test[a], Yt + a * k, cfg);
    rc = 0;
done:
    free(rows), free(X), free(Y), free(Xt), free(Yt), free(cfg);
    return rc;
}

/* --------------------------------------------------------------- train */

static int model_copy_columns(sensing_model *m, const dataset *d, core_error *err)
{
    m->n_features = d->n_features;
    m->features = malloc(d->n_features * sizeof *m->features);
    m->n_voltages = d->n_voltages;
    m->voltages = malloc(d->n_voltages * sizeof *m->voltages);
    if (!m->features || !m->voltages)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    memcpy(m->features, d->features, d->n_features * sizeof *m->features);
    memcpy(m->voltages, d->voltages, d->n_voltages * sizeof *m->voltages);
    snprintf(m->total, sizeof m->total, "%s", d->total);
    m->n_markers = d->n_markers;
    m->has_angle = d->has_angle;
    return 0;
}

static int cross_validate(sensing_model *m, const dataset *d, sensing_cv_row *rows,
                          size_t *n_rows, double *pooled_tip, core_error *err)
{
    size_t *train = malloc(d->n * sizeof *train), *test = malloc(d->n * sizeof *test);
    if (!train || !test) {
        free(train), free(test);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    }
    score_sums all = {0};
    int rc = 0;
    for (size_t g = 0; !rc && g < d->n_groups; g++) {
        size_t n_train, n_test;
        sensing_grouped_split(d->group, d->n, (int)g, train, &n_train, test, &n_test);
        score_sums fold = {0};
        rc = fit_and_score(m, d, train, n_train, test, n_test, &fold, err);
        if (rc) {
            core_error_prefix(err, "%s, held-out %s: ", sensing_algorithm_name(m->algorithm),
                              d->groups[g]);
            break;
        }
        sensing_cv_row *r = &rows[(*n_rows)++];
        r->algorithm = m->algorithm;
        snprintf(r->held_out, sizeof r->held_out, "%s", d->groups[g]);
        r->scores = score_final(&fold, m->has_angle);
        all.tip_se += fold.tip_se, all.angle_se += fold.angle_se;
        all.cfg_sum += fold.cfg_sum, all.n += fold.n;
        if (!m->options.quiet)
            fprintf(stderr, "sensing: %-8s held-out %-10s tip RMSE %.3f mm\n",
                    sensing_algorithm_name(m->algorithm), d->groups[g], r->scores.tip_rmse_mm);
    }
    if (!rc) {
        sensing_cv_row *r = &rows[(*n_rows)++];
        r->algorithm = m->algorithm;
        snprintf(r->held_out, sizeof r->held_out, "all");
        r->scores = score_final(&all, m->has_angle);
        *pooled_tip = r->scores.tip_rmse_mm;
    }
    free(train), free(test);
    return rc;
}

static int model_keep_recordings(sensing_model *m, const sensing_recording_ref *recs, size_t n,
                                 const size_t *frames)
{
    m->n_recordings = n;
    m->recording_names = calloc(n, sizeof *m->recording_names);
    m->recording_groups = calloc(n, sizeof *m->recording_groups);
    m->recording_frames = calloc(n, sizeof *m->recording_frames);
    if (!m->recording_names || !m->recording_groups || !m->recording_frames)
        return -1;
    for (size_t i = 0; i < n; i++) {
        snprintf(m->recording_names[i], sizeof m->recording_names[i], "%s", recs[i].name);
        sensing_waveform_label(recs[i].name, m->recording_groups[i], NAME_SIZE);
        m->recording_frames[i] = frames[i];
    }
    return 0;
}

sensing_model *sensing_train(const sensing_recording_ref *recs, size_t n_recs,
                             const sensing_train_options *o, sensing_cv_row **rows_out,
                             size_t *n_rows_out, core_error *err)
{
    dataset d;
    memset(&d, 0, sizeof d);
    sensing_model *m = calloc(1, sizeof *m);
    size_t *frames = calloc(n_recs ? n_recs : 1, sizeof *frames);
    sensing_cv_row *rows = NULL;
    size_t n_rows = 0;
    *rows_out = NULL;
    *n_rows_out = 0;
    if (!m || !frames) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto fail;
    }
    m->options = *o;
    if (!(m->options.train_rate_hz > 0.0))
        m->options.train_rate_hz = 25.0;
    for (size_t i = 0; i < n_recs; i++)
        if (append_recording(&d, &recs[i], m->options.train_rate_hz, &frames[i], err)) {
            core_error_prefix(err, "recording %s: ", recs[i].name);
            goto fail;
        }
    if (d.n_groups < 2) {
        core_error_set(err, CORE_EXIT_USAGE,
                       "sensing train: the recordings cover %zu waveform group(s) (%s); "
                       "leave-one-waveform-out validation needs at least 2 (name recordings "
                       "with step, sine or trapezoid)", d.n_groups, d.n_groups ? d.groups[0] : "-");
        goto fail;
    }
    if (model_copy_columns(m, &d, err) || model_keep_recordings(m, recs, n_recs, frames))
        goto fail;
    rows = calloc(SENSING_N_ALGORITHMS * (d.n_groups + 1), sizeof *rows);
    if (!rows)
        goto fail;
    unsigned mask = o->algorithms ? o->algorithms : (1u << SENSING_N_ALGORITHMS) - 1;
    double best = INFINITY;
    int best_a = -1;
    for (int a = 0; a < SENSING_N_ALGORITHMS; a++) {
        if (!(mask & (1u << a)))
            continue;
        m->algorithm = (sensing_algorithm)a;
        double tip = INFINITY;
        if (cross_validate(m, &d, rows, &n_rows, &tip, err))
            goto fail;
        if (tip < best) {
            best = tip;
            best_a = a;
        }
    }
    if (best_a < 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing train: no algorithm gave a finite score");
        goto fail;
    }
    /* The chosen algorithm, refitted on every recording. */
    m->algorithm = (sensing_algorithm)best_a;
    size_t *all = malloc(d.n * sizeof *all);
    if (!all)
        goto fail;
    for (size_t i = 0; i < d.n; i++)
        all[i] = i;
    int rc = fit_and_score(m, &d, all, d.n, NULL, 0, NULL, err);
    free(all);
    if (rc)
        goto fail;
    m->rows = malloc(n_rows * sizeof *m->rows);
    if (!m->rows)
        goto fail;
    memcpy(m->rows, rows, n_rows * sizeof *rows);
    m->n_rows = n_rows;
    *rows_out = rows;
    *n_rows_out = n_rows;
    dataset_free(&d);
    free(frames);
    return m;
fail:
    if (!err || !err->status)
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    free(rows);
    free(frames);
    dataset_free(&d);
    sensing_model_destroy(m);
    return NULL;
}

/* ----------------------------------------------------------- save/load */

static const char *regressor_file(sensing_algorithm a)
{
    return a == SENSING_BOOSTING || a == SENSING_FOREST ? "regressor.ubj" : "regressor.json";
}

static cJSON *string_array(const char (*names)[NAME_SIZE], size_t n)
{
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; i < n; i++)
        cJSON_AddItemToArray(a, cJSON_CreateString(names[i]));
    return a;
}

static cJSON *scores_json(const sensing_cv_row *r)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "algorithm", sensing_algorithm_name(r->algorithm));
    cJSON_AddStringToObject(o, "held_out", r->held_out);
    core_json_add_number(o, "tip_rmse_mm", r->scores.tip_rmse_mm);
    core_json_add_number(o, "tip_angle_rmse_deg", r->scores.angle_rmse_deg);
    core_json_add_number(o, "config_rmse_mm", r->scores.config_rmse_mm);
    cJSON_AddNumberToObject(o, "frames", (double)r->scores.frames);
    return o;
}

static cJSON *model_json(const sensing_model *m)
{
    cJSON *root = cJSON_CreateObject();
    int major, minor, patch;
    XGBoostVersion(&major, &minor, &patch);
    char xgb[32];
    snprintf(xgb, sizeof xgb, "%d.%d.%d", major, minor, patch);
    cJSON_AddStringToObject(root, "format", "smalab-sensing-model");
    cJSON_AddNumberToObject(root, "format_version", 1);
    cJSON_AddStringToObject(root, "smalab_version", SMALAB_VERSION);
    cJSON_AddStringToObject(root, "xgboost_version", xgb);
    cJSON_AddStringToObject(root, "algorithm", sensing_algorithm_name(m->algorithm));
    cJSON_AddStringToObject(root, "regressor_file", regressor_file(m->algorithm));
    cJSON_AddStringToObject(root, "selected_by",
                            "lowest tip RMSE pooled over the held-out waveforms");
    cJSON_AddNumberToObject(root, "seed", m->options.seed);
    cJSON_AddNumberToObject(root, "train_rate_hz", m->options.train_rate_hz);
    cJSON_AddItemToObject(root, "voltage_columns", string_array(m->voltages, m->n_voltages));
    cJSON_AddStringToObject(root, "total_voltage", m->total);
    cJSON_AddItemToObject(root, "features", string_array(m->features, m->n_features));
    cJSON *t = cJSON_AddObjectToObject(root, "targets");
    cJSON *outs = cJSON_AddArrayToObject(t, "outputs");
    cJSON_AddItemToArray(outs, cJSON_CreateString("tip_x_mm"));
    cJSON_AddItemToArray(outs, cJSON_CreateString("tip_y_mm"));
    if (m->has_angle)
        cJSON_AddItemToArray(outs, cJSON_CreateString("tip_angle_deg"));
    for (size_t c = 0; c < m->n_pc; c++) {
        char name[32];
        snprintf(name, sizeof name, "config_pc%zu", c + 1);
        cJSON_AddItemToArray(outs, cJSON_CreateString(name));
    }
    cJSON_AddNumberToObject(t, "n_markers", (double)m->n_markers);
    size_t dim = 2 * m->n_markers;
    cJSON_AddItemToObject(t, "config_mean_mm", sensing_json_numbers(m->cfg_mean, dim));
    cJSON_AddItemToObject(t, "config_components",
                          sensing_json_numbers(m->components, m->n_pc * dim));
    cJSON *recs = cJSON_AddArrayToObject(root, "training_recordings");
    for (size_t i = 0; i < m->n_recordings; i++) {
        cJSON *r = cJSON_CreateObject();
        cJSON_AddStringToObject(r, "name", m->recording_names[i]);
        cJSON_AddStringToObject(r, "waveform", m->recording_groups[i]);
        cJSON_AddNumberToObject(r, "frames", (double)m->recording_frames[i]);
        cJSON_AddItemToArray(recs, r);
    }
    cJSON *scores = cJSON_AddArrayToObject(root, "scores");
    for (size_t i = 0; i < m->n_rows; i++)
        cJSON_AddItemToArray(scores, scores_json(&m->rows[i]));
    return root;
}

int sensing_model_save(const sensing_model *m, const char *dir, core_error *err)
{
    if (core_mkdir_p(dir, err))
        return -1;
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, regressor_file(m->algorithm));
    if (sensing_regressor_save(m->regressor, path, err))
        return -1;
    cJSON *root = model_json(m);
    snprintf(path, sizeof path, "%s/sensing_model.json", dir);
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}

static int load_names(const cJSON *root, const char *key, char (**out)[NAME_SIZE], size_t *n,
                      const char *path, core_error *err)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(root, key);
    if (!cJSON_IsArray(a))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s' must be an array of strings",
                              path, key);
    *n = (size_t)cJSON_GetArraySize(a);
    *out = calloc(*n ? *n : 1, sizeof **out);
    if (!*out)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    size_t i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        if (!cJSON_IsString(e))
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s'[%zu] is not a string", path,
                                  key, i);
        snprintf((*out)[i], NAME_SIZE, "%s", e->valuestring);
    }
    return 0;
}

static int load_array(const cJSON *obj, const char *key, size_t n, double *out, const char *path,
                      core_error *err)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!cJSON_IsArray(a) || (size_t)cJSON_GetArraySize(a) != n)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s' must hold %zu numbers", path, key,
                              n);
    size_t i = 0;
    for (const cJSON *e = a->child; e; e = e->next)
        out[i++] = e->valuedouble;
    return 0;
}

static int model_from_json(sensing_model *m, const cJSON *root, const char *path, core_error *err)
{
    const cJSON *fmt = cJSON_GetObjectItemCaseSensitive(root, "format");
    const cJSON *alg = cJSON_GetObjectItemCaseSensitive(root, "algorithm");
    const cJSON *total = cJSON_GetObjectItemCaseSensitive(root, "total_voltage");
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(root, "targets");
    if (!cJSON_IsString(fmt) || strcmp(fmt->valuestring, "smalab-sensing-model"))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: not a smalab sensing model (format must be "
                              "\"smalab-sensing-model\")", path);
    int a = cJSON_IsString(alg) ? sensing_algorithm_parse(alg->valuestring) : -1;
    if (a < 0 || !cJSON_IsString(total) || !cJSON_IsObject(t))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: needs algorithm (ols|ridge|knn|boosting|forest), "
                              "total_voltage and targets", path);
    m->algorithm = (sensing_algorithm)a;
    snprintf(m->total, sizeof m->total, "%s", total->valuestring);
    if (load_names(root, "features", &m->features, &m->n_features, path, err) ||
        load_names(root, "voltage_columns", &m->voltages, &m->n_voltages, path, err))
        return -1;
    const cJSON *nm = cJSON_GetObjectItemCaseSensitive(t, "n_markers");
    const cJSON *outs = cJSON_GetObjectItemCaseSensitive(t, "outputs");
    if (!cJSON_IsNumber(nm) || nm->valuedouble < 1 || nm->valuedouble > 4096 || !cJSON_IsArray(outs))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: targets need n_markers and outputs",
                              path);
    m->n_markers = (size_t)nm->valuedouble;
    size_t n_out = (size_t)cJSON_GetArraySize(outs);
    const cJSON *third = cJSON_GetArrayItem(outs, 2);
    m->has_angle = cJSON_IsString(third) && !strcmp(third->valuestring, "tip_angle_deg");
    m->n_pc = n_out - 2 - (size_t)m->has_angle;
    size_t dim = 2 * m->n_markers;
    m->cfg_mean = malloc(dim * sizeof *m->cfg_mean);
    m->components = malloc((m->n_pc * dim + 1) * sizeof *m->components);
    if (n_out < 2 || m->n_pc > MAX_COMPONENTS || !m->cfg_mean || !m->components)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: bad targets.outputs", path);
    return load_array(t, "config_mean_mm", dim, m->cfg_mean, path, err) ||
           load_array(t, "config_components", m->n_pc * dim, m->components, path, err);
}

sensing_model *sensing_model_load(const char *path, core_error *err)
{
    char dir[4096], json_path[4200];
    struct stat st;
    snprintf(dir, sizeof dir, "%s", path);
    if (stat(path, &st) == 0 && !S_ISDIR(st.st_mode)) {
        char *slash = strrchr(dir, '/');
        if (slash)
            *slash = '\0';
        else
            snprintf(dir, sizeof dir, ".");
        snprintf(json_path, sizeof json_path, "%s", path);
    } else {
        snprintf(json_path, sizeof json_path, "%s/sensing_model.json", path);
    }
    cJSON *root = core_json_read(json_path, err);
    if (!root)
        return NULL;
    sensing_model *m = calloc(1, sizeof *m);
    int rc = !m ? core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory")
                : model_from_json(m, root, json_path, err);
    cJSON_Delete(root);
    if (!rc) {
        char reg_path[8400];
        snprintf(reg_path, sizeof reg_path, "%s/%s", dir, regressor_file(m->algorithm));
        m->regressor = sensing_regressor_load(reg_path, m->algorithm, err);
        if (!m->regressor)
            rc = -1;
        else if (sensing_regressor_n_features(m->regressor) != m->n_features ||
                 sensing_regressor_n_outputs(m->regressor) != n_outputs(m))
            rc = core_error_set(err, CORE_EXIT_FAILURE,
                                "%s: regressor has %zu features / %zu outputs, the model JSON "
                                "%zu / %zu", reg_path, sensing_regressor_n_features(m->regressor),
                                sensing_regressor_n_outputs(m->regressor), m->n_features,
                                n_outputs(m));
    }
    if (rc) {
        sensing_model_destroy(m);
        return NULL;
    }
    return m;
}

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
    size_t n = f.n_frames, p = f.n_features, k = n_outputs(m), nv = 0;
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
