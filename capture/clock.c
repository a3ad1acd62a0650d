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

/* Plausibility limits of a sidecar (docs/checks.md): the fastest
 * cameras reach 10 Mfps at a few pixels; a frame is at most 65536 px wide;
 * a multi-rate segment lasts at most a day. Values beyond them are refused
 * with the limit, never cast (an out-of-range float -> int is undefined). */
#define CLOCK_MIN_FPS 0.1
#define CLOCK_MAX_FPS 1e7
#define CLOCK_MAX_PX 65536
#define CLOCK_MAX_FRAMES 1e12
#define CLOCK_MAX_DURATION_S 86400.0

static int check_rate(const capture_sidecar *sc, const capture_sidecar_entry *e,
                      core_error *err)
{
    if (!(e->number > 0))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s: '%s' is not a frame rate; expected a positive "
                              "number of frames per second",
                              sc->path, e->line, e->label, e->value);
    if (e->number < CLOCK_MIN_FPS || e->number > CLOCK_MAX_FPS)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s: %.6g fps is not a plausible capture rate; expected "
                              "%g to %g fps",
                              sc->path, e->line, e->label, e->number, CLOCK_MIN_FPS,
                              CLOCK_MAX_FPS);
    return 0;
}

/* A count entry (`Frame count`, `Horizontal`, ...) as a whole number in
 * [0, limit]; `*out` is left as it is when the entry is missing or not numeric. */
static int read_count(const capture_sidecar *sc, const char *label, double limit, double *out,
                      core_error *err)
{
    const capture_sidecar_entry *e = capture_sidecar_find(sc, label);
    if (!e || isnan(e->number))
        return 0;
    if (!(e->number >= 0 && e->number <= limit && e->number == floor(e->number)))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s: '%s' is not plausible; expected a whole number "
                              "from 0 to %.0f",
                              sc->path, e->line, e->label, e->value, limit);
    *out = e->number;
    return 0;
}

static int fill_common(const capture_sidecar *sc, capture_clock *clk, core_error *err)
{
    const capture_sidecar_entry *e = capture_sidecar_find(sc, "Shutter");
    double shutter = seconds_of(e);
    clk->shutter_s = shutter > 0 ? shutter : 0.0;
    double count = -1, width = 0, height = 0;
    if (read_count(sc, "Frame count", CLOCK_MAX_FRAMES, &count, err) ||
        read_count(sc, "Horizontal", CLOCK_MAX_PX, &width, err) ||
        read_count(sc, "Vertical", CLOCK_MAX_PX, &height, err))
        return -1;
    clk->frame_count = (long)count;
    clk->width = (int)width;
    clk->height = (int)height;
    snprintf(clk->source, sizeof clk->source, "%s", sc->path);
    return 0;
}

/* The exposure cannot last longer than the shortest frame interval. */
static int check_shutter(const capture_sidecar *sc, const capture_clock *clk, core_error *err)
{
    double fastest = 0;
    for (size_t i = 0; i < clk->n_segments; i++)
        fastest = fmax(fastest, clk->segments[i].fps);
    double interval = 1.0 / fastest;
    if (clk->shutter_s <= interval * (1 + 1e-9))
        return 0;
    const capture_sidecar_entry *e = capture_sidecar_find(sc, "Shutter");
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "%s:%zu: Shutter: %.6g s is longer than the frame interval 1/%.6g = "
                          "%.6g s; expected an exposure no longer than one frame",
                          sc->path, e->line, clk->shutter_s, fastest, interval);
}

static const char *const SEGMENT_NAMES[] = {"Pre-trigger", "Post-trigger 1", "Post-trigger 2"};

/* One `NAME Frame Rate` / `NAME Duration` pair appended to the clock; a
 * Duration without its rate, or a duration beyond a day, is refused. */
