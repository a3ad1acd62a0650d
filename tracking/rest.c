/* rest.c — the frames the rest shape is taken from. A beam in motion gives
 * a wrong beam frame for the whole recording, so the rest shape comes only
 * from frames known to be still: those named by the recording, else the
 * frames before the current's onset (the LED) whose markers stay within
 * TRK_STILL_PX of the stillest window there, else (no sync) the stillest
 * window of the recording's first quarter (from the first frame showing
 * most markers). Each marker's rest position is its median over those
 * frames in which it was seen, leaving out the frames where a bright
 * non-marker region (a flickering glint) lay beside it whenever at least
 * TRK_REST_MIN_CLEAN clean ones remain (a glint lit beside the clamp marker
 * moved the beam frame's axis by 0.06 deg, 0.1 mm at the tip; without those
 * frames 0.003 deg); a marker never seen there (behind a probe) is left out
 * of the rest-shape fit. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median of marker j's x (axis 0) or y (axis 1) over frames [f0, f1] where
 * `use` (NULL: all) is set; NaN when never seen. A glint lit beside a
 * marker pulls its centroid, and a flickering one is lit in most frames, so
 * the median is taken over the marker's clean (not crowded) detections
 * when there are at least TRK_REST_MIN_CLEAN of them. `buf` holds
 * f1 - f0 + 1. */
static double median_of(const core_marker_table *t, const unsigned char *crowded, size_t j,
                        int axis, size_t f0, size_t f1, const unsigned char *use, double *buf)
{
    size_t n = t->n_markers, m = 0, clean = 0;
    const double *v = axis ? t->y_px : t->x_px;
    for (size_t f = f0; f <= f1; f++)
        clean += (!use || use[f]) && !isnan(v[f * n + j]) && !(crowded && crowded[f * n + j]);
    for (size_t f = f0; f <= f1; f++)
        if ((!use || use[f]) && !isnan(v[f * n + j]) &&
            !(clean >= TRK_REST_MIN_CLEAN && crowded && crowded[f * n + j]))
            buf[m++] = v[f * n + j];
    if (!m)
        return NAN;
    qsort(buf, m, sizeof *buf, cmp_double);
    return m % 2 ? buf[m / 2] : 0.5 * (buf[m / 2 - 1] + buf[m / 2]);
}

/* Largest distance of a seen marker from `ref` in frame f (a crowded
 * detection, pulled by a glint, says nothing of the beam's motion); INFINITY
 * when fewer than half the markers are seen (a frame that shows too little). */
static double frame_spread(const core_marker_table *t, const unsigned char *crowded, size_t f,
                           const double *ref)
{
    double worst = 0;
    size_t seen = 0;
    for (size_t j = 0; j < t->n_markers; j++) {
        double x = t->x_px[f * t->n_markers + j], y = t->y_px[f * t->n_markers + j];
        if (!isnan(x) && !isnan(ref[2 * j])) {
            if (!(crowded && crowded[f * t->n_markers + j]))
                worst = fmax(worst, hypot(x - ref[2 * j], y - ref[2 * j + 1]));
            seen++;
        }
    }
    return 2 * seen >= t->n_markers ? worst : INFINITY;
}

static int frame_shows_most(const core_marker_table *t, size_t f)
{
    size_t seen = 0;
    for (size_t j = 0; j < t->n_markers; j++)
        seen += !isnan(t->x_px[f * t->n_markers + j]);
    return 2 * seen >= t->n_markers;
}

/* Each marker's median over the frames; 1 when enough markers were seen
 * to fit a rest shape (at least half of them, and 3), 0 otherwise. */
static int medians(const core_marker_table *t, const unsigned char *crowded, size_t f0,
                   size_t f1, const unsigned char *use, double *buf, double *rest)
{
    size_t seen = 0, n = t->n_markers;
    for (size_t j = 0; j < n; j++) {
        rest[2 * j] = median_of(t, crowded, j, 0, f0, f1, use, buf);
        rest[2 * j + 1] = median_of(t, crowded, j, 1, f0, f1, use, buf);
        seen += !isnan(rest[2 * j]);
    }
    return 2 * seen >= n && seen >= (n < 3 ? n : 3);
}

