/* The observer's parameters from training recordings, and its scores.
 *
 * Estimated from the training recordings only (no held-out data):
 *   - measurement variance: the mean square of the open-loop model's R_tot
 *     residual (after the bias) over every training frame, what the model's
 *     resistance misses as well as the noise; at least the white noise's
 *     variance, from the median absolute deviation of R_tot's second
 *     differences over frames: sigma = 1.4826 MAD / sqrt(6), var(d2) = 6 sigma^2;
 *   - bias: the median of R_tot - model R over the rest frames (from the first
 *     frame until the current leaves the first frame's by 2 mA) of the open-loop
 *     model (the leads and contacts the model does not have), then moved by
 *     -0.2 .. +0.05 Ohm jointly with q below (what the model's resistance law
 *     misses under deformation: an as-built offset, the wire's own path);
 *   - process noise: Q = dt diag(q, 1e-4 /s) per grid step for (T, c), q from
 *     0.1, 1, 10 °C^2/s: the (q, bias) of least tip error over the training
 *     recordings (the bias at q = 1 first, then q at that bias) (their normalised innovations are not a guide here: the
 *     resistance law's own error is not white);
 *   - the fabrication bend: model_unimorph_fit_rest_moment on the first
 *     tracked rest frame of each training recording, averaged;
 *   - what the rest shape still misses: the mean tracked - model tip, tip angle
 *     and marker positions over the training rest frames. */
#include "model_internal.h"
#include "observer_internal.h"

#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double REST_CURRENT_BAND_A = 2e-3;
static const double Q_GRID[] = {0.1, 1.0, 10.0};
/* the bias under deformation, about the rest's: Ohm */
static const double BIAS_GRID[] = {-0.2, -0.15, -0.1, -0.05, 0.0, 0.05};
static const double Q_SCALE = 1e-4; /* the convection scale's random walk, 1/s: 1 % in 1 s */
static const double RANGE_MARGIN = 0.05; /* as the regressors' out_of_range */

void sensing_observer_data_free(sensing_observer_data *d)
{
    free(d->time_s), free(d->current_A), free(d->r_ohm), free(d->tracked);
    free(d->tip), free(d->cfg);
    memset(d, 0, sizeof *d);
}

static int data_alloc(sensing_observer_data *d, size_t n, size_t nm)
{
    size_t m = n ? n : 1;
    d->n = n;
    d->n_markers = nm;
    d->time_s = malloc(m * sizeof *d->time_s);
    d->current_A = malloc(m * sizeof *d->current_A);
    d->r_ohm = malloc(m * sizeof *d->r_ohm);
    d->tracked = calloc(m, 1);
    d->tip = malloc(3 * m * sizeof *d->tip);
    d->cfg = malloc(2 * (nm ? nm : 1) * m * sizeof *d->cfg);
    return d->time_s && d->current_A && d->r_ohm && d->tracked && d->tip && d->cfg ? 0 : -1;
}

/* Copies the tracked targets of markers row i into frame k. */
static void take_targets(sensing_observer_data *d, size_t k, const sensing_targets *t, size_t i)
{
    size_t nm = d->n_markers;
    int ok = isfinite(d->r_ohm[k]) && (nm < 2 || isfinite(t->tip_angle_deg[i]));
    for (size_t j = 0; j < nm; j++) {
        d->cfg[k * 2 * nm + 2 * j] = t->x_mm[i * nm + j];
        d->cfg[k * 2 * nm + 2 * j + 1] = t->y_mm[i * nm + j];
        ok &= isfinite(t->x_mm[i * nm + j]) && isfinite(t->y_mm[i * nm + j]);
    }
    d->tip[3 * k] = t->tip_x_mm[i];
    d->tip[3 * k + 1] = t->tip_y_mm[i];
    d->tip[3 * k + 2] = nm >= 2 ? t->tip_angle_deg[i] : NAN;
    d->tracked[k] = (unsigned char)ok;
}

