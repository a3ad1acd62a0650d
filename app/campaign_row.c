/* campaign_row.c — one recording's row of campaign.csv, read back from its
 * outputs (so a campaign can be rebuilt from output folders alone). */
#include "app.h"
#include "campaign.h"
#include "core.h"

#include <cJSON.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- the waveform kind ------------------------------------------------- */

/* Share of the active window (current above half its swing) spent within
 * 1 % of the swing below the peak (the plateau), and of the rise and fall
 * (10 %-90 % of the swing) against the plateau: a step has a plateau and
 * edges of a few samples (< 5 % of the plateau), a trapezoid a plateau
 * (>= 40 % of the window) and ramps, one sine cycle no plateau (a raised
 * cosine spends 13 % of its upper half within 1 % of its peak). */
const char *app_campaign_waveform(size_t n, const double *current_A)
{
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++)
        if (isfinite(current_A[i]))
            lo = fmin(lo, current_A[i]), hi = fmax(hi, current_A[i]);
    if (!(hi - lo >= 5e-3))
        return "none";
    double swing = hi - lo;
    size_t window = 0, top = 0, edge = 0;
    for (size_t i = 0; i < n; i++) {
        double f = (current_A[i] - lo) / swing;
        if (!isfinite(f))
            continue;
        window += f >= 0.5;
        top += f >= 0.99;
        edge += f > 0.1 && f < 0.9;
    }
    double plateau = (double)top / (double)(window ? window : 1);
    if (plateau < 0.4)
        return plateau < 0.25 ? "sine" : "other";
    return (double)edge < 0.05 * (double)top ? "step" : "trapezoid";
}

/* ---- reading the outputs ----------------------------------------------- */

/* A CSV read column by name: the header gives the indices. */
typedef struct table_scan {
    const char *want[4];
    int col[4];
    size_t n_want;
    int (*row)(struct table_scan *t, const double *v);
    /* what the scans accumulate */
    size_t n_markers, marker_count;
    double last[4], prev[4];
    double lo, hi, max_angle;
    double *values;
    size_t n_values, cap;
    size_t frames, tracked_frames;
    int frame_ok;
    long frame;
} table_scan;

static int scan_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                    core_error *err)
{
    (void)err;
    table_scan *t = user;
    if (line == 1) {
        for (size_t k = 0; k < t->n_want; k++) {
            t->col[k] = -1;
            for (size_t i = 0; i < n_fields; i++)
                if (!strcmp(fields[i], t->want[k]))
                    t->col[k] = (int)i;
            if (t->col[k] < 0)
                return 1; /* not the file we expected: the row stays NaN */
        }
        return 0;
    }
    double v[4];
    for (size_t k = 0; k < t->n_want; k++) {
        size_t c = (size_t)t->col[k];
        if (c >= n_fields || core_parse_double(fields[c], &v[k]))
            v[k] = NAN;
    }
    return t->row(t, v);
}

static int scan(const char *dir, const char *name, table_scan *t)
{
    char path[4400];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    core_error err;
    core_error_clear(&err);
    return core_csv_read(path, scan_row, t, &err);
}

/* signals.csv: time_s, current_A -> the current series. */
static int collect_current(table_scan *t, const double *v)
{
    if (t->n_values == t->cap) {
        size_t cap = t->cap ? 2 * t->cap : 1024;
        double *p = realloc(t->values, cap * sizeof *p);
        if (!p)
            return 1;
        t->values = p, t->cap = cap;
    }
    t->values[t->n_values++] = v[0];
    return 0;
}

/* Chord angle of the last two markers, deg. */
static double chord_angle_deg(const double *a, const double *b)
{
    return atan2(b[1] - a[1], b[0] - a[0]) * 180.0 / M_PI;
}

/* Ends frame `t->frame` of a beam table: its tip chord angle and, for
 * markers.csv, whether every marker was found. */
static void end_frame(table_scan *t)
{
    if (t->frame < 0)
        return;
    t->frames++;
    t->tracked_frames += t->frame_ok && t->marker_count == t->n_markers;
    double a = chord_angle_deg(t->prev, t->last);
    if (isfinite(a))
        t->max_angle = isfinite(t->max_angle) ? fmax(t->max_angle, a) : a;
}

/* markers.csv / model.csv: frame, marker, x_mm, y_mm, one row per frame per
 * marker, frames in order. */
