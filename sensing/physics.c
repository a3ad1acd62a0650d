/* Physics-informed features: the hybrid SMA + dynamic Cosserat model of the
 * actuator (model/) driven by the measured current of each frame. */
#include "model_internal.h"

#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const SENSING_PHYSICS_NAMES[SENSING_N_PHYSICS] = {
    "model:tip_x_mm",     "model:tip_y_mm",   "model:tip_angle_deg",
    "model:temperature_C", "model:stress_MPa", "model:martensite_fraction",
    "model:R_ohm",         "R_tot/model:R",
};

/* The frames with a time and a current drive the model. */
static size_t driven_frames(const sensing_features *f, size_t *which)
{
    size_t n = 0;
    for (size_t k = 0; k < f->n_frames; k++)
        if (isfinite(f->time_s[k]) && isfinite(f->X[k * f->n_features]) &&
            (n == 0 || f->time_s[k] > f->time_s[which[n - 1]]))
            which[n++] = k;
    return n;
}

static long feature_index(const sensing_features *f, const char *name)
{
    for (size_t i = 0; i < f->n_features; i++)
        if (!strcmp(f->names[i], name))
            return (long)i;
    return -1;
}

/* Appends the model's columns to a row-major feature matrix. */
static int widen(sensing_features *f, core_error *err)
{
    size_t p = f->n_features, q = p + SENSING_N_PHYSICS, n = f->n_frames;
    double *X = malloc((n ? n : 1) * q * sizeof *X);
    char(*names)[64] = realloc(f->names, q * sizeof *names);
    if (!X || !names) {
        free(X);
        if (names)
            f->names = names;
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    }
    f->names = names;
    for (size_t k = 0; k < n; k++) {
        memcpy(X + k * q, f->X + k * p, p * sizeof *X);
        for (size_t j = p; j < q; j++)
            X[k * q + j] = NAN;
    }
    free(f->X);
    f->X = X;
    for (size_t j = 0; j < SENSING_N_PHYSICS; j++)
        snprintf(f->names[p + j], 64, "%s", SENSING_PHYSICS_NAMES[j]);
    f->n_features = q;
    return 0;
}

int sensing_features_add_physics(sensing_features *f, const core_actuator *a, double ambient_C,
                                 const char *source, core_error *err)
{
    if (a->type == CORE_ACTUATOR_LINEAR)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: physics features need a beam actuator (unimorph or series); "
                              "this one is linear", source);
    char total[80];
    snprintf(total, sizeof total, "R:%s", f->total_column);
    long c_r = feature_index(f, total);
    size_t p = f->n_features, *which = malloc((f->n_frames ? f->n_frames : 1) * sizeof *which);
    if (!which)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    size_t n = driven_frames(f, which);
    core_series *current = n >= 2 ? core_series_create(n) : NULL;
    model_unimorph_result *r = NULL;
    int rc = -1;
    if (n < 2) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: %zu frame(s) with a time and a current: "
                       "nothing to drive the model with", source, n);
        goto done;
    }
    if (!current || widen(f, err))
        goto done;
    for (size_t i = 0; i < n; i++) {
        current->time_s[i] = f->time_s[which[i]];
        current->value[i] = f->X[which[i] * f->n_features];
    }
    model_drive drive;
    model_drive_from_series(&drive, current);
    model_unimorph_options opt;
    model_unimorph_options_default(&opt);
    opt.ambient_C = ambient_C;
    /* No fabrication bend: the rest shape is left to the learned residual,
     * so that training and a camera-less prediction treat it alike. */
    opt.moment_fab_Nm = 0.0;
    opt.t0_s = current->time_s[0] - MODEL_PREROLL_S;
    if (model_unimorph_simulate(a, &drive, current->time_s, n, &opt, &r, err)) {
        core_error_prefix(err, "%s: physics features: ", source);
        goto done;
    }
    for (size_t i = 0; i < n; i++) {
        double *x = f->X + which[i] * f->n_features + p;
        x[0] = r->tip_x_mm[i];
        x[1] = r->tip_y_mm[i];
        x[2] = r->tip_angle_rad[i] * 180.0 / M_PI;
        x[3] = r->sma->temperature_C[i];
        x[4] = r->sma->stress_Pa[i] * 1e-6;
        x[5] = r->sma->xi[i];
        x[6] = r->resistance_ohm[i];
        x[7] = c_r >= 0 ? f->X[which[i] * f->n_features + (size_t)c_r] / r->resistance_ohm[i] : NAN;
    }
    for (size_t k = 0; k < f->n_frames; k++) {
        int ok = f->valid[k];
        for (size_t j = p; ok && j < f->n_features; j++)
            ok = isfinite(f->X[k * f->n_features + j]);
        f->valid[k] = (unsigned char)ok;
    }
    rc = 0;
done:
    model_unimorph_result_destroy(r);
    core_series_destroy(current);
    free(which);
    return rc;
}