int sensing_observer_data_read(const sensing_recording_ref *rec, const char *total,
                               sensing_observer_data *d, core_error *err)
{
    memset(d, 0, sizeof *d);
    sensing_measured ms;
    if (sensing_measured_read(rec->out_dir, &ms, err))
        return -1;
    const sensing_table s = ms.signals;
    const sensing_targets t = ms.targets;
    const char *sig = ms.signals_path;
    long cf = sensing_table_column(&s, "frame"), ct = sensing_table_column(&s, "time_s");
    long ci = sensing_table_column(&s, "current_A"), cv = sensing_table_column(&s, total);
    int rc = 0;
    if (cf < 0 || ct < 0 || ci < 0 || cv < 0)
        rc = core_error_set(err, CORE_EXIT_USAGE, "%s: the observer needs the columns frame, "
                            "time_s, current_A and %s", sig, total);
    else if (data_alloc(d, s.n_rows, t.n_markers))
        rc = core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    for (size_t k = 0; !rc && k < s.n_rows; k++) {
        const double *row = s.values + k * s.n_cols;
        double I = row[ci];
        d->time_s[k] = row[ct];
        d->current_A[k] = I;
        d->r_ohm[k] = fabs(I) >= SENSING_MIN_CURRENT_A ? row[cv] / I : NAN;
        long i = t.n_frames ? (long)row[cf] - t.frame[0] : -1;
        if (i >= 0 && (size_t)i < t.n_frames)
            take_targets(d, k, &t, (size_t)i);
    }
    sensing_measured_free(&ms);
    if (rc)
        sensing_observer_data_free(d);
    return rc;
}

int sensing_observer_run(const core_actuator *a, double ambient_C,
                         const sensing_observer_params *op, const sensing_observer_data *d,
                         sensing_physics_out *outs, double *nis, size_t *n_nis, core_error *err)
{
    double s_m[64];
    size_t nm = a->n_markers < 64 ? a->n_markers : 64;
    for (size_t j = 0; j < nm; j++)
        s_m[j] = a->markers_mm[j] * 1e-3;
    sensing_physics_stream *ps = sensing_physics_stream_create(a, ambient_C, op, s_m, nm, err);
    if (!ps)
        return -1;
    for (size_t k = 0; k < d->n; k++)
        if (sensing_physics_stream_push(ps, d->time_s[k], d->current_A[k], d->r_ohm[k], &outs[k],
                                        err) < 0) {
            sensing_physics_stream_destroy(ps);
            return -1;
        } else if (nis) {
            *nis += outs[k].nis;
            *n_nis += (size_t)outs[k].n_updates;
        }
    sensing_physics_stream_destroy(ps);
    return 0;
}

/* The observer's tip (x, y), tip angle and markers from the model's markers
 * and the offsets: the tracked tip is the last marker and its angle the
 * direction of the last two (sensing_targets). */
static void observer_prediction(const sensing_observer_params *op, const sensing_physics_out *o,
                                double *tip, double *cfg)
{
    size_t nm = op->n_markers;
    if (nm == 0) {
        tip[0] = o->tip_x_mm + op->offset[0];
        tip[1] = o->tip_y_mm + op->offset[1];
        tip[2] = o->tip_angle_deg + op->offset[2];
        return;
    }
    tip[0] = o->x_mm[nm - 1] + op->offset[0];
    tip[1] = o->y_mm[nm - 1] + op->offset[1];
    tip[2] = nm >= 2 ? atan2(o->y_mm[nm - 1] - o->y_mm[nm - 2], o->x_mm[nm - 1] - o->x_mm[nm - 2]) *
                           180.0 / M_PI + op->offset[2]
                     : NAN;
    for (size_t j = 0; cfg && j < nm; j++) {
        cfg[2 * j] = o->x_mm[j] + op->offset[3 + 2 * j];
        cfg[2 * j + 1] = o->y_mm[j] + op->offset[4 + 2 * j];
    }
}

