/* The sensing model's life cycle: destroy, save to and load from a model folder
 * (sensing_model.json + the regressor file). */
#include "model_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <xgboost/c_api.h>

#ifndef SMALAB_VERSION
#define SMALAB_VERSION "unknown"
#endif

sensing_algorithm sensing_model_algorithm(const sensing_model *m) { return m->algorithm; }

const core_actuator *sensing_model_actuator(const sensing_model *m)
{
    return m->physics ? &m->actuator : NULL;
}

void sensing_model_destroy(sensing_model *m)
{
    if (!m)
        return;
    sensing_regressor_destroy(m->regressor);
    free(m->features), free(m->voltages), free(m->cfg_mean), free(m->components);
    free(m->recording_names), free(m->recording_groups), free(m->recording_frames);
    free(m->rows), free(m->feature_min), free(m->feature_max);
    if (m->physics)
        core_actuator_free(&m->actuator);
    free(m);
}

int sensing_model_find_physics(sensing_model *m, core_error *err)
{
    for (int c = 0; c < 3; c++) {
        m->phys_col[c] = -1;
        for (size_t i = 0; i < m->n_features; i++)
            if (!strcmp(m->features[i], SENSING_PHYSICS_NAMES[c]))
                m->phys_col[c] = (long)i;
        if (m->phys_col[c] < 0)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "sensing: a hybrid model needs the feature %s",
                                  SENSING_PHYSICS_NAMES[c]);
    }
    return 0;
}

const double *sensing_model_regressor_inputs(const sensing_model *m, const double *X, size_t n,
                                             double *R)
{
    if (!m->reg_first)
        return X;
    size_t p = m->n_features, q = p - m->reg_first;
    for (size_t i = 0; i < n; i++)
        memcpy(R + i * q, X + i * p + m->reg_first, q * sizeof *R);
    return R;
}

void sensing_model_restore_tip(const sensing_model *m, const double *x, double *y)
{
    if (!m->physics)
        return;
    y[0] += x[m->phys_col[0]];
    y[1] += x[m->phys_col[1]];
    if (m->has_angle)
        y[2] += x[m->phys_col[2]];
    if (m->n_calib)
        sensing_calibration_apply(m, x, y);
}

size_t sensing_model_n_outputs(const sensing_model *m)
{
    return 2 + (size_t)m->has_angle + m->n_pc;
}
/* ----------------------------------------------------------- save/load */

