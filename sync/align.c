/* Alignment outputs: the log averaged over frame exposures, sync.json, signals.csv. */
#include "sync.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct average_state {
    size_t n_sel, n_frames;
    const double *ws, *we;
    double *acc;
    size_t active;      /* first window not finished */
    int have_prev;
    double tp, *vp;     /* previous sample */
    double first_s, last_s;
    double gap_limit_s;          /* a step between samples longer than this is a gap */
    unsigned char *in_gap;       /* n_frames: 1 where the exposure touches a gap */
    size_t n_gaps;
    double gap_from_s, gap_to_s; /* the longest gap */
} average_state;

static void mark_gap(average_state *st, double t0, double t1)
{
    if (st->n_gaps++ == 0 || t1 - t0 > st->gap_to_s - st->gap_from_s)
        st->gap_from_s = t0, st->gap_to_s = t1;
    for (size_t k = st->active; k < st->n_frames && st->ws[k] < t1; k++)
        if (st->we[k] > t0)
            st->in_gap[k] = 1;
}

/* Adds the integral of the line through (t0, v0) and (t1, v1) over each
 * window overlapping [t0, t1]. */
static void add_segment(average_state *st, double t0, const double *v0, double t1,
                        const double *v1)
{
    if (t1 - t0 > st->gap_limit_s)
        mark_gap(st, t0, t1);
    for (size_t k = st->active; k < st->n_frames && st->ws[k] <= t1; k++) {
        double a = st->ws[k] > t0 ? st->ws[k] : t0;
        double b = st->we[k] < t1 ? st->we[k] : t1;
        if (b < a)
            continue;
        double tm = 0.5 * (a + b), u = (tm - t0) / (t1 - t0);
        double weight = (b - a) / (st->we[k] - st->ws[k]);
        for (size_t j = 0; j < st->n_sel; j++)
            st->acc[k * st->n_sel + j] += weight * (v0[j] + u * (v1[j] - v0[j]));
    }
    while (st->active < st->n_frames && st->we[st->active] <= t1)
        st->active++;
}

static int average_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    (void)err;
    average_state *st = user;
    for (size_t i = 0; i < c->n; i++) {
        const double *v = c->values + i * st->n_sel;
        if (!st->have_prev) {
            st->first_s = c->time_s[i];
            st->have_prev = 1;
        } else {
            add_segment(st, st->tp, st->vp, c->time_s[i], v);
        }
        st->tp = st->last_s = c->time_s[i];
        memcpy(st->vp, v, st->n_sel * sizeof *v);
        if (st->active == st->n_frames)
            return SYNC_STREAM_STOP;
    }
    return 0;
}

