/* The XGBoost regressors: gradient-boosted trees and the random forest (one
 * tree per round), their prediction with the forest's spread, and the UBJ
 * model file. */
#include "internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <xgboost/c_api.h>

/* ---------------------------------------------------------------- trees */

static int xgb_fail(core_error *err, const char *what)
{
    return core_error_set(err, CORE_EXIT_FAILURE, "sensing: XGBoost %s: %s", what,
                          XGBGetLastError());
}

static int xgb_matrix(const double *X, size_t n, size_t p, DMatrixHandle *out, core_error *err)
{
    float *f = malloc((n * p + 1) * sizeof *f);
    if (!f)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu rows)", n);
    for (size_t i = 0; i < n * p; i++)
        f[i] = (float)X[i];
    int rc = XGDMatrixCreateFromMat(f, (bst_ulong)n, (bst_ulong)p, NAN, out);
    free(f);
    return rc ? xgb_fail(err, "DMatrix") : 0;
}

static int xgb_set(BoosterHandle b, const char *key, const char *fmt, double v, core_error *err)
{
    char text[64];
    snprintf(text, sizeof text, fmt, v);
    if (XGBoosterSetParam(b, key, text))
        return xgb_fail(err, key);
    return 0;
}

/* The parameters of sensing_regressor_params, as documented in sensing.h. */
static int xgb_params(BoosterHandle b, const sensing_regressor_params *p, core_error *err)
{
    static const char *const FIXED[][2] = {{"booster", "gbtree"},
                                           {"objective", "reg:squarederror"},
                                           {"base_score", "0"},
                                           {"verbosity", "0"}};
    for (size_t i = 0; i < sizeof FIXED / sizeof FIXED[0]; i++)
        if (XGBoosterSetParam(b, FIXED[i][0], FIXED[i][1]))
            return xgb_fail(err, FIXED[i][0]);
    if (XGBoosterSetParam(b, "tree_method", p->tree_method[0] ? p->tree_method : "exact"))
        return xgb_fail(err, "tree_method");
    /* The forest grows one tree per round (grow_forest): each carries
     * 1/n_trees of the forest's weight eta. */
    int forest = p->algorithm == SENSING_FOREST;
    double trees = p->n_trees > 0 ? p->n_trees : 1;
    return xgb_set(b, "seed", "%.0f", (double)p->seed, err) ||
           xgb_set(b, "num_parallel_tree", "%.0f", forest ? 1.0 : trees, err) ||
           xgb_set(b, "eta", "%.17g", forest ? p->eta / trees : p->eta, err) ||
           xgb_set(b, "max_depth", "%.0f", (double)p->max_depth, err) ||
           xgb_set(b, "min_child_weight", "%.17g", p->min_child_weight, err) ||
           xgb_set(b, "subsample", "%.17g", p->subsample, err) ||
           xgb_set(b, "colsample_bynode", "%.17g", p->colsample_bynode, err) ||
           xgb_set(b, "lambda", "%.17g", p->reg_lambda, err) ||
           xgb_set(b, "max_bin", "%.0f", (double)p->max_bin, err);
}

/* Threads for a problem of `cells` = rows x features: below SMALL_PROBLEM one
 * thread, since OpenMP's spin-waiting on busy cores made two threads 20x slower
 * than one (measured: 100 trees on 1000 rows, 20 s vs 0.8 s with the machine
 * loaded); results do not depend on the thread count. */
enum { SMALL_PROBLEM = 200000 };
static int xgb_threads(BoosterHandle b, const sensing_regressor_params *p, size_t cells,
                       core_error *err)
{
    int n = cells < SMALL_PROBLEM ? 1 : (p->nthread > 0 ? p->nthread : 2);
    return xgb_set(b, "nthread", "%.0f", (double)n, err);
}

/* The random forest, one tree per boosting round: every round gets the
 * gradient of the squared error at a zero prediction (g = -y, h = 1), not at
 * the rounds before, so each tree is fitted to the labels themselves on its
 * own row subsample, with leaves mean(y)/n_trees (eta = 1/n_trees, lambda 0),
 * and the model's sum is the mean of the trees. These are the trees that
 * num_parallel_tree grows in one round (bench_forest: the same test RMSE to
 * four digits); one per layer lets predict_trees walk them one at a time. */
