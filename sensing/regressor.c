/* Regressors behind one interface: least squares and ridge (LAPACKE), k nearest
 * neighbours, and XGBoost's boosted trees and random forest. */
#include "sensing.h"
#include "internal.h"

#include <cjson/cJSON.h>
#include <lapacke.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <xgboost/c_api.h>


static const char *const ALGORITHM_NAMES[SENSING_N_ALGORITHMS] = {
    "ols", "ridge", "knn", "boosting", "forest", "observer", "model"};

const char *sensing_algorithm_name(sensing_algorithm a)
{
    return (unsigned)a < SENSING_N_ALGORITHMS ? ALGORITHM_NAMES[a] : "?";
}

int sensing_algorithm_parse(const char *name)
{
    for (int a = 0; a < SENSING_N_ALGORITHMS; a++)
        if (!strcmp(name, ALGORITHM_NAMES[a]))
            return a;
    return -1;
}

static int is_tree(sensing_algorithm a)
{
    return a == SENSING_BOOSTING || a == SENSING_FOREST;
}

void sensing_regressor_defaults(sensing_regressor_params *p, sensing_algorithm a)
{
    memset(p, 0, sizeof *p);
    p->algorithm = a;
    p->seed = 1;
    p->nthread = 2;
    p->poly_degree = 2;
    p->ridge_lambda = 1e-3;
    p->knn_k = 5;
    p->colsample_bynode = 1.0;
    if (a == SENSING_FOREST) {
        /* 32 histogram bins and 5 rows per leaf (spec 4.4) instead of exact
         * one-row leaves: the price in accuracy is in sensing.h. */
        p->n_trees = 100;
        p->eta = 1.0;
        p->max_depth = 20;
        p->min_child_weight = 5.0;
        p->subsample = 0.632;
        p->reg_lambda = 0.0;
        p->max_bin = 32;
        snprintf(p->tree_method, sizeof p->tree_method, "hist");
    } else {
        p->n_trees = 1;
        p->rounds = 300;
        p->eta = 0.1;
        p->max_depth = 6;
        p->min_child_weight = 1.0;
        p->subsample = 0.8;
        p->reg_lambda = 1.0;
        p->max_bin = 256;
        snprintf(p->tree_method, sizeof p->tree_method, "exact");
    }
}

sensing_regressor *sensing_regressor_create(const sensing_regressor_params *p, core_error *err)
{
    if ((unsigned)p->algorithm >= SENSING_N_ALGORITHMS || p->algorithm == SENSING_OBSERVER) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: unknown algorithm %d", p->algorithm);
        return NULL;
    }
    sensing_regressor *r = calloc(1, sizeof *r);
    if (!r) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    r->p = *p;
    return r;
}

static void release_fit(sensing_regressor *r)
{
    free(r->x_mean), free(r->x_scale), free(r->t_mean), free(r->t_scale), free(r->coef);
    free(r->z_train), free(r->y_train), free(r->y_mean), free(r->y_scale);
    r->x_mean = r->x_scale = r->t_mean = r->t_scale = r->coef = NULL;
    r->z_train = r->y_train = r->y_mean = r->y_scale = NULL;
    if (r->booster)
        XGBoosterFree(r->booster);
    r->booster = NULL;
    r->fitted = 0;
}

void sensing_regressor_destroy(sensing_regressor *r)
{
    if (!r)
        return;
    release_fit(r);
    free(r);
}

size_t sensing_regressor_n_features(const sensing_regressor *r) { return r->n_features; }
size_t sensing_regressor_n_outputs(const sensing_regressor *r) { return r->n_outputs; }
const sensing_regressor_params *sensing_regressor_get_params(const sensing_regressor *r)
{
    return &r->p;
}

/* Column means and standard deviations of an n x p matrix (scale 1 for a
 * constant column, so that it standardises to 0). */