static int compare_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, size_t n)
{
    if (!n)
        return NAN;
    qsort(v, n, sizeof *v, compare_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static double noise_variance(const sensing_observer_data *data, size_t n, const unsigned char *use,
                             double *buf)
{
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t k = 1; use[i] && k + 1 < data[i].n; k++) {
            const double *r = data[i].r_ohm + k;
            double d2 = r[1] - 2.0 * r[0] + r[-1];
            if (isfinite(d2))
                buf[m++] = d2;
        }
    double med = median(buf, m);
    for (size_t k = 0; k < m; k++)
        buf[k] = fabs(buf[k] - med);
    double sigma = 1.4826 * median(buf, m) / sqrt(6.0);
    return fmax(sigma * sigma, 1e-10);
}

/* The rest frames of a recording: from the first until the current leaves
 * the first frame's. */
static size_t rest_frames(const sensing_observer_data *d)
{
    size_t rest = 0;
    while (rest < d->n && fabs(d->current_A[rest] - d->current_A[0]) <= REST_CURRENT_BAND_A)
        rest++;
    return rest;
}

int sensing_rest_moment(const core_actuator *a, double ambient_C, const sensing_observer_data *data,
                        size_t n, const unsigned char *use, double *moment, core_error *err)
{
    double sum = 0.0;
    size_t count = 0;
    *moment = 0.0;
    if (a->type != CORE_ACTUATOR_UNIMORPH)
        return 0; /* a series actuator bends both ways: it starts straight */
    for (size_t i = 0; i < n; i++) {
        const sensing_observer_data *d = &data[i];
        size_t rest = rest_frames(d), k = 0, nm = d->n_markers;
        while (k < rest && !d->tracked[k])
            k++;
        if (!use[i] || k >= rest || nm < 2)
            continue;
        double x[64], y[64];
        for (size_t j = 0; j < nm && j < 64; j++)
            x[j] = d->cfg[k * 2 * nm + 2 * j], y[j] = d->cfg[k * 2 * nm + 2 * j + 1];
        model_drive hold;
        memset(&hold, 0, sizeof hold);
        hold.kind = MODEL_DRIVE_STEP;
        hold.floor_A = hold.peak_A = d->current_A[k];
        model_unimorph_options opt;
        model_unimorph_options_default(&opt);
        opt.ambient_C = ambient_C;
        double m;
        if (model_unimorph_fit_rest_moment(a, x, y, &hold, d->time_s[k], MODEL_PREROLL_S, &opt, &m,
                                           err))
            return -1;
        sum += m;
        count++;
    }
    *moment = count ? sum / (double)count : 0.0;
    return 0;
}

/* The open-loop model's rest frames: the bias of R_tot (its median) and
 * the mean tracked - model offsets; the input range of every frame. */
static int rest_calibration(const core_actuator *a, double ambient_C, sensing_observer_params *op,
                            const sensing_observer_data *data, size_t n, const unsigned char *use,
                            sensing_physics_out *outs, double *buf, core_error *err)
{
    sensing_observer_params open = *op;
    open.enabled = 0;
    size_t nm = op->n_markers, dim = 3 + 2 * nm, m = 0, count = 0;
    double sum[3 + 2 * 64] = {0}, tip[3], cfg[128];
    memset(open.offset, 0, sizeof open.offset);
    op->current_min_A = op->r_min_ohm = INFINITY;
    op->current_max_A = op->r_max_ohm = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        const sensing_observer_data *d = &data[i];
        if (!use[i])
            continue;
        for (size_t k = 0; k < d->n; k++) {
            op->current_min_A = fmin(op->current_min_A, d->current_A[k]);
            op->current_max_A = fmax(op->current_max_A, d->current_A[k]);
            op->r_min_ohm = fmin(op->r_min_ohm, d->r_ohm[k]);
            op->r_max_ohm = fmax(op->r_max_ohm, d->r_ohm[k]);
        }
        sensing_observer_data head = *d;
        head.n = rest_frames(d);
        if (sensing_observer_run(a, ambient_C, &open, &head, outs, NULL, NULL, err))
            return -1;
        for (size_t k = 0; k < head.n; k++) {
            if (isfinite(d->r_ohm[k] - outs[k].resistance_ohm))
                buf[m++] = d->r_ohm[k] - outs[k].resistance_ohm;
            if (!d->tracked[k] || !isfinite(outs[k].tip_x_mm))
                continue;
            observer_prediction(&open, &outs[k], tip, cfg);
            for (int c = 0; c < 3; c++)
                sum[c] += d->tip[3 * k + c] - tip[c];
            for (size_t j = 0; j < 2 * nm; j++)
                sum[3 + j] += d->cfg[k * 2 * nm + j] - cfg[j];
            count++;
        }
    }
    op->bias_ohm = m ? median(buf, m) : 0.0;
    for (size_t j = 0; j < dim && count; j++)
        op->offset[j] = sum[j] / (double)count;
    if (nm < 2)
        op->offset[2] = 0.0;
    return 0;
}

