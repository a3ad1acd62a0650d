/* The log zero: the waveform start as the knee of a least-squares hinge
 * (hinge.c). */
#include "sync.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median and robust sigma (1.4826 MAD) of v[0..n). */
static int robust_level(const double *v, size_t n, double *median, double *sigma)
{
    double *s = malloc(n * sizeof *s);
    if (!s)
        return -1;
    memcpy(s, v, n * sizeof *s);
    qsort(s, n, sizeof *s, cmp_double);
    *median = s[n / 2];
    for (size_t i = 0; i < n; i++)
        s[i] = fabs(s[i] - *median);
    qsort(s, n, sizeof *s, cmp_double);
    *sigma = 1.4826 * s[n / 2];
    free(s);
    return 0;
}

typedef struct window_state {
    double t_end_s;
    size_t n, cap, extra;
    double *t, *y;
} window_state;

static int window_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    window_state *w = user;
    for (size_t i = 0; i < c->n; i++) {
        if (c->time_s[i] > w->t_end_s && w->extra-- == 0)
            return SYNC_STREAM_STOP;
        if (w->n == w->cap)
            return core_error_set(err, CORE_EXIT_FAILURE, "waveform window over %zu samples",
                                  w->cap);
        w->t[w->n] = c->time_s[i];
        w->y[w->n++] = c->values[i];
    }
    return 0;
}

/* A rise within two samples (a step): placed from the one sample that
 * straddles it, taken as the logger's average over its interval centred on
 * its time; with none, at the boundary of the last dark and first lit
 * sample's intervals (their midpoint). NaN when the rise is slower. */
static double step_start(const window_state *w, size_t j1, double floor_A, double h)
{
    size_t k = j1; /* first sample off the floor */
    while (k > 0 && w->y[k - 1] > floor_A + 0.05 * h)
        k--;
    size_t full = j1; /* first sample at the lit level */
    while (full < w->n && w->y[full] < floor_A + 0.95 * h)
        full++;
    if (k == 0 || full >= w->n || full - k > 1)
        return NAN;
    if (full == k)
        return 0.5 * (w->t[k - 1] + w->t[k]);
    double lit = 0;
    size_t m = 0;
    for (size_t i = full; i < w->n && m < 5; i++, m++)
        lit += w->y[i];
    lit /= (double)m;
    double f = (w->y[k] - floor_A) / (lit - floor_A);
    double dt = w->t[k] - w->t[k - 1];
    return w->t[k] + dt * (0.5 - f);
}