void sensing_column_moments(const double *A, size_t n, size_t p, double *mean, double *scale)
{
    for (size_t j = 0; j < p; j++) {
        double s = 0.0, ss = 0.0;
        for (size_t i = 0; i < n; i++)
            s += A[i * p + j];
        double m = s / (double)n;
        for (size_t i = 0; i < n; i++)
            ss += (A[i * p + j] - m) * (A[i * p + j] - m);
        double sd = sqrt(ss / (double)n);
        mean[j] = m;
        scale[j] = sd > 1e-12 * (fabs(m) + 1e-300) && sd > 0.0 ? sd : 1.0;
    }
}

/* ------------------------------------------------------- least squares */

static size_t term_count(const sensing_regressor *r)
{
    size_t p = r->n_features;
    if (r->p.algorithm == SENSING_MODEL)
        return 0; /* the intercept alone: the mean residual */
    return r->p.algorithm == SENSING_RIDGE && r->p.poly_degree >= 2 ? p + p * (p + 1) / 2 : p;
}

/* The regression terms of one row: standardised features, then (degree 2)
 * their squares and pairwise products. */
static void row_terms(const sensing_regressor *r, const double *x, double *terms)
{
    size_t p = r->n_terms ? r->n_features : 0, j = 0; /* model: no terms */
    for (size_t a = 0; a < p; a++)
        terms[j++] = (x[a] - r->x_mean[a]) / r->x_scale[a];
    if (j == r->n_terms)
        return;
    for (size_t a = 0; a < p; a++)
        for (size_t b = a; b < p; b++)
            terms[j++] = terms[a] * terms[b];
}

/* min ||[1 T; 0 sqrt(lambda n) I] c - [Y; 0]|| through LAPACKE_dgelsd (SVD:
 * collinear features, e.g. R = V/I at a constant current, are not an error). */
static int fit_linear(sensing_regressor *r, const double *X, size_t n, const double *Y,
                      core_error *err)
{
    size_t p = r->n_features, k = r->n_outputs;
    r->n_terms = term_count(r);
    size_t m = r->n_terms, cols = m + 1;
    double lambda = r->p.algorithm == SENSING_RIDGE ? r->p.ridge_lambda * (double)n : 0.0;
    size_t rows = n + (lambda > 0.0 ? m : 0), ldb = rows > cols ? rows : cols;
    double *T = malloc((n * m > 0 ? n * m : 1) * sizeof *T), *A = calloc(rows * cols, sizeof *A),
           *B = calloc(ldb * k, sizeof *B), *sv = malloc(cols * sizeof *sv);
    r->t_mean = malloc((m ? m : 1) * sizeof(double));
    r->t_scale = malloc((m ? m : 1) * sizeof(double));
    r->coef = malloc(cols * k * sizeof(double));
    int rc = -1;
    if (!T || !A || !B || !sv || !r->t_mean || !r->t_scale || !r->coef) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu x %zu terms)", n, m);
        goto done;
    }
    for (size_t i = 0; i < n; i++)
        row_terms(r, X + i * p, T + i * m);
    sensing_column_moments(T, n, m, r->t_mean, r->t_scale);
    for (size_t i = 0; i < n; i++) {
        A[i * cols] = 1.0;
        for (size_t j = 0; j < m; j++)
            A[i * cols + 1 + j] = (T[i * m + j] - r->t_mean[j]) / r->t_scale[j];
        for (size_t o = 0; o < k; o++)
            B[i * k + o] = Y[i * k + o];
    }
    for (size_t j = 0; lambda > 0.0 && j < m; j++)
        A[(n + j) * cols + 1 + j] = sqrt(lambda);
    lapack_int rank;
    lapack_int info = LAPACKE_dgelsd(LAPACK_ROW_MAJOR, (lapack_int)rows, (lapack_int)cols,
                                     (lapack_int)k, A, (lapack_int)cols, B, (lapack_int)k, sv,
                                     1e-12, &rank);
    if (info != 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: least squares failed (dgelsd info %d)",
                       (int)info);
        goto done;
    }
    memcpy(r->coef, B, cols * k * sizeof *B);
    rc = 0;