/* The measurement variance: the open-loop model's R_tot residual over every
 * training frame (the white noise and what the model's resistance law
 * misses), at least the noise itself. */
static int model_error_variance(const core_actuator *a, double ambient_C,
                                sensing_observer_params *op, const sensing_observer_data *data,
                                size_t n, const unsigned char *use, sensing_physics_out *outs,
                                core_error *err)
{
    sensing_observer_params open = *op;
    open.enabled = 0;
    double se = 0.0;
    size_t count = 0;
    for (size_t i = 0; i < n; i++) {
        if (!use[i])
            continue;
        if (sensing_observer_run(a, ambient_C, &open, &data[i], outs, NULL, NULL, err))
            return -1;
        for (size_t k = 0; k < data[i].n; k++) {
            double r = data[i].r_ohm[k] - outs[k].resistance_ohm - op->bias_ohm;
            if (isfinite(r))
                se += r * r, count++;
        }
    }
    if (count)
        op->r_var_ohm2 = fmax(op->r_var_ohm2, se / (double)count);
    return 0;
}

/* The tip's mean squared error of `op` over the training frames. */
static int training_error(const core_actuator *a, double ambient_C, const sensing_observer_params *op,
                          const sensing_observer_data *data, size_t n, const unsigned char *use,
                          sensing_physics_out *outs, double *mse, core_error *err)
{
    double se = 0.0;
    size_t count = 0;
    for (size_t i = 0; i < n; i++) {
        const sensing_observer_data *d = &data[i];
        if (!use[i])
            continue;
        if (sensing_observer_run(a, ambient_C, op, d, outs, NULL, NULL, err))
            return -1;
        for (size_t k = 0; k < d->n; k++) {
            double tip[3];
            if (!d->tracked[k] || !isfinite(outs[k].tip_x_mm))
                continue;
            observer_prediction(op, &outs[k], tip, NULL);
            se += pow(tip[0] - d->tip[3 * k], 2) + pow(tip[1] - d->tip[3 * k + 1], 2);
            count++;
        }
    }
    *mse = count ? se / (double)count : INFINITY;
    return 0;
}

/* Keeps (q, bias) in op when their training tip error beats *best. */
static int try_params(const core_actuator *a, double ambient_C, sensing_observer_params *op,
                      double q, double bias, const sensing_observer_data *data, size_t n,
                      const unsigned char *use, sensing_physics_out *outs, double *best,
                      core_error *err)
{
    sensing_observer_params trial = *op;
    trial.q_T_C2_s = q;
    trial.bias_ohm = bias;
    double mse;
    if (training_error(a, ambient_C, &trial, data, n, use, outs, &mse, err))
        return -1;
    if (mse < *best) {
        *best = mse;
        op->q_T_C2_s = q;
        op->bias_ohm = bias;
        op->train_tip_rmse_mm = sqrt(mse);
    }
    return 0;
}