const char *sensing_regressor_file(sensing_algorithm a)
{
    return a == SENSING_OBSERVER ? ""
           : a == SENSING_BOOSTING || a == SENSING_FOREST ? "regressor.ubj"
                                                           : "regressor.json";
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
    core_json_add_number(o, "tip_max_mm", r->scores.tip_max_mm);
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
    cJSON_AddStringToObject(root, "regressor_file", sensing_regressor_file(m->algorithm));
    cJSON_AddStringToObject(root, "selected_by",
                            m->options.select_max
                                ? "lowest largest frame tip error over the held-out waveforms"
                            : m->options.select_pooled
                                ? "lowest tip RMSE pooled over the held-out waveforms"
                                : "lowest worst-case tip RMSE over the held-out waveforms, "
                                  "algorithms without outlier frames (max <= 4 x RMSE) first");
    if (m->physics) {
        cJSON *ph = cJSON_AddObjectToObject(root, "physics");
        cJSON_AddStringToObject(ph, "actuator_file", "actuator.yaml");
        cJSON_AddNumberToObject(ph, "ambient_C", m->ambient_C);
        cJSON_AddItemToObject(ph, "moment_fab_Nm", sensing_json_numbers(&m->moment_fab_Nm, 1));
        if (m->reg_first)
            cJSON_AddStringToObject(ph, "regressor_inputs_from", m->features[m->reg_first]);
        cJSON_AddStringToObject(ph, "targets",
                                "tip residual: tracked - (model + linear calibration)");
        if (m->n_calib) {
            cJSON *cal = cJSON_AddObjectToObject(ph, "calibration");
            cJSON *names = cJSON_AddArrayToObject(cal, "features");
            for (size_t c = 0; c < m->n_calib; c++)
                cJSON_AddItemToArray(names, cJSON_CreateString(sensing_calibration_feature(c)));
            cJSON_AddItemToObject(cal, "mean", sensing_json_numbers(m->calib_mean, m->n_calib));
            cJSON_AddItemToObject(cal, "scale", sensing_json_numbers(m->calib_scale, m->n_calib));
            cJSON_AddItemToObject(cal, "coef_tip_x_y_angle",
                                  sensing_json_numbers(m->calib_coef, 3 * (1 + m->n_calib)));
        }
    }
    if (m->algorithm == SENSING_OBSERVER)
        sensing_observer_to_json(&m->observer, root);
    cJSON_AddNumberToObject(root, "seed", m->options.seed);
    cJSON_AddNumberToObject(root, "train_rate_hz", m->options.train_rate_hz);
    cJSON_AddItemToObject(root, "voltage_columns", string_array(m->voltages, m->n_voltages));
    cJSON_AddStringToObject(root, "total_voltage", m->total);
    cJSON_AddItemToObject(root, "features", string_array(m->features, m->n_features));
    cJSON_AddItemToObject(root, "feature_min", sensing_json_numbers(m->feature_min, m->n_features));
    cJSON_AddItemToObject(root, "feature_max", sensing_json_numbers(m->feature_max, m->n_features));
    cJSON_AddNumberToObject(root, "heldout_tip_rmse_mm", m->heldout_tip_rmse_mm);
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

/* The hybrid model's actuator file, copied as it is into the model folder. */
static int copy_actuator(const sensing_model *m, const char *dir, core_error *err)
{
    const char *src = m->options.actuator_file;
    if (!src || !src[0])
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "sensing: a hybrid model needs its actuator file to be saved");
    FILE *in = fopen(src, "rb");
    if (!in)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot read the actuator file", src);
    char path[4200];
    snprintf(path, sizeof path, "%s/actuator.yaml", dir);
    core_atomic_file out;
    if (core_atomic_open(&out, path, "wb", err)) {
        fclose(in);
        return -1;
    }
    char buf[8192];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        fwrite(buf, 1, n, out.fp);
    int bad = ferror(in);
    fclose(in);
    if (bad) {
        core_atomic_abort(&out);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: read error", src);
    }
    return core_atomic_commit(&out, err);
}

int sensing_model_save(const sensing_model *m, const char *dir, core_error *err)
{
    if (core_mkdir_p(dir, err))
        return -1;
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, sensing_regressor_file(m->algorithm));
    if (m->algorithm != SENSING_OBSERVER && sensing_regressor_save(m->regressor, path, err))
        return -1;
    if (m->physics && copy_actuator(m, dir, err))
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
                              "%s: needs algorithm (ols|ridge|knn|boosting|forest|observer), "
                              "total_voltage and targets", path);
    m->algorithm = (sensing_algorithm)a;
    snprintf(m->total, sizeof m->total, "%s", total->valuestring);
    if (load_names(root, "features", &m->features, &m->n_features, path, err) ||
        load_names(root, "voltage_columns", &m->voltages, &m->n_voltages, path, err))
        return -1;
    m->feature_min = malloc((m->n_features + 1) * sizeof *m->feature_min);
    m->feature_max = malloc((m->n_features + 1) * sizeof *m->feature_max);
    const cJSON *sigma = cJSON_GetObjectItemCaseSensitive(root, "heldout_tip_rmse_mm");
    if (!m->feature_min || !m->feature_max || !cJSON_IsNumber(sigma))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: needs heldout_tip_rmse_mm", path);
    m->heldout_tip_rmse_mm = sigma->valuedouble;
    if (load_array(root, "feature_min", m->n_features, m->feature_min, path, err) ||
        load_array(root, "feature_max", m->n_features, m->feature_max, path, err))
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