done:
    free(T), free(A), free(B), free(sv);
    return rc;
}

static void predict_linear(const sensing_regressor *r, const double *X, size_t n, double *Y)
{
    size_t p = r->n_features, k = r->n_outputs, m = r->n_terms;
    double *terms = malloc((m ? m : 1) * sizeof *terms);
    for (size_t i = 0; i < n; i++) {
        row_terms(r, X + i * p, terms);
        for (size_t o = 0; o < k; o++) {
            double y = r->coef[o];
            for (size_t j = 0; j < m; j++)
                y += r->coef[(1 + j) * k + o] * (terms[j] - r->t_mean[j]) / r->t_scale[j];
            Y[i * k + o] = y;
        }
    }
    free(terms);
}

/* ------------------------------------------------------------------ knn */

static int fit_knn(sensing_regressor *r, const double *X, size_t n, const double *Y,
                   core_error *err)
{
    size_t p = r->n_features, k = r->n_outputs;
    r->n_train = n;
    r->z_train = malloc(n * p * sizeof(double));
    r->y_train = malloc(n * k * sizeof(double));
    if (!r->z_train || !r->y_train)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (knn, %zu rows)", n);
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < p; j++)
            r->z_train[i * p + j] = (X[i * p + j] - r->x_mean[j]) / r->x_scale[j];
    memcpy(r->y_train, Y, n * k * sizeof(double));
    return 0;
}

/* Brute force: the k smallest squared distances kept sorted; ties go to the
 * earlier training row, so the result does not depend on anything but data. */
static void predict_knn(const sensing_regressor *r, const double *X, size_t n, double *Y,
                        double *S)
{
    size_t p = r->n_features, k_out = r->n_outputs;
    size_t k = (size_t)(r->p.knn_k > 0 ? r->p.knn_k : 1);
    if (k > r->n_train)
        k = r->n_train;
    double *z = malloc(p * sizeof *z), *best_d = malloc(k * sizeof *best_d);
    size_t *best_i = malloc(k * sizeof *best_i);
    for (size_t q = 0; q < n; q++) {
        for (size_t j = 0; j < p; j++)
            z[j] = (X[q * p + j] - r->x_mean[j]) / r->x_scale[j];
        size_t found = 0;
        for (size_t i = 0; i < r->n_train; i++) {
            const double *t = r->z_train + i * p;
            double d = 0.0;
            for (size_t j = 0; j < p; j++)
                d += (z[j] - t[j]) * (z[j] - t[j]);
            if (found == k && d >= best_d[k - 1])
                continue;
            size_t pos = found < k ? found++ : k - 1;
            while (pos > 0 && best_d[pos - 1] > d) {
                best_d[pos] = best_d[pos - 1];
                best_i[pos] = best_i[pos - 1];
                pos--;
            }
            best_d[pos] = d;
            best_i[pos] = i;
        }
        for (size_t o = 0; o < k_out; o++) {
            double s = 0.0, ss = 0.0;
            for (size_t a = 0; a < found; a++) {
                double y = r->y_train[best_i[a] * k_out + o];
                s += y, ss += y * y;
            }
            double mean = s / (double)found;
            Y[q * k_out + o] = mean;
            if (S) /* the neighbours' spread */
                S[q * k_out + o] = sqrt(fmax(ss / (double)found - mean * mean, 0.0));
        }
    }
    free(z), free(best_d), free(best_i);
}

/* ------------------------------------------------------------ interface */