static int collect_beam_xy(table_scan *t, const double *v)
{
    const double *w = v;
    if (!isfinite(w[0]) || !isfinite(w[1]))
        return 0;
    long frame = (long)w[0];
    if (frame != t->frame) {
        end_frame(t);
        t->frame = frame;
        t->marker_count = 0;
        t->frame_ok = 1;
        t->prev[0] = t->prev[1] = t->last[0] = t->last[1] = NAN;
    }
    size_t j = (size_t)w[1];
    t->marker_count++;
    if (!isfinite(w[2]) || !isfinite(w[3]))
        t->frame_ok = 0;
    if (t->n_markers >= 2 && j == t->n_markers - 2)
        t->prev[0] = w[2], t->prev[1] = w[3];
    if (t->n_markers >= 2 && j == t->n_markers - 1)
        t->last[0] = w[2], t->last[1] = w[3];
    /* the span of a linear actuator's end markers (marker 0 is kept in prev when
     * n_markers == 2, the chord of markers 0 and 1) */
    if (t->n_markers == 2 && j == 1) {
        double span = hypot(t->last[0] - t->prev[0], t->last[1] - t->prev[1]);
        if (isfinite(span))
            t->lo = fmin(t->lo, span), t->hi = fmax(t->hi, span);
    }
    return 0;
}

/* model.csv of a linear actuator: strain. */
static int collect_range(table_scan *t, const double *v)
{
    if (isfinite(v[0]))
        t->lo = fmin(t->lo, v[0]), t->hi = fmax(t->hi, v[0]);
    return 0;
}

static void scan_init(table_scan *t, size_t n_markers)
{
    memset(t, 0, sizeof *t);
    t->n_markers = n_markers;
    t->frame = -1;
    t->lo = INFINITY;
    t->hi = -INFINITY;
    t->max_angle = NAN;
}

/* ---- the row ------------------------------------------------------------- */

/* Copies `src` into `dst` (capacity `cap`), cut to fit. */
static void copy_text(char *dst, size_t cap, const char *src)
{
    size_t n = src ? strlen(src) : 0;
    n = n < cap ? n : cap - 1;
    memcpy(dst, src ? src : "", n);
    dst[n] = 0;
}

static void set_text(app_campaign_row *r, int c, const char *text)
{
    copy_text(r->cell[c], sizeof r->cell[c], text);
}

static void set_number(app_campaign_row *r, int c, double v)
{
    char buf[64];
    set_text(r, c, core_format_number(buf, v));
}