int sync_find_waveform_start(const sync_log_info *info, int current, const sync_current_scan *scan,
                             sync_waveform_start *ws, core_error *err)
{
    memset(ws, 0, sizeof *ws);
    const core_series *d = scan->decimated;
    if (!d || d->n < 8)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: too few samples to find the waveform start", info->path);
    double peak = -INFINITY;
    for (size_t i = 0; i < d->n; i++)
        peak = d->value[i] > peak ? d->value[i] : peak;
    /* The floor: the lowest decile's level over the part before the peak. */
    double low = INFINITY;
    for (size_t i = 0; i < d->n; i++)
        low = d->value[i] < low ? d->value[i] : low;
    double half = low + 0.5 * (peak - low);
    size_t i_mid = 0;
    /* first crossing of the half level that holds for 5 points (no spike) */
    for (size_t i = 0; i + 5 < d->n && !i_mid; i++) {
        if (d->value[i] <= half)
            continue;
        size_t k = 1;
        while (k < 5 && d->value[i + k] > low + 0.25 * (peak - low))
            k++;
        if (k == 5)
            i_mid = i;
    }
    if (i_mid < 4)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: the current has no sustained rise after a floor (it must "
                              "sit at its floor before the waveform starts)",
                              info->path);
    /* The floor: first from the leading quarter before the rise, then from
     * everything before where the rise leaves it. */
    double floor_A, noise, h = 0;
    size_t i_low = i_mid, n_floor = (i_mid + 3) / 4;
    for (int pass = 0; pass < 2; pass++) {
        if (robust_level(d->value, n_floor, &floor_A, &noise))
            return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        h = peak - floor_A;
        i_low = i_mid;
        while (i_low > 0 && d->value[i_low] > floor_A + 3 * noise + 0.02 * h)
            i_low--;
        if (i_low < 8)
            break;
        n_floor = i_low - 2;
    }
    if (!(h > 10 * noise) || !(h > 1e-4))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: the current never rises clearly above its floor (%.4g A, "
                              "noise %.2g A, peak %.4g A)",
                              info->path, floor_A, noise, peak);
    size_t i_r = i_low;
    while (i_r < i_mid && d->value[i_r] < floor_A + 0.3 * h)
        i_r++;
    double dt = info->interval_s;
    double block_s = (double)scan->block * dt;
    size_t i_90 = i_r; /* the sine's rise is fitted further, to 90 % */
    while (i_90 + 1 < d->n && d->value[i_90] < floor_A + 0.9 * h)
        i_90++;
    double t_low = d->time_s[i_low], t_r = d->time_s[i_r] + block_s;
    double left = fmax(t_r - t_low, fmax(64 * dt, 3 * block_s));
    double t_l = t_low - left, t_90 = d->time_s[i_90] + block_s;
    double max_samples = 2e6;
    if ((t_90 - t_l) / dt > max_samples)
        t_90 = t_l + max_samples * dt;
    if (t_90 < t_r)
        t_r = t_90;
    window_state w = {.t_end_s = t_90, .extra = 8};
    w.cap = (size_t)((t_90 - t_l) / dt) + 64;
    w.t = malloc(w.cap * sizeof *w.t);
    w.y = malloc(w.cap * sizeof *w.y);
    int rc = (!w.t || !w.y) ? core_error_set(err, CORE_EXIT_FAILURE, "out of memory") : 0;
    if (!rc)
        rc = sync_log_stream(info, &current, 1, t_l, window_chunk, &w, err);
    /* the window ends at the first full-rate sample over 30 % of the rise */
    size_t j1 = 0;
    while (!rc && j1 < w.n && w.y[j1] < floor_A + 0.3 * h)
        j1++;
    if (!rc && (j1 < 4 || j1 >= w.n))
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: the rise near %.6g s could not be resolved", info->path, t_low);
    if (!rc) {
        ws->start_s = step_start(&w, j1, floor_A, h);
        ws->is_step = !isnan(ws->start_s);
        if (!ws->is_step) {
            /* a ramp (trapezoid) starts on a line, a (1 - cos) sine
             * smoothly: fit both, keep the closer */
            sync_hinge line = {0}, smooth = {0};
            rc = sync_hinge_fit(w.t, w.y, j1 + 1, SYNC_HINGE_LINE, &line, err) ||
                 sync_hinge_fit(w.t, w.y, j1 + 1, SYNC_HINGE_COSINE, &smooth, err);
            size_t j90 = j1;
            while (j90 + 1 < w.n && w.y[j90] < floor_A + 0.9 * h)
                j90++;
            /* the (1 - cos) shape holds over the whole rise: use it all */
            if (!rc && smooth.rms < line.rms && j90 > j1)
                rc = sync_hinge_fit(w.t, w.y, j90 + 1, SYNC_HINGE_COSINE, &smooth, err);
            const sync_hinge *best = smooth.rms < line.rms ? &smooth : &line;
            ws->start_s = best->knee_s;
            ws->shape = best->shape;
        }
        ws->fit_samples = j1 + 1;
    }
    free(w.t);
    free(w.y);
    if (rc) {
        if (err && !strstr(err->message, info->path))
            core_error_prefix(err, "%s: the waveform start near %.6g s: ", info->path, t_low);
        return -1;
    }
    ws->floor_A = floor_A;
    ws->noise_A = noise * sqrt((double)scan->block);
    ws->peak_A = peak;
    return 0;
}