int sync_average_windows(const sync_log_info *info, const int *columns, size_t n_selected,
                         const double *win_start_s, const double *win_end_s, size_t n_frames,
                         double *out, size_t *covered, sync_log_gaps *gaps, core_error *err)
{
    for (size_t k = 0; k < n_frames; k++)
        if (!(win_end_s[k] > win_start_s[k]) || (k && win_start_s[k] < win_start_s[k - 1]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "exposure window of frame %zu is empty or out of order", k);
    memset(out, 0, n_frames * n_selected * sizeof *out);
    average_state st = {.n_sel = n_selected, .n_frames = n_frames, .ws = win_start_s,
                        .we = win_end_s, .acc = out, .last_s = INFINITY};
    st.gap_limit_s = SYNC_GAP_INTERVALS * info->interval_s;
    st.vp = malloc((n_selected ? n_selected : 1) * sizeof *st.vp);
    st.in_gap = calloc(n_frames ? n_frames : 1, 1);
    if (!st.vp || !st.in_gap) {
        free(st.vp);
        free(st.in_gap);
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    }
    double from = n_frames ? win_start_s[0] - 2 * info->interval_s : -INFINITY;
    int rc = sync_log_stream(info, columns, n_selected, from, average_chunk, &st, err);
    free(st.vp);
    if (rc) {
        free(st.in_gap);
        return -1;
    }
    size_t inside = 0, gapped = 0;
    for (size_t k = 0; k < n_frames; k++) {
        gapped += st.in_gap[k];
        int in = st.have_prev && win_start_s[k] >= st.first_s && win_end_s[k] <= st.last_s &&
                 !st.in_gap[k];
        inside += (size_t)in;
        for (size_t j = 0; j < n_selected; j++)
            if (!in)
                out[k * n_selected + j] = NAN;
    }
    free(st.in_gap);
    if (st.n_gaps)
        fprintf(stderr,
                "warning: %s: %zu gap(s) in the log longer than %d sample intervals (%.6g s); "
                "the longest is %.6g s (log time %.6g to %.6g s); the %zu frames whose "
                "exposure touches a gap are NaN in signals.csv, not interpolated\n",
                info->path, st.n_gaps, SYNC_GAP_INTERVALS, st.gap_limit_s,
                st.gap_to_s - st.gap_from_s, st.gap_from_s, st.gap_to_s, gapped);
    if (covered)
        *covered = inside;
    if (gaps)
        *gaps = (sync_log_gaps){.count = st.n_gaps, .limit_s = st.gap_limit_s,
                                .longest_s = st.n_gaps ? st.gap_to_s - st.gap_from_s : 0,
                                .longest_from_s = st.gap_from_s, .longest_to_s = st.gap_to_s,
                                .frames = gapped};
    return 0;
}

int sync_log_zero(const sync_log_info *info, int current, core_log_zero_mode mode,
                  double seconds, double *log_zero_s, sync_waveform_start *ws, double *first_s,
                  double *last_s, core_error *err)
{
    sync_current_scan scan;
    if (sync_current_scan_run(info, current, 1 << 18, &scan, err))
        return -1;
    int rc = 0;
    if (first_s)
        *first_s = scan.first_time_s;
    if (last_s)
        *last_s = scan.last_time_s;
    if (mode == CORE_LOG_ZERO_WAVEFORM) {
        rc = sync_find_waveform_start(info, current, &scan, ws, err);
        *log_zero_s = ws->start_s;
    } else {
        *log_zero_s = mode == CORE_LOG_ZERO_TRIGGER ? info->trigger_time_s : seconds;
    }
    /* A fitted start can extrapolate before the first sample (a log that
     * begins on the rise, a huge interval): no floor was seen, so no zero. */
    if (!rc && !(*log_zero_s >= scan.first_time_s && *log_zero_s <= scan.last_time_s))
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: log zero %.9g s%s is outside the log (%.9g to %.9g s)",
                            info->path, *log_zero_s,
                            mode == CORE_LOG_ZERO_WAVEFORM ? " (the waveform start fitted)" : "",
                            scan.first_time_s, scan.last_time_s);
    sync_current_scan_free(&scan);
    return rc;
}

int sync_signals_at_frames(const sync_log_info *info, const int *columns, size_t n_selected,
                           sync_frame_time_fn frame_time, void *user, double offset_s,
                           double window_s, size_t n_frames, double *out, size_t *covered,
                           sync_log_gaps *gaps, core_error *err)
{
    if (!(window_s > 0))
        return core_error_set(err, CORE_EXIT_FAILURE, "exposure window %.3g s: expected > 0",
                              window_s);
    double *ws = calloc((n_frames ? n_frames : 1) * 2, sizeof *ws);
    if (!ws)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (%zu frames)", n_frames);
    double *we = ws + (n_frames ? n_frames : 1);
    for (size_t k = 0; k < n_frames; k++) {
        double c = frame_time(user, (double)k) + offset_s;
        ws[k] = c - 0.5 * window_s;
        we[k] = c + 0.5 * window_s;
    }
    size_t inside = 0;
    int rc = sync_average_windows(info, columns, n_selected, ws, we, n_frames, out, &inside, gaps,
                                  err);
    if (!rc && inside < n_frames) {
        size_t first = n_frames, last = 0;
        for (size_t k = 0; k < n_frames; k++)
            if (!isnan(out[k * n_selected])) {
                first = first < k ? first : k;
                last = k;
            }
        if (first == n_frames)
            fprintf(stderr, "warning: %s: the log covers none of the %zu frames\n", info->path,
                    n_frames);
        else if (first > 0 || last + 1 < n_frames) /* else only gaps, said above */
            fprintf(stderr,
                    "warning: %s: the log covers frames %zu to %zu only (log time %.6g to "
                    "%.6g s) of %zu; signals are NaN outside\n",
                    info->path, first, last, ws[first], we[last], n_frames);
    }
    if (covered)
        *covered = inside;
    free(ws);
    return rc;
}

void sync_frame_times(sync_frame_time_fn frame_time, void *user, double led_on_frame, size_t n,
                      double *time_s)
{
    double t_on = frame_time(user, led_on_frame);
    for (size_t k = 0; k < n; k++)
        time_s[k] = frame_time(user, (double)k) - t_on;
}