int trk_rest_select(const core_marker_table *t, const unsigned char *crowded,
                    const trk_rest_request *q, double *rest, tracking_calibration *cal,
                    core_error *err)
{
    size_t nf = t->n_frames, n = t->n_markers;
    double *buf = malloc((nf + 1) * sizeof *buf);
    unsigned char *use = calloc(nf + 1, 1);
    double *ref = malloc(2 * n * sizeof *ref);
    int rc = -1;
    if (!buf || !use || !ref) {
        core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
        goto done;
    }
    if (q->first >= 0) { /* named by the recording */
        size_t f0 = (size_t)q->first, f1 = (size_t)q->last < nf ? (size_t)q->last : nf - 1;
        if ((size_t)q->first >= nf || !medians(t, crowded, f0, f1, NULL, buf, rest)) {
            core_error_set(err, CORE_EXIT_FAILURE,
                           "calibration.rest_frames [%ld, %ld]: %s", q->first, q->last,
                           (size_t)q->first >= nf
                               ? "beyond the video's last frame"
                               : "fewer than half the markers are seen in those frames");
            goto done;
        }
        snprintf(cal->rest_method, sizeof cal->rest_method, "manifest");
        cal->rest_first_frame = q->first;
        cal->rest_last_frame = (long)f1;
        cal->rest_frames_used = f1 - f0 + 1;
        cal->rest_spread_px = 0;
        for (size_t f = f0; f <= f1; f++)
            cal->rest_spread_px = fmax(cal->rest_spread_px, frame_spread(t, crowded, f, rest));
        rc = 0;
        goto done;
    }
    /* The search range: before the onset, else the first quarter. */
    size_t w = q->window < 2 ? 2 : q->window;
    size_t start = 0; /* without a sync: from the first frame showing most markers */
    while (q->before <= 0 && start < nf && !frame_shows_most(t, start))
        start++;
    size_t end = q->before > 0 ? (size_t)q->before : start + (nf - start) / 4;
    if (q->before <= 0 && end < start + w)
        end = start + w;
    if (end > nf)
        end = nf;
    if (q->before > 0 && end < w && end >= 2)
        w = end; /* a short lead: never a frame after the onset */
    double best = INFINITY;
    size_t best_f = 0;
    for (size_t f = start; f + w <= end; f++) {
        if (!medians(t, crowded, f, f + w - 1, NULL, buf, ref))
            continue;
        double spread = 0;
        for (size_t g = f; g < f + w; g++)
            spread = fmax(spread, frame_spread(t, crowded, g, ref));
        if (spread < best) {
            best = spread;
            best_f = f;
        }
    }
    if (!(best <= TRK_STILL_PX)) {
        if (isinf(best))
            core_error_set(err, CORE_EXIT_FAILURE,
                           "no still window for the rest shape: frames %zu-%zu (%s) searched, "
                           "no %zu consecutive frames there showing most markers; name "
                           "the frames at rest in recording.yaml (calibration: {rest_frames: "
                           "[FIRST, LAST]})", start, end ? end - 1 : 0,
                           q->before > 0 ? "before the LED onset" : "the first quarter", w);
        else
            core_error_set(err, CORE_EXIT_FAILURE,
                           "no still window for the rest shape: frames %zu-%zu (%s) searched; "
                           "the stillest, frames %zu-%zu, moves %.2f px (limit %.2f px); name "
                           "the frames at rest in recording.yaml (calibration: {rest_frames: "
                           "[FIRST, LAST]})", start, end - 1,
                           q->before > 0 ? "before the LED onset" : "the first quarter", best_f,
                           best_f + w - 1, best, TRK_STILL_PX);
        goto done;
    }
    /* Every frame of the range as still as that window joins it. */
    medians(t, crowded, best_f, best_f + w - 1, NULL, buf, ref);
    long first = -1, last = -1;
    size_t used = 0;
    for (size_t f = start; f < end; f++) {
        use[f] = frame_spread(t, crowded, f, ref) <= TRK_STILL_PX;
        if (!use[f])
            continue;
        if (first < 0)
            first = (long)f;
        last = (long)f;
        used++;
    }
    medians(t, crowded, start, end - 1, use, buf, rest);
    snprintf(cal->rest_method, sizeof cal->rest_method, "%s",
             q->before > 0 ? "still_before_onset" : "stillest_early_window");
    cal->rest_first_frame = first;
    cal->rest_last_frame = last;
    cal->rest_frames_used = used;
    cal->rest_spread_px = 0;
    for (size_t f = start; f < end; f++)
        if (use[f])
            cal->rest_spread_px = fmax(cal->rest_spread_px, frame_spread(t, crowded, f, rest));
    rc = 0;
done:
    free(buf);
    free(use);
    free(ref);
    return rc;
}