int sensing_regressor_fit(sensing_regressor *r, const double *X, size_t n_rows,
                          size_t n_features, const double *Y, size_t n_outputs, core_error *err)
{
    release_fit(r);
    if (n_rows == 0 || n_features == 0 || n_outputs == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "sensing: nothing to fit (%zu rows, %zu features, %zu outputs)",
                              n_rows, n_features, n_outputs);
    for (size_t i = 0; i < n_rows * n_features; i++)
        if (!isfinite(X[i]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "sensing: feature %zu of training row %zu is not finite",
                                  i % n_features, i / n_features);
    for (size_t i = 0; i < n_rows * n_outputs; i++)
        if (!isfinite(Y[i]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "sensing: target %zu of training row %zu is not finite",
                                  i % n_outputs, i / n_outputs);
    r->n_features = n_features;
    r->n_outputs = n_outputs;
    int rc;
    if (is_tree(r->p.algorithm)) {
        rc = sensing_trees_fit(r, X, n_rows, Y, err);
    } else {
        r->x_mean = malloc(n_features * sizeof(double));
        r->x_scale = malloc(n_features * sizeof(double));
        if (!r->x_mean || !r->x_scale)
            return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        sensing_column_moments(X, n_rows, n_features, r->x_mean, r->x_scale);
        rc = r->p.algorithm == SENSING_KNN ? fit_knn(r, X, n_rows, Y, err)
                                           : fit_linear(r, X, n_rows, Y, err);
    }
    if (rc) {
        release_fit(r);
        return -1;
    }
    r->fitted = 1;
    return 0;
}

int sensing_regressor_predict_spread(const sensing_regressor *r, const double *X, size_t n_rows,
                                     double *Y_out, double *S_out, core_error *err)
{
    if (!r->fitted)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: regressor used before fit");
    if (n_rows == 0)
        return 0;
    if (is_tree(r->p.algorithm))
        return sensing_trees_predict(r, X, n_rows, Y_out, S_out, err);
    if (r->p.algorithm == SENSING_KNN) {
        predict_knn(r, X, n_rows, Y_out, S_out);
        return 0;
    }
    predict_linear(r, X, n_rows, Y_out);
    for (size_t i = 0; S_out && i < n_rows * r->n_outputs; i++)
        S_out[i] = NAN;
    return 0;
}

int sensing_regressor_predict(const sensing_regressor *r, const double *X, size_t n_rows,
                              double *Y_out, core_error *err)
{
    return sensing_regressor_predict_spread(r, X, n_rows, Y_out, NULL, err);
}

/* ---------------------------------------------------------- save / load */

cJSON *sensing_json_numbers(const double *v, size_t n)
{
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; i < n; i++) {
        char text[40];
        if (isfinite(v[i]))
            snprintf(text, sizeof text, "%.17g", v[i]);
        else
            snprintf(text, sizeof text, "null");
        cJSON_AddItemToArray(a, cJSON_CreateRaw(text));
    }
    return a;
}

static cJSON *numbers(const double *v, size_t n)
{
    return sensing_json_numbers(v, n);
}

int sensing_json_read_numbers(const cJSON *obj, const char *key, size_t n, double **out,
                              const char *path, core_error *err)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!cJSON_IsArray(a) || (size_t)cJSON_GetArraySize(a) != n)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s' must be an array of %zu numbers",
                              path, key, n);
    *out = malloc((n ? n : 1) * sizeof(double));
    if (!*out)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    size_t i = 0;
    for (const cJSON *e = a->child; e; e = e->next, i++) {
        if (!cJSON_IsNumber(e))
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s'[%zu] is not a number", path,
                                  key, i);
        (*out)[i] = e->valuedouble;
    }
    return 0;
}