static const char *format_name(sync_log_format f)
{
    return f == SYNC_LOG_DLOG         ? "dlog"
           : f == SYNC_LOG_N6705_CSV  ? "n6705_csv"
           : f == SYNC_LOG_14585A_CSV ? "14585a_csv"
                                      : "unknown";
}

int sync_write_json(const char *path, const sync_result *r, const sync_waveform_start *ws,
                    const sync_led_onset *led, const sync_log_info *log, core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    core_json_add_number(root, "led_on_frame", r->led_on_frame);
    core_json_add_number(root, "capture_fps", r->capture_fps);
    core_json_add_number(root, "log_zero_s", r->log_zero_s);
    core_json_add_number(root, "offset_s", r->offset_s);
    core_json_add_number(root, "confidence", r->confidence);
    cJSON_AddStringToObject(root, "log_zero_method", r->log_zero_method ? r->log_zero_method : "");
    core_json_add_number(root, "shutter_s", r->shutter_s);
    core_json_add_number(root, "log_first_s", r->log_first_s);
    core_json_add_number(root, "log_last_s", r->log_last_s);
    core_json_add_number(root, "frames", (double)r->frames);
    core_json_add_number(root, "frames_covered", (double)r->frames_covered);
    if (r->gaps.count) {
        cJSON *g = cJSON_AddObjectToObject(root, "log_gaps");
        core_json_add_number(g, "count", (double)r->gaps.count);
        core_json_add_number(g, "limit_s", r->gaps.limit_s);
        core_json_add_number(g, "longest_s", r->gaps.longest_s);
        core_json_add_number(g, "longest_from_s", r->gaps.longest_from_s);
        core_json_add_number(g, "longest_to_s", r->gaps.longest_to_s);
        core_json_add_number(g, "frames", (double)r->gaps.frames);
    }
    if (led) {
        cJSON *l = cJSON_AddObjectToObject(root, "led");
        cJSON *box = cJSON_AddArrayToObject(l, "box_px");
        for (int i = 0; i < 4; i++)
            cJSON_AddItemToArray(box, cJSON_CreateNumber(led->box[i]));
        core_json_add_number(l, "first_lit_frame", (double)led->first_lit_frame);
        core_json_add_number(l, "dark_level", led->dark_level);
        core_json_add_number(l, "lit_level", led->lit_level);
        core_json_add_number(l, "noise", led->noise);
        core_json_add_number(l, "exposure_frames", led->exposure_frames);
        core_json_add_number(l, "uncertainty_frames", led->uncertainty_frames);
    }
    if (ws) {
        cJSON *w = cJSON_AddObjectToObject(root, "waveform");
        core_json_add_number(w, "start_s", ws->start_s);
        core_json_add_number(w, "floor_A", ws->floor_A);
        core_json_add_number(w, "noise_A", ws->noise_A);
        core_json_add_number(w, "peak_A", ws->peak_A);
        cJSON_AddBoolToObject(w, "step", ws->is_step);
        core_json_add_number(w, "fit_samples", (double)ws->fit_samples);
    }
    if (log) {
        cJSON *g = cJSON_AddObjectToObject(root, "log");
        cJSON_AddStringToObject(g, "path", log->path);
        cJSON_AddStringToObject(g, "format", format_name(log->format));
        core_json_add_number(g, "interval_s", log->interval_s);
    }
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}

int sync_write_signals(const char *path, size_t n_frames, const double *time_s,
                       const double *values, const char *const *labels, size_t n_labels,
                       core_error *err)
{
    size_t nc = 3 + n_labels;
    const char **cols = malloc(nc * sizeof *cols);
    if (!cols)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    cols[0] = "frame";
    cols[1] = "time_s";
    cols[2] = "current_A";
    for (size_t j = 0; j < n_labels; j++)
        cols[3 + j] = labels[j];
    core_csv_writer w;
    int rc = core_csv_open(&w, path, cols, nc, err);
    free(cols);
    if (rc)
        return -1;
    for (size_t k = 0; k < n_frames && !rc; k++) {
        core_csv_integer(&w, (long long)k);
        core_csv_number(&w, time_s[k]);
        for (size_t j = 0; j <= n_labels; j++)
            core_csv_number(&w, values[k * (1 + n_labels) + j]);
        rc = core_csv_end_row(&w, err);
    }
    if (rc) {
        core_csv_abort(&w);
        return -1;
    }
    return core_csv_close(&w, err);
}
