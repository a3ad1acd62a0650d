/* Physics-informed features: the hybrid SMA + dynamic Cosserat model of the
 * actuator (model/) driven by the measured current of each frame. */
#include "model_internal.h"
#include "observer_internal.h"

#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char *const SENSING_PHYSICS_NAMES[SENSING_N_PHYSICS] = {
    "model:tip_x_mm",     "model:tip_y_mm",   "model:tip_angle_deg",
    "model:temperature_C", "model:stress_MPa", "model:martensite_fraction",
    "model:R_ohm",         "R_tot/model:R",
};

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

int sensing_physics_drive(const core_actuator *a, double ambient_C, double moment_fab_Nm,
                          size_t n, const double *time_s, const double *current_A,
                          const double *r_measured_ohm, double *out, size_t stride,
                          core_error *err)
{
    sensing_observer_params open;
    memset(&open, 0, sizeof open);
    open.moment_fab_Nm = moment_fab_Nm;
    sensing_physics_stream *ps = sensing_physics_stream_create(a, ambient_C, &open, NULL, 0, err);
    if (!ps)
        return -1;
    size_t driven = 0;
    for (size_t k = 0; k < n; k++) {
        sensing_physics_out o;
        int rc = sensing_physics_stream_push(ps, time_s[k], current_A[k], NAN, &o, err);
        if (rc < 0) {
            sensing_physics_stream_destroy(ps);
            return -1;
        }
        driven += rc == 0;
        sensing_physics_row(&o, r_measured_ohm[k], out + k * stride);
    }
    sensing_physics_stream_destroy(ps);
    return (int)driven;
}

int sensing_features_add_physics(sensing_features *f, const core_actuator *a, double ambient_C,
                                 double moment_fab_Nm, const char *source, core_error *err)
{
    if (a->type == CORE_ACTUATOR_LINEAR)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: physics features need a beam actuator (unimorph or series); "
                              "this one is linear", source);
    char total[80];
    snprintf(total, sizeof total, "R:%s", f->total_column);
    long c_r = feature_index(f, total);
    size_t p = f->n_features, n = f->n_frames;
    double *I = malloc((n ? n : 1) * sizeof *I), *R = malloc((n ? n : 1) * sizeof *R);
    int rc = !I || !R ? core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory")
                      : widen(f, err);
    for (size_t k = 0; !rc && k < n; k++) {
        I[k] = f->X[k * f->n_features];
        R[k] = c_r >= 0 ? f->X[k * f->n_features + (size_t)c_r] : NAN;
    }
    int driven = rc ? -1
                    : sensing_physics_drive(a, ambient_C, moment_fab_Nm, n, f->time_s, I, R,
                                            f->X + p, f->n_features, err);
    free(I), free(R);
    if (driven < 0) {
        core_error_prefix(err, "%s: physics features: ", source);
        return -1;
    }
    if (driven < 2)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: fewer than 2 frames with a time and "
                              "a current: nothing to drive the model with", source);
    for (size_t k = 0; k < n; k++) {
        const double *x = f->X + k * f->n_features;
        int ok = f->valid[k];
        for (size_t j = p; ok && j < f->n_features; j++)
            ok = isfinite(x[j]);
        f->valid[k] = (unsigned char)ok;
    }
    return 0;
}

void sensing_physics_row(const sensing_physics_out *o, double r_measured_ohm, double *x)
{
    x[0] = o->tip_x_mm;
    x[1] = o->tip_y_mm;
    x[2] = o->tip_angle_deg;
    x[3] = o->temperature_C;
    x[4] = o->stress_MPa;
    x[5] = o->xi;
    x[6] = o->resistance_ohm;
    x[7] = r_measured_ohm / o->resistance_ohm;
}
