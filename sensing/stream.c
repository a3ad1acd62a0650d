/* The streaming predictor: one log sample in, one prediction out, with the
 * features of sensing_features_compute computed incrementally (the same
 * definitions: lags interpolated on the sample times, the first sample's
 * value held before it, the leaky energy and the R extrema since the last
 * current change as recurrences). Only the last second of samples is kept. */
#include "model_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const double KEEP_S = 1.0; /* the longest look-back (the 1 s lag) */

struct sensing_stream {
    const sensing_model *m;
    long c_time, c_cur, *c_v; /* input columns of time, current and the model's voltages */
    size_t n_v, total;        /* voltages; index of V_tot among them */
    /* history: the samples of the last KEEP_S (and one before) */
    double *t, *I, *R;
    size_t n, cap;
    double t0, I0, R0, P_prev; /* the first sample (held before it), the last power */
    size_t k;                  /* samples seen */
    double energy, r_max, r_min, t_change;
    int last_trend;
    double *x; /* one feature row */
    size_t n_base;                 /* features before the physics ones */
    sensing_physics_stream *ps;    /* hybrid: the model's features, sample by sample */
    sensing_observer_stream *os;   /* the observer */
};

static int column_of(const char *const *names, size_t n, const char *name)
{
    for (size_t i = 0; i < n; i++)
        if (!strcmp(names[i], name))
            return (int)i;
    return -1;
}

/* The hybrid model's physics, open loop, as sensing_features_add_physics runs it. */
static sensing_physics_stream *physics_stream(const sensing_model *m, core_error *err)
{
    sensing_observer_params open;
    memset(&open, 0, sizeof open);
    open.moment_fab_Nm = m->moment_fab_Nm;
    return sensing_physics_stream_create(&m->actuator, m->ambient_C, &open, NULL, 0, err);
}

sensing_stream *sensing_stream_create(const sensing_model *m, const char *const *columns,
                                      size_t n_columns, core_error *err)
{
    sensing_stream *s = calloc(1, sizeof *s);
    if (!s || !(s->c_v = calloc(m->n_voltages + 1, sizeof *s->c_v)) ||
        !(s->x = calloc(m->n_features + 3 * m->n_voltages + 2 * SENSING_N_LAGS + 5 +
                            SENSING_N_PHYSICS, sizeof *s->x))) {
        sensing_stream_destroy(s);
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    s->m = m;
    s->n_v = m->n_voltages;
    s->n_base = 3 * s->n_v + 2 * SENSING_N_LAGS + 5;
    size_t want = s->n_base + (m->physics && m->algorithm != SENSING_OBSERVER ? SENSING_N_PHYSICS : 0);
    if (m->algorithm != SENSING_OBSERVER && m->n_features != want) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: the model has %zu features, the stream "
                       "computes %zu", m->n_features, want);
        sensing_stream_destroy(s);
        return NULL;
    }
    if (m->algorithm == SENSING_OBSERVER ? !(s->os = sensing_observer_stream_create(m, err))
        : m->physics && !(s->ps = physics_stream(m, err))) {
        sensing_stream_destroy(s);
        return NULL;
    }
    s->c_time = column_of(columns, n_columns, "time_s");
    s->c_cur = column_of(columns, n_columns, "current_A");
    char missing[512] = "";
    size_t used = 0;
    if (s->c_time < 0)
        used += (size_t)snprintf(missing + used, sizeof missing - used, "time_s ");
    if (s->c_cur < 0)
        used += (size_t)snprintf(missing + used, sizeof missing - used, "current_A ");
    for (size_t i = 0; i < s->n_v; i++) {
        s->c_v[i] = column_of(columns, n_columns, m->voltages[i]);
        if (s->c_v[i] < 0 && used < sizeof missing)
            used += (size_t)snprintf(missing + used, sizeof missing - used, "%s ", m->voltages[i]);
        if (!strcmp(m->voltages[i], m->total))
            s->total = i;
    }
    if (used) {
        missing[used - 1] = '\0';
        core_error_set(err, CORE_EXIT_USAGE,
                       "stdin: the header lacks column(s) %s that the sensing model's features "
                       "need", missing);
        sensing_stream_destroy(s);
        return NULL;
    }
    return s;
}

void sensing_stream_destroy(sensing_stream *s)
{
    if (!s)
        return;
    free(s->c_v), free(s->t), free(s->I), free(s->R), free(s->x);
    sensing_physics_stream_destroy(s->ps);
    sensing_observer_stream_destroy(s->os);
    free(s);
}

/* y at time `t` from the history, as interp_at in features.c: the first
 * sample's value before it, linear between samples. */
static double history_at(const sensing_stream *s, const double *y, double y0, double t)
{
    if (t <= s->t0)
        return y0;
    size_t i = s->n - 1;
    while (i > 0 && s->t[i] >= t)
        i--;
    if (i + 1 >= s->n)
        return y[s->n - 1];
    double a = (t - s->t[i]) / (s->t[i + 1] - s->t[i]);
    return y[i] + a * (y[i + 1] - y[i]);
}

