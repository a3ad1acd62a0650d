/* data.c — a recording as the fit reads it: its manifest's actuator and
 * room, and the track and sync outputs (markers.csv, signals.csv;
 * interfaces.md §3), streamed row by row. */
#include "fit.h"

#include <cjson/cJSON.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct reader {
    fit_recording *r;
    const char *path;
    long col[8];          /* column index of each wanted name, -1: absent */
    size_t cap_frames;
    int markers;          /* 1: markers.csv, 0: signals.csv */
} reader;

static const char *const MARKER_COLS[] = {"frame", "marker", "x_mm", "y_mm", "quality"};
static const char *const SIGNAL_COLS[] = {"frame", "time_s", "current_A"};

static int grow(fit_recording *r, size_t *cap, size_t frames, size_t nm)
{
    if (frames <= *cap)
        return 0;
    size_t c = *cap ? *cap : 256;
    while (c < frames)
        c *= 2;
    double **arrays[] = {&r->x_mm, &r->y_mm, &r->quality_px};
    for (int a = 0; a < 3; a++) {
        double *p = realloc(*arrays[a], c * nm * sizeof *p);
        if (!p)
            return -1;
        for (size_t i = *cap * nm; i < c * nm; i++)
            p[i] = NAN;
        *arrays[a] = p;
    }
    double **per_frame[] = {&r->time_s, &r->current_A};
    for (int a = 0; a < 2; a++) {
        double *p = realloc(*per_frame[a], c * sizeof *p);
        if (!p)
            return -1;
        for (size_t i = *cap; i < c; i++)
            p[i] = NAN;
        *per_frame[a] = p;
    }
    *cap = c;
    return 0;
}

static double field(const reader *rd, size_t n, const char *const *f, int c)
{
    double v = NAN;
    if (rd->col[c] < 0 || (size_t)rd->col[c] >= n || core_parse_double(f[rd->col[c]], &v))
        return NAN;
    return v;
}

static int on_row(void *user, size_t line, size_t n, const char *const *f, core_error *err)
{
    reader *rd = user;
    const char *const *want = rd->markers ? MARKER_COLS : SIGNAL_COLS;
    size_t n_want = rd->markers ? 5 : 3;
    if (line == 1) {
        for (size_t c = 0; c < n_want; c++) {
            rd->col[c] = -1;
            for (size_t i = 0; i < n; i++)
                if (!strcmp(f[i], want[c]))
                    rd->col[c] = (long)i;
            if (rd->col[c] < 0)
                return core_error_set(err, CORE_EXIT_FAILURE, "%s:1: expected a column '%s'",
                                      rd->path, want[c]);
        }
        return 0;
    }
    double frame = field(rd, n, f, 0);
    double marker = rd->markers ? field(rd, n, f, 1) : 0;
    fit_recording *r = rd->r;
    if (!(frame >= 0 && frame < 1e8 && frame == floor(frame)) ||
        !(marker >= 0 && marker < (double)r->n_markers && marker == floor(marker)))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: expected a frame index and a "
                              "marker 0..%zu", rd->path, line, r->n_markers - 1);
    size_t k = (size_t)frame, j = (size_t)marker;
    if (grow(r, &rd->cap_frames, k + 1, r->n_markers))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", rd->path);
    if (k + 1 > r->n_frames)
        r->n_frames = k + 1;
    if (rd->markers) {
        r->x_mm[k * r->n_markers + j] = field(rd, n, f, 2);
        r->y_mm[k * r->n_markers + j] = field(rd, n, f, 3);
        r->quality_px[k * r->n_markers + j] = field(rd, n, f, 4);
    } else {
        r->time_s[k] = field(rd, n, f, 1);
        r->current_A[k] = field(rd, n, f, 2);
    }
    return 0;
}

/* How well the AprilTag's corners are located, and so the scale and the
 * axis angle (corner error over the tag's edge): the error grows fast as
 * the tag shrinks. Measured on the rendered samples: 0.02-0.04 px of corner
 * error (scale 0.04-0.08 % off) with a 50 px tag, 0.17 px (0.58 %) with a
 * 29 px tag; 0.05 px (50 px / edge)^2 covers the first and nearly the
 * second. */
#define TAG_CORNER_SIGMA_PX 0.05
#define TAG_REFERENCE_EDGE_PX 50.0

static double calibration_sigma(const char *out_dir)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/calibration.json", out_dir);
    core_error err;
    core_error_clear(&err);
    cJSON *c = core_json_read(path, &err);
    const cJSON *mpp = cJSON_GetObjectItemCaseSensitive(c, "mm_per_px");
    const cJSON *size = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(c, "tag"),
                                                         "size_mm");
    double sigma = 1e-3;
    if (cJSON_IsNumber(mpp) && cJSON_IsNumber(size) && mpp->valuedouble > 0 && size->valuedouble > 0)
    {
        double edge_px = size->valuedouble / mpp->valuedouble;
        double r = fmax(1.0, TAG_REFERENCE_EDGE_PX / edge_px);
        sigma = TAG_CORNER_SIGMA_PX * r * r / edge_px;
    }
    cJSON_Delete(c);
    return sigma;
}

int fit_recording_load(fit_recording *r, const core_recording *rec, const char *out_dir,
                       core_error *err)
{
    memset(r, 0, sizeof *r);
    snprintf(r->name, sizeof r->name, "%s", rec->name);
    r->ambient_C = rec->ambient_C;
    if (core_actuator_copy(&r->actuator, &rec->actuator))
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    r->n_markers = rec->actuator.n_markers;
    if (r->n_markers == 0)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: the actuator has no markers",
                              rec->actuator.source_path);
    char path[4200];
    reader rd = {r, path, {0}, 0, 1};
    snprintf(path, sizeof path, "%s/markers.csv", out_dir);
    if (core_csv_read(path, on_row, &rd, err))
        return -1;
    snprintf(path, sizeof path, "%s/signals.csv", out_dir);
    rd.markers = 0;
    if (core_csv_read(path, on_row, &rd, err))
        return -1;
    if (r->n_frames < 2)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: fewer than two frames", out_dir);
    r->calib_sigma = calibration_sigma(out_dir);
    return 0;
}

void fit_recording_free(fit_recording *r)
{
    core_actuator_free(&r->actuator);
    free(r->time_s);
    free(r->current_A);
    free(r->x_mm);
    free(r->y_mm);
    free(r->quality_px);
    memset(r, 0, sizeof *r);
}

fit_frames fit_recording_frames(const fit_recording *r)
{
    fit_frames f = {r->n_frames, r->n_markers, r->time_s, r->current_A, r->x_mm, r->y_mm, 0};
    return f;
}