int sensing_observer_fit(const core_actuator *a, double ambient_C,
                         const sensing_observer_data *data, size_t n, const unsigned char *use,
                         int filter, sensing_observer_params *op, core_error *err)
{
    size_t most = 1;
    for (size_t i = 0; i < n; i++)
        most = data[i].n > most ? data[i].n : most;
    double *buf = malloc(n * most * sizeof *buf);
    sensing_physics_out *outs = malloc(most * sizeof *outs);
    int rc = -1;
    if (!buf || !outs) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        goto done;
    }
    memset(op, 0, sizeof *op);
    op->n_markers = a->n_markers <= 64 ? a->n_markers : 0;
    op->r_var_ohm2 = noise_variance(data, n, use, buf);
    if (sensing_rest_moment(a, ambient_C, data, n, use, &op->moment_fab_Nm, err) ||
        rest_calibration(a, ambient_C, op, data, n, use, outs, buf, err) ||
        model_error_variance(a, ambient_C, op, data, n, use, outs, err))
        goto done;
    op->enabled = filter;
    op->q_scale_s = Q_SCALE;
    /* coordinate search: the bias at q = 1, then q at that bias */
    double rest_bias = op->bias_ohm, best = INFINITY;
    op->q_T_C2_s = Q_GRID[1];
    for (size_t b = 0; filter && b < sizeof BIAS_GRID / sizeof BIAS_GRID[0]; b++)
        if (try_params(a, ambient_C, op, Q_GRID[1], rest_bias + BIAS_GRID[b], data, n, use, outs,
                       &best, err))
            goto done;
    double bias = op->bias_ohm;
    for (size_t g = 0; filter && g < sizeof Q_GRID / sizeof Q_GRID[0]; g++)
        if (g != 1 && try_params(a, ambient_C, op, Q_GRID[g], bias, data, n, use, outs, &best, err))
            goto done;
    rc = 0;
done:
    free(buf);
    free(outs);
    return rc;
}

int sensing_observer_score(const core_actuator *a, double ambient_C,
                           const sensing_observer_params *op, const sensing_observer_data *d,
                           sensing_score_sums *s, core_error *err)
{
    sensing_physics_out *outs = malloc((d->n ? d->n : 1) * sizeof *outs);
    if (!outs)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    if (sensing_observer_run(a, ambient_C, op, d, outs, NULL, NULL, err)) {
        free(outs);
        return -1;
    }
    size_t nm = d->n_markers;
    for (size_t k = 0; k < d->n; k++) {
        double tip[3], cfg[128];
        if (!d->tracked[k] || !isfinite(outs[k].tip_x_mm))
            continue;
        observer_prediction(op, &outs[k], tip, cfg);
        double dx = tip[0] - d->tip[3 * k], dy = tip[1] - d->tip[3 * k + 1];
        s->tip_se += dx * dx + dy * dy;
        s->tip_max = fmax(s->tip_max, hypot(dx, dy));
        s->angle_se += (tip[2] - d->tip[3 * k + 2]) * (tip[2] - d->tip[3 * k + 2]);
        double se = 0.0;
        for (size_t j = 0; j < 2 * nm && nm == op->n_markers; j++)
            se += (cfg[j] - d->cfg[k * 2 * nm + j]) * (cfg[j] - d->cfg[k * 2 * nm + j]);
        s->cfg_sum += nm ? sqrt(se / (double)nm) : NAN;
        s->n++;
    }
    free(outs);
    return 0;
}

static int outside(double v, double lo, double hi)
{
    double margin = RANGE_MARGIN * (hi - lo);
    return !(v >= lo - margin && v <= hi + margin);
}

void sensing_observer_fill_row(const sensing_observer_params *op, const sensing_physics_out *o,
                               double current_A, double r_ohm, double *row)
{
    double tip[3];
    observer_prediction(op, o, tip, NULL);
    row[2] = tip[0];
    row[3] = tip[1];
    row[4] = tip[2];
    row[5] = hypot(o->tip_sigma_mm, op->train_tip_rmse_mm);
    row[6] = !isfinite(row[2]) || outside(current_A, op->current_min_A, op->current_max_A) ||
             outside(r_ohm, op->r_min_ohm, op->r_max_ohm);
}
