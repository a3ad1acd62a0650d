/* clock.c — the frame clock: frame index -> capture time, per rate segment.
 * The container's playback rate is never consulted (interfaces.md §1). */
#include "capture.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

/* A time entry in seconds, honouring "ms" / "us" units. NaN when absent or not numeric. */
static double seconds_of(const capture_sidecar_entry *e)
{
    if (!e || isnan(e->number))
        return NAN;
    if (strcasecmp(e->unit, "ms") == 0)
        return e->number * 1e-3;
    if (strcasecmp(e->unit, "us") == 0 || strcmp(e->unit, "\xc2\xb5s") == 0)
        return e->number * 1e-6;
    return e->number;
}

static int check_rate(const capture_sidecar *sc, const capture_sidecar_entry *e,
                      core_error *err)
{
    if (!(e->number > 0))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s: '%s' is not a frame rate; expected a positive "
                              "number of frames per second",
                              sc->path, e->line, e->label, e->value);
    return 0;
}

static void fill_common(const capture_sidecar *sc, capture_clock *clk)
{
    const capture_sidecar_entry *e = capture_sidecar_find(sc, "Shutter");
    double shutter = seconds_of(e);
    clk->shutter_s = shutter > 0 ? shutter : 0.0;
    e = capture_sidecar_find(sc, "Frame count");
    clk->frame_count = e && e->number >= 0 ? (long)e->number : -1;
    e = capture_sidecar_find(sc, "Horizontal");
    clk->width = e && e->number > 0 ? (int)e->number : 0;
    e = capture_sidecar_find(sc, "Vertical");
    clk->height = e && e->number > 0 ? (int)e->number : 0;
    snprintf(clk->source, sizeof clk->source, "%s", sc->path);
}

int capture_clock_from_sidecar(const capture_sidecar *sc, capture_clock *clk, core_error *err)
{
    memset(clk, 0, sizeof *clk);
    fill_common(sc, clk);
    const capture_sidecar_entry *single = capture_sidecar_find(sc, "Frame Rate");
    if (single) {
        if (check_rate(sc, single, err))
            return -1;
        clk->n_segments = 1;
        clk->segments[0] = (capture_rate_segment){0, LONG_MAX, single->number, 0.0};
        return 0;
    }
    static const char *const names[] = {"Pre-trigger", "Post-trigger 1", "Post-trigger 2"};
    long frame = 0;
    double time_s = 0.0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        char label[64];
        snprintf(label, sizeof label, "%s Frame Rate", names[i]);
        const capture_sidecar_entry *rate = capture_sidecar_find(sc, label);
        snprintf(label, sizeof label, "%s Duration", names[i]);
        const capture_sidecar_entry *dur = capture_sidecar_find(sc, label);
        if (!rate)
            continue;
        if (check_rate(sc, rate, err))
            return -1;
        double duration = seconds_of(dur);
        if (dur && !(duration >= 0))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: %s: '%s' is not a duration; expected seconds >= 0",
                                  sc->path, dur->line, dur->label, dur->value);
        if (dur && duration == 0)
            continue;
        long n = dur ? (long)llround(duration * rate->number) : LONG_MAX;
        if (clk->n_segments > 0) {
            capture_rate_segment *prev = &clk->segments[clk->n_segments - 1];
            if (prev->n_frames == LONG_MAX)
                return core_error_set(err, CORE_EXIT_FAILURE,
                                      "%s: %s Frame Rate follows a segment without a Duration; "
                                      "expected a Duration for every segment but the last",
                                      sc->path, names[i]);
        }
        clk->segments[clk->n_segments++] = (capture_rate_segment){frame, n, rate->number, time_s};
        if (n != LONG_MAX) {
            frame += n;
            time_s += (double)n / rate->number;
        }
    }
    if (clk->n_segments == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: no capture rate; expected `Frame Rate:` or `Pre-trigger / "
                              "Post-trigger N Frame Rate:` lines",
                              sc->path);
    clk->segments[clk->n_segments - 1].n_frames = LONG_MAX; /* frames beyond run at the last rate */
    return 0;
}

int capture_clock_constant(double fps, capture_clock *clk, core_error *err)
{
    memset(clk, 0, sizeof *clk);
    if (!(fps > 0) || !isfinite(fps))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "capture_fps %g: expected a positive frame rate", fps);
    clk->n_segments = 1;
    clk->segments[0] = (capture_rate_segment){0, LONG_MAX, fps, 0.0};
    clk->frame_count = -1;
    snprintf(clk->source, sizeof clk->source, "capture_fps");
    return 0;
}

int capture_clock_for_video(const char *video_path, double manifest_fps, capture_clock *clk,
                            core_error *err)
{
    char path[4200];
    capture_sidecar_path(video_path, path, sizeof path);
    struct stat st;
    if (stat(path, &st) == 0) {
        capture_sidecar sc;
        int rc = capture_sidecar_read(path, &sc, err);
        if (rc == 0)
            rc = capture_clock_from_sidecar(&sc, clk, err);
        capture_sidecar_free(&sc);
        return rc;
    }
    if (manifest_fps > 0)
        return capture_clock_constant(manifest_fps, clk, err);
    return core_error_set(err, CORE_EXIT_USAGE,
                          "%s: no sidecar %s and no capture_fps in the manifest; the "
                          "container's frame rate is a playback value, so give capture_fps",
                          video_path, path);
}

static const capture_rate_segment *segment_at_frame(const capture_clock *clk, double frame)
{
    size_t i = 0;
    while (i + 1 < clk->n_segments && frame >= (double)clk->segments[i + 1].first_frame)
        i++;
    return &clk->segments[i];
}

double capture_clock_time(const capture_clock *clk, double frame)
{
    if (clk->n_segments == 0)
        return NAN;
    const capture_rate_segment *s = segment_at_frame(clk, frame);
    return s->start_time_s + (frame - (double)s->first_frame) / s->fps;
}

double capture_clock_frame(const capture_clock *clk, double time_s)
{
    if (clk->n_segments == 0)
        return NAN;
    size_t i = 0;
    while (i + 1 < clk->n_segments && time_s >= clk->segments[i + 1].start_time_s)
        i++;
    const capture_rate_segment *s = &clk->segments[i];
    return (double)s->first_frame + (time_s - s->start_time_s) * s->fps;
}

double capture_clock_fps(const capture_clock *clk, double frame)
{
    return clk->n_segments ? segment_at_frame(clk, frame)->fps : NAN;
}

int capture_clock_check_count(const capture_clock *clk, long decoded, const char *video_path,
                              char *warning, size_t warning_size)
{
    if (clk->frame_count < 0 || clk->frame_count == decoded)
        return 0;
    snprintf(warning, warning_size,
             "%s: the sidecar %s says Frame count %ld but %ld frames were decoded; times "
             "use the decoded frames",
             video_path, clk->source, clk->frame_count, decoded);
    return 1;
}