static int grow_forest(sensing_regressor *r, DMatrixHandle d, const float *labels, size_t cells,
                       core_error *err)
{
    float *grad = malloc(cells * sizeof *grad), *hess = malloc(cells * sizeof *hess);
    int rc = -1;
    if (!grad || !hess) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu labels)", cells);
        goto done;
    }
    for (size_t i = 0; i < cells; i++) {
        grad[i] = -labels[i];
        hess[i] = 1.0f;
    }
    int trees = r->p.n_trees > 0 ? r->p.n_trees : 1;
    for (int t = 0; t < trees; t++)
        if (XGBoosterBoostOneIter(r->booster, d, grad, hess, (bst_ulong)cells)) {
            xgb_fail(err, "training");
            goto done;
        }
    rc = 0;
done:
    free(grad), free(hess);
    return rc;
}

int sensing_trees_fit(sensing_regressor *r, const double *X, size_t n, const double *Y,
                     core_error *err)
{
    size_t p = r->n_features, k = r->n_outputs;
    r->y_mean = malloc(k * sizeof(double));
    r->y_scale = malloc(k * sizeof(double));
    float *labels = malloc(n * k * sizeof *labels);
    DMatrixHandle d = NULL;
    int rc = -1;
    if (!r->y_mean || !r->y_scale || !labels) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory (%zu rows)", n);
        goto done;
    }
    /* Standardised outputs: one base_score (0) then suits every output. */
    sensing_column_moments(Y, n, k, r->y_mean, r->y_scale);
    for (size_t i = 0; i < n * k; i++)
        labels[i] = (float)((Y[i] - r->y_mean[i % k]) / r->y_scale[i % k]);
    if (xgb_matrix(X, n, p, &d, err))
        goto done;
    char iface[256];
    snprintf(iface, sizeof iface,
             "{\"data\":[%llu,true],\"shape\":[%zu,%zu],\"typestr\":\"<f4\",\"version\":3}",
             (unsigned long long)(uintptr_t)labels, n, k);
    if (XGDMatrixSetInfoFromInterface(d, "label", iface)) {
        xgb_fail(err, "labels");
        goto done;
    }
    if (XGBoosterCreate(&d, 1, &r->booster)) {
        xgb_fail(err, "create");
        goto done;
    }
    if (xgb_params(r->booster, &r->p, err) || xgb_threads(r->booster, &r->p, n * p, err))
        goto done;
    if (r->p.algorithm == SENSING_FOREST) {
        rc = grow_forest(r, d, labels, n * k, err);
        goto done;
    }
    int rounds = r->p.rounds > 0 ? r->p.rounds : 1;
    for (int it = 0; it < rounds; it++)
        if (XGBoosterUpdateOneIter(r->booster, it, d)) {
            xgb_fail(err, "training");
            goto done;
        }
    rc = 0;
done:
    if (d)
        XGDMatrixFree(d);
    free(labels);
    return rc;
}

/* Adds layers [begin, end) of the model's prediction for `d` to acc (n x k). */
static int add_layers(const sensing_regressor *r, DMatrixHandle d, int begin, int end,
                      size_t cells, double *acc, double *acc2, core_error *err)
{
    char config[160];
    snprintf(config, sizeof config,
             "{\"type\":0,\"training\":false,\"iteration_begin\":%d,\"iteration_end\":%d,"
             "\"strict_shape\":true}",
             begin, end);
    bst_ulong const *shape;
    bst_ulong dim;
    const float *out;
    if (XGBoosterPredictFromDMatrix(r->booster, d, config, &shape, &dim, &out))
        return xgb_fail(err, "prediction");
    for (size_t i = 0; i < cells; i++)
        acc[i] += (double)out[i];
    for (size_t i = 0; acc2 && i < cells; i++)
        acc2[i] += (double)out[i] * (double)out[i];
    return 0;
}

/* Boosting in one call; the forest one layer (tree) at a time: XGBoost walks
 * blocks of 64 rows through every tree of a call, and 100 deep forest trees
 * (~20 MB of nodes) do not stay in cache, while one tree does (bench_forest,
 * 10^5 rows: 132,632 rows/s against 53,750 in one call). The sum runs in
 * double, layer by layer, so it is the same for every thread count. */