static double json_number(const cJSON *j, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static void fill_scores(const char *dir, app_campaign_row *r)
{
    char path[4400];
    core_error err;
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/scores.json", dir);
    cJSON *j = core_json_read(path, &err);
    set_number(r, CAMPAIGN_CONFIG_RMSE_MM, json_number(j, "config_rmse_mm_mean"));
    set_number(r, CAMPAIGN_EE_RMSE_MM, json_number(j, "end_effector_rmse_mm"));
    set_number(r, CAMPAIGN_STRAIN_RMSE, json_number(j, "strain_rmse"));
    cJSON_Delete(j);
    snprintf(path, sizeof path, "%s/sync.json", dir);
    j = core_json_read(path, &err);
    set_number(r, CAMPAIGN_SYNC_CONFIDENCE, json_number(j, "confidence"));
    cJSON_Delete(j);
}

static void fill_current(const char *dir, app_campaign_row *r)
{
    table_scan t;
    scan_init(&t, 0);
    t.want[0] = "current_A";
    t.n_want = 1;
    t.row = collect_current;
    scan(dir, "signals.csv", &t);
    double peak = NAN;
    for (size_t i = 0; i < t.n_values; i++)
        if (isfinite(t.values[i]))
            peak = isfinite(peak) ? fmax(peak, t.values[i]) : t.values[i];
    set_number(r, CAMPAIGN_PEAK_CURRENT_MA, peak * 1e3);
    set_text(r, CAMPAIGN_WAVEFORM, t.n_values ? app_campaign_waveform(t.n_values, t.values) : "");
    free(t.values);
}

/* Tracked share, max tip angle or stroke, tracked and model. */
static void fill_response(const char *dir, const core_actuator *a, app_campaign_row *r)
{
    int linear = a->type == CORE_ACTUATOR_LINEAR;
    table_scan t;
    scan_init(&t, a->n_markers);
    t.want[0] = "frame", t.want[1] = "marker", t.want[2] = "x_mm", t.want[3] = "y_mm";
    t.n_want = 4;
    t.row = collect_beam_xy;
    scan(dir, "markers.csv", &t);
    end_frame(&t);
    set_number(r, CAMPAIGN_TRACKED_SHARE,
               t.frames ? (double)t.tracked_frames / (double)t.frames : NAN);
    double stroke = t.hi >= t.lo ? t.hi - t.lo : NAN;
    set_number(r, CAMPAIGN_STROKE_TRACKED_MM, linear ? stroke : NAN);
    set_number(r, CAMPAIGN_ANGLE_TRACKED_DEG, linear ? NAN : t.max_angle);
    scan_init(&t, a->n_markers);
    if (linear) {
        t.want[0] = "strain";
        t.n_want = 1;
        t.row = collect_range;
    } else {
        t.want[0] = "frame", t.want[1] = "marker", t.want[2] = "x_mm", t.want[3] = "y_mm";
        t.n_want = 4;
        t.row = collect_beam_xy;
    }
    scan(dir, "model.csv", &t);
    end_frame(&t);
    double model_stroke = t.hi >= t.lo ? (t.hi - t.lo) * a->wire_length_m * 1e3 : NAN;
    set_number(r, CAMPAIGN_STROKE_MODEL_MM, linear ? model_stroke : NAN);
    set_number(r, CAMPAIGN_ANGLE_MODEL_DEG, linear ? NAN : t.max_angle);
}

static void fill_actuator(const core_actuator *a, app_campaign_row *r)
{
    static const char *const types[] = {"linear", "unimorph", "series"};
    int linear = a->type == CORE_ACTUATOR_LINEAR;
    set_text(r, CAMPAIGN_ACTUATOR, (unsigned)a->type < 3 ? types[a->type] : "?");
    set_number(r, CAMPAIGN_LENGTH_MM, (linear ? a->wire_length_m : a->length_m) * 1e3);
    set_number(r, CAMPAIGN_WIDTH_MM, linear || a->n_profile ? NAN : a->width_m * 1e3);
    set_number(r, CAMPAIGN_THICKNESS_MM, linear || a->n_profile ? NAN : a->thickness_m * 1e3);
    set_number(r, CAMPAIGN_OFFSET_MM,
               linear || a->has_holder_height || a->n_segments ? NAN : a->offset_m * 1e3);
    set_number(r, CAMPAIGN_DIAMETER_MM, a->sma.diameter_m * 1e3);
}

/* The folder as a key that does not depend on how it was written. */
static void folder_key(const char *recording, char *out, size_t cap)
{
    char real[PATH_MAX];
    copy_text(out, cap, realpath(recording, real) ? real : recording);
}

/* The report link relative to OUT when the recording's folder is inside it. */
static void report_link(const char *out_dir, const char *campaign_dir, app_campaign_row *r)
{
    char path[4400];
    snprintf(path, sizeof path, "%s/report.md", out_dir);
    FILE *fp = fopen(path, "r");
    if (!fp)
        return set_text(r, CAMPAIGN_REPORT, "");
    fclose(fp);
    size_t n = strlen(campaign_dir);
    const char *rel = !strncmp(out_dir, campaign_dir, n) && out_dir[n] == '/' ? out_dir + n + 1
                                                                             : out_dir;
    snprintf(path, sizeof path, "%.4000s/report.md", rel);
    set_text(r, CAMPAIGN_REPORT, path);
}

void app_campaign_row_fill(const app_campaign_entry *e, const char *campaign_dir,
                           app_campaign_row *row)
{
    for (int c = 0; c < CAMPAIGN_COLUMNS; c++)
        set_text(row, c, "");
    folder_key(e->recording, row->cell[CAMPAIGN_FOLDER], sizeof row->cell[CAMPAIGN_FOLDER]);
    set_text(row, CAMPAIGN_STATUS, e->status == 0                  ? "done"
                                   : e->status == CORE_EXIT_USAGE ? "bad_manifest"
                                                                   : "failed");
    set_text(row, CAMPAIGN_ERROR, e->error);
    for (int c = CAMPAIGN_LENGTH_MM; c < CAMPAIGN_REPORT; c++)
        if (c != CAMPAIGN_WAVEFORM)
            set_number(row, c, NAN);
    core_recording rec;
    core_error err;
    core_error_clear(&err);
    if (core_recording_load(&rec, e->recording, &err)) {
        const char *slash = strrchr(row->cell[CAMPAIGN_FOLDER], '/');
        set_text(row, CAMPAIGN_NAME, slash ? slash + 1 : row->cell[CAMPAIGN_FOLDER]);
        if (!e->error[0])
            set_text(row, CAMPAIGN_ERROR, err.message);
        return;
    }
    set_text(row, CAMPAIGN_NAME, rec.name);
    fill_actuator(&rec.actuator, row);
    fill_scores(e->out_dir, row);
    fill_current(e->out_dir, row);
    fill_response(e->out_dir, &rec.actuator, row);
    report_link(e->out_dir, campaign_dir, row);
    core_recording_free(&rec);
}
