/* The current of a power log decimated to block means in one streamed pass
 * (sync_current_scan_run), for locating the waveform start without holding
 * every sample. */
#include "sync.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SCAN_FIRST_POINTS 4096 /* room first allocated; doubles up to max_points */

typedef struct scan_state {
    sync_current_scan *scan;
    size_t n, cap;  /* block means held; at most cap of them */
    size_t alloc;   /* room in t, y: grows to cap, so a short log stays small */
    double *t, *y;
    double acc_t, acc_y;
    size_t acc_n;
} scan_state;

static int scan_grow(scan_state *st)
{
    size_t alloc = st->alloc ? 2 * st->alloc : SCAN_FIRST_POINTS;
    alloc = alloc < st->cap ? alloc : st->cap;
    double *t = realloc(st->t, alloc * sizeof *t);
    if (t)
        st->t = t;
    double *y = t ? realloc(st->y, alloc * sizeof *y) : NULL;
    if (y)
        st->y = y;
    if (!y)
        return -1;
    st->alloc = alloc;
    return 0;
}

static int scan_push(scan_state *st)
{
    if (st->n == st->alloc && scan_grow(st))
        return -1;
    st->t[st->n] = st->acc_t / (double)st->acc_n;
    st->y[st->n] = st->acc_y / (double)st->acc_n;
    st->n++;
    st->acc_t = st->acc_y = 0;
    st->acc_n = 0;
    if (st->n < st->cap)
        return 0;
    /* Full: merge pairs, the block doubles (constant memory for any length). */
    for (size_t i = 0; i < st->n / 2; i++) {
        st->t[i] = 0.5 * (st->t[2 * i] + st->t[2 * i + 1]);
        st->y[i] = 0.5 * (st->y[2 * i] + st->y[2 * i + 1]);
    }
    st->n /= 2;
    st->scan->block *= 2;
    return 0;
}

static int scan_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    scan_state *st = user;
    sync_current_scan *scan = st->scan;
    if (scan->n_samples == 0)
        scan->first_time_s = c->time_s[0];
    scan->n_samples += (long long)c->n;
    scan->last_time_s = c->time_s[c->n - 1];
    for (size_t i = 0; i < c->n; i++) {
        st->acc_t += c->time_s[i];
        st->acc_y += c->values[i];
        if (++st->acc_n == scan->block && scan_push(st))
            return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    }
    return 0;
}

int sync_current_scan_run(const sync_log_info *info, int current, size_t max_points,
                          sync_current_scan *scan, core_error *err)
{
    memset(scan, 0, sizeof *scan);
    scan->block = 1;
    scan_state st = {.scan = scan, .cap = max_points < 64 ? 64 : max_points};
    st.cap += st.cap & 1;
    int rc = sync_log_stream(info, &current, 1, -INFINITY, scan_chunk, &st, err);
    if (!rc && st.acc_n && scan_push(&st))
        rc = core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    if (!rc) {
        scan->decimated = core_series_create(st.n);
        if (!scan->decimated)
            rc = core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        else if (st.n) {
            memcpy(scan->decimated->time_s, st.t, st.n * sizeof *st.t);
            memcpy(scan->decimated->value, st.y, st.n * sizeof *st.y);
        }
    }
    free(st.t);
    free(st.y);
    return rc;
}

void sync_current_scan_free(sync_current_scan *scan)
{
    core_series_destroy(scan->decimated);
    scan->decimated = NULL;
}
