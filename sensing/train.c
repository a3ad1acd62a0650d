/* Training: the configuration's principal components, leave-one-waveform-out
 * cross-validation of every algorithm and the refit of the chosen one. */
#include "model_internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double COMPONENT_VARIANCE = 0.999; /* share of configuration variance kept */

void sensing_train_defaults(sensing_train_options *o)
{
    memset(o, 0, sizeof *o);
    o->seed = 1;
    o->train_rate_hz = 25.0;
    o->ambient_C = 21.0;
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

/* The hybrid regressor's tip outputs are what the physics misses. */
static void encode_targets(const sensing_model *m, const dataset *d, size_t row, double *y)
{
    size_t dim = 2 * m->n_markers, o = 0;
    double base[3] = {0.0, 0.0, 0.0}; /* the calibrated model's tip (0 without physics) */
    sensing_model_restore_tip(m, d->X + row * d->n_features, base);
    y[o++] = d->tip[row * 3] - base[0];
    y[o++] = d->tip[row * 3 + 1] - base[1];
    if (m->has_angle)
        y[o++] = d->tip[row * 3 + 2] - base[2];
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

typedef sensing_score_sums score_sums;

static void score_add(score_sums *s, const sensing_model *m, const dataset *d, size_t row,
                      const double *y, double *cfg)
{
    size_t nm = m->n_markers;
    double dx = y[0] - d->tip[row * 3], dy = y[1] - d->tip[row * 3 + 1];
    s->tip_se += dx * dx + dy * dy; /* EEE^2 (§2.16) */
    s->tip_max = fmax(s->tip_max, hypot(dx, dy));
    if (m->has_angle)
        s->angle_se += (y[2] - d->tip[row * 3 + 2]) * (y[2] - d->tip[row * 3 + 2]);
    decode_configuration(m, y, cfg);
    double se = 0.0;
    for (size_t j = 0; j < 2 * nm; j++)
        se += (cfg[j] - d->cfg[row * 2 * nm + j]) * (cfg[j] - d->cfg[row * 2 * nm + j]);
    s->cfg_sum += sqrt(se / (double)nm); /* RMSE_cfg(t_k) (§2.16) */
    s->n++;
}

void sensing_score_merge(score_sums *all, const score_sums *fold)
{
    all->tip_se += fold->tip_se, all->angle_se += fold->angle_se;
    all->cfg_sum += fold->cfg_sum, all->n += fold->n;
    all->tip_max = fmax(all->tip_max, fold->tip_max);
}

sensing_scores sensing_score_final(const score_sums *s, int has_angle)
{
    sensing_scores r;
    r.frames = s->n;
    r.tip_rmse_mm = s->n ? sqrt(s->tip_se / (double)s->n) : NAN;
    r.angle_rmse_deg = s->n && has_angle ? sqrt(s->angle_se / (double)s->n) : NAN;
    r.config_rmse_mm = s->n ? s->cfg_sum / (double)s->n : NAN;
    r.tip_max_mm = s->n ? s->tip_max : NAN;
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
    if (fit_components(m, d, rows, n, err) ||
        sensing_calibration_fit(m, d, rows, n, err)) {
        free(rows);
        return -1;
    }
    k = sensing_model_n_outputs(m);
    size_t nt = n_test ? n_test : 1;
    double *X = malloc((n > nt ? n : nt) * p * sizeof *X), *Y = malloc(n * k * sizeof *Y);
    double *Xt = malloc(nt * p * sizeof *Xt), *Yt = malloc(nt * k * sizeof *Yt);
    double *cfg = malloc(2 * d->n_markers * sizeof *cfg);
    int rc = -1;
    if (!X || !Y || !Xt || !Yt || !cfg) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    size_t pr = p - m->reg_first; /* the regressor's inputs */
    for (size_t a = 0; a < n; a++) {
        memcpy(X + a * pr, d->X + rows[a] * p + m->reg_first, pr * sizeof *X);
        encode_targets(m, d, rows[a], Y + a * k);
    }
    sensing_regressor_params params;
    sensing_regressor_defaults(&params, m->algorithm);
    params.seed = m->options.seed;
    sensing_regressor_destroy(m->regressor);
    m->regressor = sensing_regressor_create(&params, err);
    if (!m->regressor || sensing_regressor_fit(m->regressor, X, n, pr, Y, k, err))
        goto done;
    for (size_t a = 0; a < n_test; a++)
        memcpy(Xt + a * p, d->X + test[a] * p, p * sizeof *Xt);
    if (n_test && sensing_regressor_predict(m->regressor,
                                            sensing_model_regressor_inputs(m, Xt, n_test, X),
                                            n_test, Yt, err))
        goto done;
    for (size_t a = 0; a < n_test; a++) {
        sensing_model_restore_tip(m, Xt + a * p, Yt + a * k);
        score_add(sums, m, d, test[a], Yt + a * k, cfg);
    }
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

/* The physics of one cross-validation fold: its actuator and fabrication
 * moment, from its training recordings only. */
typedef struct fold_physics {
    const core_actuator *a;
    double moment_fab_Nm;
} fold_physics;

static const core_actuator *fold_actuator(const sensing_train_options *o, const char *group)
{
    for (size_t i = 0; i < o->n_fold_actuators; i++)
        if (!strcmp(o->fold_groups[i], group))
            return o->fold_actuators[i];
    return o->actuator;
}

/* folds[g] for the fold holding out group g, folds[n_groups] for the refit
 * on every recording: the actuator and M_fab of the training recordings'
 * rest frames under it. */
static int prepare_folds(const sensing_model *m, const dataset *d,
                         const sensing_recording_ref *recs, size_t n_recs,
                         const sensing_train_options *o, fold_physics *folds, core_error *err)
{
    for (size_t g = 0; g <= d->n_groups; g++) {
        folds[g].a = g < d->n_groups ? fold_actuator(o, d->groups[g]) : o->actuator;
        folds[g].moment_fab_Nm = 0.0;
    }
    if (!m->physics || !o->physics_fitted)
        return 0; /* the fabrication bend is left to the residual */
    sensing_observer_data *data = calloc(n_recs, sizeof *data);
    unsigned char *use = calloc(n_recs, 1);
    int *group = calloc(n_recs, sizeof *group);
    int rc = !data || !use || !group
                 ? core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory") : 0;
    for (size_t i = 0; !rc && i < n_recs; i++) {
        char label[NAME_SIZE];
        sensing_recording_group(&recs[i], label, sizeof label);
        for (size_t g = 0; g < d->n_groups; g++)
            if (!strcmp(d->groups[g], label))
                group[i] = (int)g;
        rc = sensing_observer_data_read(&recs[i], m->total, &data[i], err);
    }
    for (size_t g = 0; !rc && g <= d->n_groups; g++) {
        for (size_t i = 0; i < n_recs; i++)
            use[i] = g == d->n_groups || group[i] != (int)g;
        rc = sensing_rest_moment(folds[g].a, o->ambient_C, data, n_recs, use,
                                 &folds[g].moment_fab_Nm, err);
    }
    for (size_t i = 0; data && i < n_recs; i++)
        sensing_observer_data_free(&data[i]);
    free(data), free(use), free(group);
    return rc;
}

static int cross_validate(sensing_model *m, dataset *d, const fold_physics *folds,
                          sensing_cv_row *rows, size_t *n_rows, double *pooled_tip,
                          double *worst_tip, core_error *err)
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
        if (m->physics)
            rc = sensing_dataset_physics(d, folds[g].a, folds[g].moment_fab_Nm, err);
        if (!rc)
            rc = fit_and_score(m, d, train, n_train, test, n_test, &fold, err);
        if (rc) {
            core_error_prefix(err, "%s, held-out %s: ", sensing_algorithm_name(m->algorithm),
                              d->groups[g]);
            break;
        }
        sensing_cv_row *r = &rows[(*n_rows)++];
        r->algorithm = m->algorithm;
        snprintf(r->held_out, sizeof r->held_out, "%s", d->groups[g]);
        r->scores = sensing_score_final(&fold, m->has_angle);
        if (!(r->scores.tip_rmse_mm <= *worst_tip))
            *worst_tip = r->scores.tip_rmse_mm; /* NaN is worst */
        sensing_score_merge(&all, &fold);
        if (!m->options.quiet)
            fprintf(stderr, "sensing: %-8s held-out %-10s tip RMSE %.3f mm\n",
                    sensing_algorithm_name(m->algorithm), d->groups[g], r->scores.tip_rmse_mm);
    }
    if (!rc) {
        sensing_cv_row *r = &rows[(*n_rows)++];
        r->algorithm = m->algorithm;
        snprintf(r->held_out, sizeof r->held_out, "all");
        r->scores = sensing_score_final(&all, m->has_angle);
        *pooled_tip = r->scores.tip_rmse_mm;
    }
    free(train), free(test);
    return rc;
}

/* The hybrid model keeps its actuator and where the model's tip lies among
 * the features. */
static int model_keep_physics(sensing_model *m, const sensing_train_options *o, core_error *err)
{
    m->physics = o->actuator != NULL;
    m->ambient_C = o->ambient_C;
    if (!m->physics)
        return 0;
    if (core_actuator_copy(&m->actuator, o->actuator))
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    return sensing_model_find_physics(m, err);
}

/* The training range of every feature (out_of_range flags) and the saved
 * algorithm's worst held-out tip RMSE (the floor of tip_sigma_mm). */
static int model_keep_range(sensing_model *m, const dataset *d, const sensing_cv_row *rows,
                            size_t n_rows, core_error *err)
{
    size_t p = d->n_features;
    m->feature_min = malloc(p * sizeof *m->feature_min);
    m->feature_max = malloc(p * sizeof *m->feature_max);
    if (!m->feature_min || !m->feature_max)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    for (size_t j = 0; j < p; j++)
        m->feature_min[j] = INFINITY, m->feature_max[j] = -INFINITY;
    for (size_t i = 0; i < d->n; i++)
        for (size_t j = 0; j < p; j++) {
            m->feature_min[j] = fmin(m->feature_min[j], d->X[i * p + j]);
            m->feature_max[j] = fmax(m->feature_max[j], d->X[i * p + j]);
        }
    m->heldout_tip_rmse_mm = 0.0;
    for (size_t i = 0; i < n_rows; i++)
        if (rows[i].algorithm == m->algorithm && strcmp(rows[i].held_out, "all"))
            m->heldout_tip_rmse_mm = fmax(m->heldout_tip_rmse_mm, rows[i].scores.tip_rmse_mm);
    return 0;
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
        sensing_recording_group(&recs[i], m->recording_groups[i], NAME_SIZE);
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
    fold_physics *folds = NULL;
    const core_actuator **fold_a = NULL;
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
    d.actuator = o->actuator;
    d.ambient_C = o->ambient_C;
    for (size_t i = 0; i < n_recs; i++)
        if (sensing_dataset_append(&d, &recs[i], m->options.train_rate_hz, &frames[i], err)) {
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
    if (model_copy_columns(m, &d, err) || model_keep_recordings(m, recs, n_recs, frames) ||
        model_keep_physics(m, o, err))
        goto fail;
    m->reg_first = m->physics && o->physics_fitted ? d.phys_first : 0;
    rows = calloc(SENSING_N_ALGORITHMS * (d.n_groups + 1), sizeof *rows);
    folds = calloc(d.n_groups + 1, sizeof *folds);
    fold_a = calloc(d.n_groups + 1, sizeof *fold_a);
    if (!rows || !folds || !fold_a || prepare_folds(m, &d, recs, n_recs, o, folds, err))
        goto fail;
    for (size_t g = 0; g <= d.n_groups; g++)
        fold_a[g] = folds[g].a;
    unsigned mask = o->algorithms ? o->algorithms : (1u << SENSING_N_ALGORITHMS) - 1;
    double best = INFINITY;
    int best_a = -1, best_outliers = 1;
    for (int a = 0; a < SENSING_N_ALGORITHMS; a++) {
        if (!(mask & (1u << a)))
            continue;
        m->algorithm = (sensing_algorithm)a;
        double pooled = INFINITY, worst = -INFINITY, worst_max = -INFINITY;
        if ((a == SENSING_OBSERVER || a == SENSING_MODEL) && !m->physics) {
            if (!o->algorithms)
                continue; /* the default set: only for hybrid models */
            core_error_set(err, CORE_EXIT_USAGE, "sensing train: the %s needs the hybrid "
                           "model (--physics on with a beam actuator)",
                           sensing_algorithm_name((sensing_algorithm)a));
            goto fail;
        }
        size_t first_row = n_rows;
        if (a == SENSING_OBSERVER
                ? sensing_observer_cross_validate(m, recs, n_recs, d.groups, d.n_groups, fold_a,
                                                  rows, &n_rows, &pooled, &worst, err)
                : cross_validate(m, &d, folds, rows, &n_rows, &pooled, &worst, err))
            goto fail;
        for (size_t r = first_row; r < n_rows; r++)
            if (!(rows[r].scores.tip_max_mm <= worst_max))
                worst_max = rows[r].scores.tip_max_mm; /* NaN is worst */
        double tip = o->select_max ? worst_max : o->select_pooled ? pooled : worst;
        /* worst: an algorithm with outlier frames on a held-out waveform ranks after
         * every one without */
        int outliers = !o->select_max && !o->select_pooled &&
                       !(sensing_cv_worst_ratio(rows + first_row, n_rows - first_row,
                                                (sensing_algorithm)a) <= SENSING_OUTLIER_RATIO);
        if ((outliers < best_outliers && tip < INFINITY) ||
            (outliers == best_outliers && tip < best)) {
            best = tip;
            best_a = a;
            best_outliers = outliers;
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
    m->moment_fab_Nm = folds[d.n_groups].moment_fab_Nm;
    int rc = m->physics ? sensing_dataset_physics(&d, folds[d.n_groups].a, m->moment_fab_Nm, err)
                        : 0;
    if (!rc && m->algorithm == SENSING_OBSERVER) { /* refitted in its cross-validation */
        sensing_regressor_destroy(m->regressor);
        m->regressor = NULL;
        rc = fit_components(m, &d, all, d.n, err); /* the saved targets' layout */
    } else if (!rc) {
        rc = fit_and_score(m, &d, all, d.n, NULL, 0, NULL, err);
    }
    free(all);
    if (rc || model_keep_range(m, &d, rows, n_rows, err))
        goto fail;
    m->rows = malloc(n_rows * sizeof *m->rows);
    if (!m->rows)
        goto fail;
    memcpy(m->rows, rows, n_rows * sizeof *rows);
    m->n_rows = n_rows;
    *rows_out = rows;
    *n_rows_out = n_rows;
    sensing_dataset_free(&d);
    free(frames), free(folds), free(fold_a);
    return m;
fail:
    if (!err || !err->status)
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    free(rows), free(folds), free(fold_a);
    free(frames);
    sensing_dataset_free(&d);
    sensing_model_destroy(m);
    return NULL;
}