/* A hybrid model's actuator (MODEL/actuator.yaml) and ambient temperature. */
static int physics_from_json(sensing_model *m, const cJSON *root, const char *dir,
                             const char *path, core_error *err)
{
    const cJSON *ph = cJSON_GetObjectItemCaseSensitive(root, "physics");
    if (!ph)
        return 0;
    const cJSON *amb = cJSON_GetObjectItemCaseSensitive(ph, "ambient_C");
    if (!cJSON_IsNumber(amb))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: physics needs ambient_C", path);
    m->ambient_C = amb->valuedouble;
    /* The fabrication moment (absent in models of earlier versions: 0). */
    m->moment_fab_Nm = 0.0;
    if (cJSON_GetObjectItemCaseSensitive(ph, "moment_fab_Nm")) {
        double *v = NULL;
        if (sensing_json_read_numbers(ph, "moment_fab_Nm", 1, &v, path, err))
            return -1;
        m->moment_fab_Nm = v[0];
        free(v);
    }
    /* The regressor's first input (absent: every feature). */
    const cJSON *from = cJSON_GetObjectItemCaseSensitive(ph, "regressor_inputs_from");
    m->reg_first = 0;
    if (from) {
        m->reg_first = m->n_features;
        for (size_t i = 0; cJSON_IsString(from) && i < m->n_features; i++)
            if (!strcmp(m->features[i], from->valuestring))
                m->reg_first = i;
        if (m->reg_first == m->n_features)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: physics.regressor_inputs_from "
                                  "must name one of the features", path);
    }
    char act[4200];
    snprintf(act, sizeof act, "%s/actuator.yaml", dir);
    if (core_actuator_load(&m->actuator, act, err))
        return -1;
    m->physics = 1;
    if (sensing_model_find_physics(m, err))
        return -1;
    /* The calibration (absent in models of earlier versions: none). */
    const cJSON *cal = cJSON_GetObjectItemCaseSensitive(ph, "calibration");
    if (!cal)
        return 0;
    const cJSON *names = cJSON_GetObjectItemCaseSensitive(cal, "features");
    if (sensing_calibration_columns(m, err))
        return -1;
    if (!cJSON_IsArray(names) || (size_t)cJSON_GetArraySize(names) != m->n_calib)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: physics.calibration.features must name %zu features", path,
                              m->n_calib);
    size_t c = 0;
    for (const cJSON *e = names->child; e; e = e->next, c++)
        if (!cJSON_IsString(e) || strcmp(e->valuestring, sensing_calibration_feature(c)))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: physics.calibration.features[%zu] must be %s", path, c,
                                  sensing_calibration_feature(c));
    if (load_array(cal, "mean", m->n_calib, m->calib_mean, path, err) ||
        load_array(cal, "scale", m->n_calib, m->calib_scale, path, err) ||
        load_array(cal, "coef_tip_x_y_angle", 3 * (1 + m->n_calib), m->calib_coef, path, err))
        return -1;
    for (c = 0; c < m->n_calib; c++)
        if (!(m->calib_scale[c] > 0.0) || !isfinite(m->calib_scale[c]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: physics.calibration.scale[%zu] must be positive", path, c);
    return 0;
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
    if (!rc)
        rc = physics_from_json(m, root, dir, json_path, err);
    if (!rc && m->algorithm == SENSING_OBSERVER)
        rc = !m->physics ? core_error_set(err, CORE_EXIT_FAILURE, "%s: an observer model needs "
                                          "'physics' (its actuator)", json_path)
                         : sensing_observer_from_json(&m->observer, root, json_path, err);
    cJSON_Delete(root);
    if (!rc && m->algorithm != SENSING_OBSERVER) {
        char reg_path[8400];
        snprintf(reg_path, sizeof reg_path, "%s/%s", dir, sensing_regressor_file(m->algorithm));
        m->regressor = sensing_regressor_load(reg_path, m->algorithm, err);
        if (!m->regressor)
            rc = -1;
        else if (sensing_regressor_n_features(m->regressor) != m->n_features - m->reg_first ||
                 sensing_regressor_n_outputs(m->regressor) != sensing_model_n_outputs(m))
            rc = core_error_set(err, CORE_EXIT_FAILURE,
                                "%s: regressor has %zu features / %zu outputs, the model JSON "
                                "%zu / %zu", reg_path, sensing_regressor_n_features(m->regressor),
                                sensing_regressor_n_outputs(m->regressor), m->n_features - m->reg_first,
                                sensing_model_n_outputs(m));
    }
    if (rc) {
        sensing_model_destroy(m);
        return NULL;
    }
    return m;
}