static int history_push(sensing_stream *s, double t, double I, double R)
{
    /* Keep one sample at or before t - KEEP_S for the interpolation. */
    size_t drop = 0;
    while (drop + 1 < s->n && s->t[drop + 1] <= t - KEEP_S)
        drop++;
    if (drop) {
        s->n -= drop;
        memmove(s->t, s->t + drop, s->n * sizeof *s->t);
        memmove(s->I, s->I + drop, s->n * sizeof *s->I);
        memmove(s->R, s->R + drop, s->n * sizeof *s->R);
    }
    if (s->n == s->cap) {
        size_t cap = s->cap ? 2 * s->cap : 256;
        double *a = realloc(s->t, cap * sizeof *a);
        if (a)
            s->t = a;
        double *b = realloc(s->I, cap * sizeof *b);
        if (b)
            s->I = b;
        double *c = realloc(s->R, cap * sizeof *c);
        if (c)
            s->R = c;
        if (!a || !b || !c)
            return -1;
        s->cap = cap;
    }
    s->t[s->n] = t, s->I[s->n] = I, s->R[s->n] = R;
    s->n++;
    return 0;
}

/* The energy, R extrema and time since the last current change (the
 * recurrences of history_features in features.c). */
static void history_step(sensing_stream *s, double t, double I, double R, double P, double *x)
{
    if (s->k > 0) {
        double dt = t - s->t[s->n - 2];
        double p = isfinite(P) ? 0.5 * (P + s->P_prev) : 0.0;
        s->energy = s->energy * exp(-dt / SENSING_ENERGY_TAU_S) + (isfinite(p) ? p : 0.0) * dt;
    }
    double dI = I - history_at(s, s->I, s->I0, t - SENSING_TREND_WINDOW_S);
    int trend = dI > SENSING_TREND_DEADBAND_A ? 1 : dI < -SENSING_TREND_DEADBAND_A ? -1 : 0;
    if (s->k == 0 || (trend != 0 && trend != s->last_trend)) {
        s->r_max = s->r_min = R;
        s->t_change = t;
    }
    if (trend != 0)
        s->last_trend = trend;
    if (isfinite(R)) {
        s->r_max = isfinite(s->r_max) ? fmax(s->r_max, R) : R;
        s->r_min = isfinite(s->r_min) ? fmin(s->r_min, R) : R;
    }
    x[0] = s->energy;
    x[1] = R - s->r_max;
    x[2] = R - s->r_min;
    x[3] = t - s->t_change;
}

int sensing_stream_push(sensing_stream *s, const double *values, double *row, core_error *err)
{
    const sensing_model *m = s->m;
    double t = values[s->c_time], I = values[s->c_cur], vt = values[s->c_v[s->total]];
    if (!isfinite(t) || (s->k > 0 && !(t > s->t[s->n - 1])))
        return core_error_set(err, CORE_EXIT_FAILURE, "time_s %.10g does not increase", t);
    double R = fabs(I) >= SENSING_MIN_CURRENT_A ? vt / I : NAN, P = I * vt;
    if (s->k == 0)
        s->t0 = t, s->I0 = I, s->R0 = R;
    if (history_push(s, t, I, R))
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    double *x = s->x;
    size_t j = 0;
    x[j++] = I;
    for (size_t i = 0; i < s->n_v; i++)
        x[j++] = values[s->c_v[i]];
    for (size_t i = 0; i < s->n_v; i++)
        x[j++] = fabs(I) >= SENSING_MIN_CURRENT_A ? values[s->c_v[i]] / I : NAN;
    for (size_t i = 0; i < s->n_v; i++)
        if (i != s->total)
            x[j++] = vt != 0.0 ? values[s->c_v[i]] / vt : NAN;
    for (int l = 0; l < SENSING_N_LAGS; l++)
        x[j++] = history_at(s, s->R, s->R0, t - SENSING_LAGS_S[l]);
    for (int l = 0; l < SENSING_N_LAGS; l++)
        x[j++] = history_at(s, s->I, s->I0, t - SENSING_LAGS_S[l]);
    x[j] = (R - history_at(s, s->R, s->R0, t - SENSING_DERIVATIVE_WINDOW_S)) / SENSING_DERIVATIVE_WINDOW_S;
    j++;
    history_step(s, t, I, R, P, x + j);
    s->P_prev = P;
    s->k++;
    row[0] = (double)(s->k - 1);
    row[1] = t;
    row[2] = row[3] = row[4] = row[5] = NAN;
    row[6] = 1.0;
    if (s->os) /* the observer: its rows as sensing_model_predict's */
        return sensing_observer_stream_push(s->os, t, I, vt, row, err);
    if (s->ps) { /* every sample drives the model, as the batch's frames do */
        sensing_physics_out o;
        if (sensing_physics_stream_push(s->ps, t, I, NAN, &o, err) < 0)
            return -1;
        sensing_physics_row(&o, x[1 + s->n_v + s->total], x + s->n_base);
    }
    int ok = 1;
    for (size_t i = 0; i < m->n_features; i++)
        ok &= isfinite(x[i]) != 0;
    if (!ok)
        return 0; /* a NaN sample: a NaN prediction, flagged */
    double y[64], sp[64];
    size_t k = sensing_model_n_outputs(m);
    if (k > 64)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: %zu outputs", k);
    /* No ensemble spread here: the forest's would cost a predictor call per
     * tree (~1 ms a sample); tip_sigma_mm is then the held-out floor. */
    if (sensing_regressor_predict(m->regressor, x + m->reg_first, 1, y, err))
        return -1;
    for (size_t o = 0; o < k; o++)
        sp[o] = NAN;
    sensing_model_fill_row(m, x, y, sp, row);
    return 0;
}