int sensing_trees_predict(const sensing_regressor *r, const double *X, size_t n, double *Y,
                         double *S, core_error *err)
{
    size_t k = r->n_outputs, cells = n * k;
    int layers = 1;
    if (r->p.algorithm == SENSING_FOREST && XGBoosterBoostedRounds(r->booster, &layers))
        return xgb_fail(err, "rounds");
    DMatrixHandle d;
    if (xgb_threads(r->booster, &r->p, n * r->n_features, err) ||
        xgb_matrix(X, n, r->n_features, &d, err))
        return -1;
    /* One row without a spread (the stream): one call, 100x fewer predictor
     * calls; the trees are summed in float inside XGBoost (1e-7 relative). */
    int forest = layers > 1 && (S || n > 1);
    for (size_t i = 0; i < cells; i++) {
        Y[i] = 0.0;
        if (S)
            S[i] = forest ? 0.0 : NAN;
    }
    int rc = 0;
    if (!forest)
        rc = add_layers(r, d, 0, 0, cells, Y, NULL, err); /* 0, 0: every layer */
    else
        for (int t = 0; t < layers && !rc; t++)
            rc = add_layers(r, d, t, t + 1, cells, Y, S, err);
    XGDMatrixFree(d);
    if (rc)
        return -1;
    /* Each forest layer is one tree times 1/layers: the trees' spread is
     * layers sqrt(mean of squares - square of mean) of the layer outputs. */
    double L = (double)layers;
    for (size_t i = 0; S && forest && i < cells; i++)
        S[i] = r->y_scale[i % k] * L * sqrt(fmax(S[i] / L - (Y[i] / L) * (Y[i] / L), 0.0));
    for (size_t i = 0; i < cells; i++)
        Y[i] = r->y_mean[i % k] + r->y_scale[i % k] * Y[i];
    return 0;
}


int sensing_trees_save(const sensing_regressor *r, const char *path, core_error *err)
{
    /* The output standardisation travels inside the model file as attributes. */
    cJSON *attr = cJSON_CreateObject();
    cJSON_AddNumberToObject(attr, "n_features", (double)r->n_features);
    cJSON_AddItemToObject(attr, "y_mean", sensing_json_numbers(r->y_mean, r->n_outputs));
    cJSON_AddItemToObject(attr, "y_scale", sensing_json_numbers(r->y_scale, r->n_outputs));
    char *text = cJSON_PrintUnformatted(attr);
    cJSON_Delete(attr);
    int rc = XGBoosterSetAttr(r->booster, "smalab_scaling", text);
    free(text);
    if (rc)
        return xgb_fail(err, "attribute");
    bst_ulong len;
    const char *buf;
    if (XGBoosterSaveModelToBuffer(r->booster, "{\"format\":\"ubj\"}", &len, &buf))
        return xgb_fail(err, "save");
    core_atomic_file f;
    if (core_atomic_open(&f, path, "wb", err))
        return -1;
    /* A short write sets the stream's error flag: the commit removes the
     * temporary and says why (errno). */
    fwrite(buf, 1, (size_t)len, f.fp);
    return core_atomic_commit(&f, err);
}

static char *read_whole_file(const char *path, size_t *len, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open the regressor file", path);
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        n += fread(buf + n, 1, cap - n, fp);
        if (n < cap)
            break;
        char *bigger = realloc(buf, cap * 2);
        if (!bigger) {
            free(buf);
            buf = NULL;
            break;
        }
        buf = bigger;
        cap *= 2;
    }
    int bad = ferror(fp);
    fclose(fp);
    if (!buf || bad) {
        free(buf);
        core_error_set(err, CORE_EXIT_FAILURE, "%s: read failed", path);
        return NULL;
    }
    *len = n;
    return buf;
}

int sensing_trees_load(sensing_regressor *r, const char *path, core_error *err)
{
    size_t len;
    char *buf = read_whole_file(path, &len, err);
    if (!buf)
        return -1;
    int rc = XGBoosterCreate(NULL, 0, &r->booster) ||
             XGBoosterLoadModelFromBuffer(r->booster, buf, (bst_ulong)len);
    free(buf);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: not an XGBoost model: %s", path,
                              XGBGetLastError());
    const char *text;
    int success;
    if (XGBoosterGetAttr(r->booster, "smalab_scaling", &text, &success) || !success)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: XGBoost model without smalab's output scaling attribute", path);
    cJSON *attr = cJSON_Parse(text);
    const cJSON *y_mean = cJSON_GetObjectItemCaseSensitive(attr, "y_mean");
    r->n_outputs = cJSON_IsArray(y_mean) ? (size_t)cJSON_GetArraySize(y_mean) : 0;
    rc = !attr || sensing_json_size(attr, "n_features", &r->n_features, path, err) ||
         sensing_json_read_numbers(attr, "y_mean", r->n_outputs, &r->y_mean, path, err) ||
         sensing_json_read_numbers(attr, "y_scale", r->n_outputs, &r->y_scale, path, err);
    cJSON_Delete(attr);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: bad smalab_scaling attribute", path);
    return 0;
}