static int save_json(const sensing_regressor *r, const char *path, core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "algorithm", sensing_algorithm_name(r->p.algorithm));
    cJSON_AddNumberToObject(root, "n_features", (double)r->n_features);
    cJSON_AddNumberToObject(root, "n_outputs", (double)r->n_outputs);
    cJSON_AddNumberToObject(root, "poly_degree", r->p.poly_degree);
    cJSON_AddNumberToObject(root, "ridge_lambda", r->p.ridge_lambda);
    cJSON_AddNumberToObject(root, "knn_k", r->p.knn_k);
    cJSON_AddItemToObject(root, "x_mean", numbers(r->x_mean, r->n_features));
    cJSON_AddItemToObject(root, "x_scale", numbers(r->x_scale, r->n_features));
    if (r->p.algorithm == SENSING_KNN) {
        cJSON_AddNumberToObject(root, "n_train", (double)r->n_train);
        cJSON_AddItemToObject(root, "z_train", numbers(r->z_train, r->n_train * r->n_features));
        cJSON_AddItemToObject(root, "y_train", numbers(r->y_train, r->n_train * r->n_outputs));
    } else {
        cJSON_AddNumberToObject(root, "n_terms", (double)r->n_terms);
        cJSON_AddItemToObject(root, "term_mean", numbers(r->t_mean, r->n_terms));
        cJSON_AddItemToObject(root, "term_scale", numbers(r->t_scale, r->n_terms));
        cJSON_AddItemToObject(root, "coef", numbers(r->coef, (r->n_terms + 1) * r->n_outputs));
    }
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}

int sensing_regressor_save(const sensing_regressor *r, const char *path, core_error *err)
{
    if (!r->fitted)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: regressor saved before fit", path);
    return is_tree(r->p.algorithm) ? sensing_trees_save(r, path, err) : save_json(r, path, err);
}

int sensing_json_size(const cJSON *root, const char *key, size_t *out, const char *path,
                      core_error *err)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, key);
    if (!cJSON_IsNumber(v) || v->valuedouble < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: '%s' must be a non-negative number",
                              path, key);
    *out = (size_t)v->valuedouble;
    return 0;
}

static int load_json(sensing_regressor *r, const char *path, core_error *err)
{
    cJSON *root = core_json_read(path, err);
    if (!root)
        return -1;
    int rc = sensing_json_size(root, "n_features", &r->n_features, path, err) ||
             sensing_json_size(root, "n_outputs", &r->n_outputs, path, err) ||
             sensing_json_read_numbers(root, "x_mean", r->n_features, &r->x_mean, path, err) ||
             sensing_json_read_numbers(root, "x_scale", r->n_features, &r->x_scale, path, err);
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(root, "poly_degree");
    r->p.poly_degree = cJSON_IsNumber(v) ? v->valueint : 1;
    v = cJSON_GetObjectItemCaseSensitive(root, "knn_k");
    r->p.knn_k = cJSON_IsNumber(v) ? v->valueint : 5;
    if (!rc && r->p.algorithm == SENSING_KNN)
        rc = sensing_json_size(root, "n_train", &r->n_train, path, err) ||
             sensing_json_read_numbers(root, "z_train", r->n_train * r->n_features, &r->z_train, path, err) ||
             sensing_json_read_numbers(root, "y_train", r->n_train * r->n_outputs, &r->y_train, path, err);
    else if (!rc)
        rc = sensing_json_size(root, "n_terms", &r->n_terms, path, err) ||
             sensing_json_read_numbers(root, "term_mean", r->n_terms, &r->t_mean, path, err) ||
             sensing_json_read_numbers(root, "term_scale", r->n_terms, &r->t_scale, path, err) ||
             sensing_json_read_numbers(root, "coef", (r->n_terms + 1) * r->n_outputs, &r->coef, path, err);
    if (!rc && r->p.algorithm != SENSING_KNN && r->n_terms != term_count(r))
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: n_terms %zu does not match %zu features",
                            path, r->n_terms, r->n_features);
    cJSON_Delete(root);
    return rc ? -1 : 0;
}

sensing_regressor *sensing_regressor_load(const char *path, sensing_algorithm a, core_error *err)
{
    sensing_regressor_params p;
    sensing_regressor_defaults(&p, a);
    sensing_regressor *r = sensing_regressor_create(&p, err);
    if (!r)
        return NULL;
    int rc = is_tree(a) ? sensing_trees_load(r, path, err) : load_json(r, path, err);
    if (rc || r->n_outputs == 0) {
        if (!rc)
            core_error_set(err, CORE_EXIT_FAILURE, "%s: regressor without outputs", path);
        sensing_regressor_destroy(r);
        return NULL;
    }
    r->fitted = 1;
    return r;
}