static int add_segment(const capture_sidecar *sc, const char *name, capture_clock *clk,
                       long *frame, double *time_s, core_error *err)
{
    char label[64];
    snprintf(label, sizeof label, "%s Frame Rate", name);
    const capture_sidecar_entry *rate = capture_sidecar_find(sc, label);
    snprintf(label, sizeof label, "%s Duration", name);
    const capture_sidecar_entry *dur = capture_sidecar_find(sc, label);
    if (!rate && dur)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s Duration without a %s Frame Rate; expected both",
                              sc->path, dur->line, name, name);
    if (!rate)
        return 0;
    if (check_rate(sc, rate, err))
        return -1;
    double duration = seconds_of(dur);
    if (dur && !(duration >= 0 && duration <= CLOCK_MAX_DURATION_S))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s: '%s' is not a duration; expected 0 to %g s",
                              sc->path, dur->line, dur->label, dur->value,
                              CLOCK_MAX_DURATION_S);
    if (dur && duration == 0)
        return 0;
    if (clk->n_segments > 0 && clk->segments[clk->n_segments - 1].n_frames == LONG_MAX)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s Frame Rate follows a segment without a Duration; "
                              "expected a Duration for every segment but the last",
                              sc->path, rate->line, name);
    /* at most a day at 1e7 fps: llround stays far inside long */
    long n = dur ? (long)llround(duration * rate->number) : LONG_MAX;
    clk->segments[clk->n_segments++] = (capture_rate_segment){*frame, n, rate->number, *time_s};
    if (n != LONG_MAX) {
        *frame += n;
        *time_s += (double)n / rate->number;
    }
    return 0;
}

/* The newer schema: the Pre-trigger, Post-trigger 1 and 2 segments. */
static int multi_rate(const capture_sidecar *sc, capture_clock *clk, core_error *err)
{
    long frame = 0;
    double time_s = 0.0;
    for (size_t i = 0; i < sizeof SEGMENT_NAMES / sizeof SEGMENT_NAMES[0]; i++)
        if (add_segment(sc, SEGMENT_NAMES[i], clk, &frame, &time_s, err))
            return -1;
    if (clk->n_segments == 0)
        return 0;
    const capture_sidecar_entry *other = capture_sidecar_find(sc, "Pre-trigger Frame Rate");
    if (!other)
        other = capture_sidecar_find(sc, "Post-trigger 2 Frame Rate");
    if (!capture_sidecar_find(sc, "Post-trigger 1 Frame Rate"))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %s without a Post-trigger 1 Frame Rate; the frames "
                              "after the trigger have no capture rate",
                              sc->path, other->line, other->label);
    clk->segments[clk->n_segments - 1].n_frames = LONG_MAX; /* frames beyond run at the last rate */
    return 0;
}

/* An older `Frame Rate:` beside the multi-rate lines must agree with every
 * segment, else the sidecar contradicts itself. */
static int check_single_agrees(const capture_sidecar *sc, const capture_sidecar_entry *single,
                               const capture_clock *clk, core_error *err)
{
    for (size_t i = 0; i < clk->n_segments; i++)
        if (clk->segments[i].fps != single->number)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: Frame Rate: %.6g fps contradicts the multi-rate "
                                  "lines (segment %zu at %.6g fps); expected one schema",
                                  sc->path, single->line, single->number, i + 1,
                                  clk->segments[i].fps);
    return 0;
}

int capture_clock_from_sidecar(const capture_sidecar *sc, capture_clock *clk, core_error *err)
{
    memset(clk, 0, sizeof *clk);
    if (fill_common(sc, clk, err) || multi_rate(sc, clk, err))
        return -1;
    const capture_sidecar_entry *single = capture_sidecar_find(sc, "Frame Rate");
    if (single && check_rate(sc, single, err))
        return -1;
    if (single && clk->n_segments > 0 && check_single_agrees(sc, single, clk, err))
        return -1;
    if (single && clk->n_segments == 0) {
        clk->n_segments = 1;
        clk->segments[0] = (capture_rate_segment){0, LONG_MAX, single->number, 0.0};
    }
    if (clk->n_segments == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: no capture rate; expected `Frame Rate:` or `Pre-trigger / "
                              "Post-trigger N Frame Rate:` lines",
                              sc->path);
    return check_shutter(sc, clk, err);
}

int capture_clock_constant(double fps, capture_clock *clk, core_error *err)
{
    memset(clk, 0, sizeof *clk);
    if (!(fps >= CLOCK_MIN_FPS && fps <= CLOCK_MAX_FPS))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "capture_fps %.6g: not a plausible capture rate; expected %g to "
                              "%g fps",
                              fps, CLOCK_MIN_FPS, CLOCK_MAX_FPS);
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

int capture_clock_check_size(const capture_clock *clk, int width, int height,
                             const char *video_path, char *warning, size_t warning_size)
{
    if ((clk->width <= 0 || clk->width == width) && (clk->height <= 0 || clk->height == height))
        return 0;
    snprintf(warning, warning_size,
             "%s: the sidecar %s says Horizontal x Vertical %d x %d px but the video is %d x "
             "%d px; is it this video's sidecar? (its capture rate is used)",
             video_path, clk->source, clk->width, clk->height, width, height);
    return 1;
}
