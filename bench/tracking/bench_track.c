/* bench_track — tracking throughput against decoding and against a
 * full-frame baseline, measured in one run on the same video.
 *
 * The video: 1280x1024 H.264 (capture's writer), 1000 frames by default,
 * a beam with 11 reflective markers (radius 5 px) bending to 90° and back
 * every 250 frames, a blinking LED, sensor noise. Written from RGB, so in
 * limited-range BT.601 YUV as cameras write it (the reader stretches the
 * luma to 0..255), once to /tmp/smalab_bench_track_1280x1024_<N>_tv.mov,
 * and reused when present.
 *
 * Six passes over the file, all with the same decoder threads:
 *   ffmpeg      FFmpeg's decoder alone on the caller's thread, each frame's
 *               luma plane by reference (what `ffmpeg -f null` does);
 *   luma        decode-only as a user compares: capture_read to the luma
 *               plane (read-ahead thread, no pixel touched) — the floor the
 *               goal is measured against;
 *   gray        capture_read with every frame's whole full-range gray (the
 *               read-ahead thread stretches the limited-range luma);
 *   track       as `smalab track`: capture_read with gray_on_demand and
 *               tracking_feed_pixels (the tracker stretches the tiles it
 *               reads) + tracking_finish;
 *   track-gray  the tracker fed the whole gray (tracking_feed), as before;
 *               its tracks must equal `track`'s bit for bit (printed);
 *   baseline    whole gray + OpenCV's cv::threshold +
 *               cv::connectedComponentsWithStats (8-connected, with the
 *               centroid of every component) on every full frame, through
 *               tracking's OpenCV shim (one OpenCV thread, as in tracking).
 *   tracker     (only when asked for by name) the tracker alone: the first
 *               TRACKER_FRAMES frames' limited-range luma held in memory,
 *               then TRACKER_REPEATS sessions of tracking_feed_pixels over
 *               them (the tiles stretched on demand, as `track`), timed on
 *               their own — the tracker's CPU per frame without the decoder
 *               beside it (its frames come from memory, not from a
 *               decoder's cache: their first reads cost more).
 * Each pass runs ROUNDS times (3), in turn with the others (tracking right
 * after decoding to the luma); its best round is kept (highest frame rate,
 * least CPU per frame), and tracking / luma is also given paired within
 * each round (median over the rounds). Goals (issue 17):
 * track >= 0.95 x luma, track >= 2.5 x baseline. Each pass also reports its
 * CPU time per frame (all threads), which a shared machine disturbs far
 * less than the wall clock: on 2 cores that decoding alone keeps busy,
 * luma CPU / track CPU bounds the throughput ratio.
 *
 * usage: bench_track [N_FRAMES [DECODER_THREADS [ROUNDS [PASS]]]] — threads
 * 0 (default): FFmpeg's choice, as `smalab track` of one recording; PASS:
 * that pass alone (for a profiler). */
#include "av.h" /* capture-internal: FFmpeg's decoder alone, for the record */
#include "capture.h"
#include "cv_shim.h"
#include "tracking.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>

#define W 1280
#define H 1024
#define N_MARKERS 11
#define MM_PER_PX 0.1
#define ROUNDS 3

static const double MARKERS_MM[N_MARKERS] = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ------------------------------------------------------------------------ */
/* The video                                                                */
/* ------------------------------------------------------------------------ */

static uint64_t rng_next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

static void add_disc(uint8_t *img, double cx, double cy, double r, double amp)
{
    int reach = (int)ceil(r + 3);
    for (int y = (int)cy - reach; y <= (int)cy + reach; y++)
        for (int x = (int)cx - reach; x <= (int)cx + reach; x++) {
            if (x < 0 || y < 0 || x >= W || y >= H)
                continue;
            double d = hypot(x - cx, y - cy);
            double v = img[(size_t)y * W + x] + amp * 0.5 * erfc((d - r) / (sqrt(2.0) * 0.8));
            img[(size_t)y * W + x] = (uint8_t)(v > 255 ? 255 : v);
        }
}

static void beam_marker(long f, int j, double *x, double *y)
{
    double kappa = (M_PI / 2 / 100.0) * (0.5 - 0.5 * cos(2 * M_PI * (double)f / 250.0));
    double s = MARKERS_MM[j], X = s, Y = 0;
    if (kappa > 1e-9) {
        X = sin(kappa * s) / kappa;
        Y = (1 - cos(kappa * s)) / kappa;
    }
    *x = 120 + X / MM_PER_PX;
    *y = 150 + Y / MM_PER_PX;
}

static int write_video(const char *path, long n_frames)
{
    core_error err;
    core_error_clear(&err);
    capture_writer *w = capture_writer_open(path, W, H, 3, 30, &err);
    if (!w) {
        fprintf(stderr, "bench_track: %s\n", err.message);
        return -1;
    }
    /* Three noisy backgrounds in turn: unevenly lit, sigma ~2 DN. */
    uint8_t *bg[3], *frame = malloc((size_t)W * H), *rgb = malloc((size_t)W * H * 3);
    uint64_t seed = 12345;
    for (int k = 0; k < 3; k++) {
        bg[k] = malloc((size_t)W * H);
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                double n = ((double)(rng_next(&seed) % 1000) / 1000.0 - 0.5) * 6.9;
                bg[k][(size_t)y * W + x] =
                    (uint8_t)(35 + 15.0 * x / W + 10.0 * y / H + n);
            }
    }
    int rc = 0;
    for (long f = 0; f < n_frames && rc == 0; f++) {
        memcpy(frame, bg[f % 3], (size_t)W * H);
        if ((f / 40) % 2)
            for (int y = 950; y < 962; y++)
                memset(frame + (size_t)y * W + 1200, 250, 12); /* the LED */
        for (int j = 0; j < N_MARKERS; j++) {
            double x, y;
            beam_marker(f, j, &x, &y);
            add_disc(frame, x, y, 5.0, 170);
        }
        for (size_t i = 0; i < (size_t)W * H; i++)
            rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = frame[i];
        rc = capture_writer_write(w, rgb, (size_t)W * 3, &err);
    }
    if (rc == 0)
        rc = capture_writer_close(w, &err);
    else
        capture_writer_abort(w);
    if (rc)
        fprintf(stderr, "bench_track: %s\n", err.message);
    for (int k = 0; k < 3; k++)
        free(bg[k]);
    free(frame);
    free(rgb);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* The passes                                                               */
/* ------------------------------------------------------------------------ */

enum {
    PASS_FFMPEG,     /* FFmpeg's decoder alone, on the caller's thread */
    PASS_LUMA,       /* decode: capture_read to the luma plane (gray_on_demand) */
    PASS_GRAY,       /* decode: capture_read with every frame's whole full-range gray */
    PASS_TRACK,      /* tracking: gray_on_demand + tracking_feed_pixels (smalab track) */
    PASS_TRACK_GRAY, /* tracking fed the whole gray (tracking_feed), as before */
    PASS_BASELINE,   /* whole gray + threshold + components on the full frame */
    PASS_TRACKER,    /* the tracker alone on frames held in memory (by name only) */
    N_PASSES
};

#define TRACKER_FRAMES 250 /* one bending cycle of the video */
#define TRACKER_REPEATS 8

static const char *const PASS_NAME[N_PASSES] = {"ffmpeg", "luma", "gray", "track", "track-gray",
                                                "baseline", "tracker"};

static int decoder_threads; /* capture_read_options.decoder_threads of every pass */
static volatile unsigned long sink; /* pixels read, so that no pass does nothing */

typedef struct pass_result {
    double fps;       /* frames per second, wall */
    double cpu_ms;    /* CPU time per frame, every thread, ms */
    double work_ms;   /* per-frame work outside capture_read, caller's thread, ms */
    long frames;
    double err_px;    /* tracking: RMS error against the truth */
} pass_result;

/* FFmpeg's own decode loop in the caller's thread: every frame's luma
 * plane by reference, as `ffmpeg -f null` decodes (the same decoder threads). */
static int ffmpeg_pass(const char *path, long *frames)
{
    char msg[512];
    capture_av_info info;
    const capture_av_api *av = capture_av(msg, sizeof msg);
    capture_av_video *v = av ? av->video_open(path, decoder_threads, &info, msg, sizeof msg) : NULL;
    if (!v) {
        fprintf(stderr, "bench_track: %s: %s\n", path, msg);
        return -1;
    }
    capture_av_picture p;
    int rc;
    *frames = 0;
    while ((rc = av->video_read_picture(v, &p, msg, sizeof msg)) == 1) {
        sink += p.luma[(size_t)(info.height / 2) * p.luma_stride + (size_t)info.width / 2];
        av->picture_release(&p);
        ++*frames;
    }
    av->video_close(v);
    if (rc < 0)
        fprintf(stderr, "bench_track: %s: %s\n", path, msg);
    return rc;
}

static tracking_session *bench_tracker(core_error *err)
{
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = N_MARKERS;
    cfg.markers_mm = MARKERS_MM;
    cfg.mm_per_px = MM_PER_PX;
    return tracking_create(&cfg, err);
}

/* Accuracy on this video, for the record: RMS error against the truth. */
static double track_error(const core_marker_table *t)
{
    double ss = 0;
    size_t n = 0;
    for (size_t fr = 0; fr < t->n_frames; fr++)
        for (int j = 0; j < N_MARKERS; j++) {
            double x, y;
            beam_marker((long)fr, j, &x, &y);
            size_t i = fr * N_MARKERS + (size_t)j;
            if (isnan(t->x_px[i]))
                continue;
            ss += (t->x_px[i] - x) * (t->x_px[i] - x) + (t->y_px[i] - y) * (t->y_px[i] - y);
            n++;
        }
    return n ? sqrt(ss / n) : NAN;
}

/* The tracker alone: TRACKER_FRAMES frames of gray held in memory, then
 * tracking_feed over them, CPU and wall of that loop only. */
static int tracker_pass(const char *path, pass_result *res)
{
    core_error err;
    core_error_clear(&err);
    capture_read_options ro;
    capture_read_options_defaults(&ro);
    ro.gray_on_demand = 1;
    capture_reader *r = capture_open_with(path, &ro, &err);
    if (!r) {
        fprintf(stderr, "bench_track: %s\n", err.message);
        return -1;
    }
    /* The limited-range luma, as the decoder gives it: the tracker
     * stretches the tiles it reads, as in `smalab track`. */
    uint8_t *frames = malloc((size_t)TRACKER_FRAMES * W * H);
    capture_frame f, held = {0};
    long n = 0;
    int rc = 0;
    while (frames && n < TRACKER_FRAMES && (rc = capture_read(r, &f, &err)) == 1) {
        for (int y = 0; y < H; y++)
            memcpy(frames + ((size_t)n * H + y) * W, f.luma + (size_t)y * f.luma_stride, W);
        held = f;
        n++;
    }
    capture_close(r);
    /* TRACKER_REPEATS sessions over the frames, each from scratch: enough
     * tracking for a profiler to see past the decoding before it. */
    core_marker_table *t = NULL;
    tracking_session *s = NULL;
    double cpu = 0, wall = 0;
    for (int k = 0; k < TRACKER_REPEATS && frames && rc >= 0; k++) {
        tracking_destroy(s);
        core_marker_table_destroy(t);
        t = NULL;
        if (!(s = bench_tracker(&err))) {
            rc = -1;
            break;
        }
        tracking_set_rest_window(s, 0, 2, -1); /* the bending starts at once */
        double cpu0 = cpu_s(), t0 = now_s();
        for (long i = 0; i < n && rc >= 0; i++) {
            held.luma = frames + (size_t)i * W * H;
            held.luma_stride = W;
            held.index = i;
            rc = tracking_feed_pixels(s, W, H, capture_frame_pixels, &held, i, &err);
        }
        tracking_calibration cal;
        if (rc >= 0 && tracking_finish(s, &t, &cal, &err))
            rc = -1;
        wall += now_s() - t0;
        cpu += cpu_s() - cpu0;
    }
    memset(res, 0, sizeof *res);
    res->frames = n;
    res->fps = (double)n * TRACKER_REPEATS / wall;
    res->cpu_ms = res->work_ms = 1e3 * cpu / ((double)n * TRACKER_REPEATS);
    res->err_px = t ? track_error(t) : NAN;
    if (!frames || rc < 0)
        fprintf(stderr, "bench_track: %s\n", frames ? err.message : "out of memory");
    core_marker_table_destroy(t);
    tracking_destroy(s);
    free(frames);
    return !frames || rc < 0 ? -1 : 0;
}

/* One pass over the video; 0, or -1 on error. The tracking passes'
 * marker tables go to *table (the caller frees them). */
static int run_pass(const char *path, int pass, pass_result *res, core_marker_table **table)
{
    core_error err;
    core_error_clear(&err);
    if (pass == PASS_TRACKER)
        return tracker_pass(path, res);
    double cpu0 = cpu_s(), t0 = now_s(), work = 0;
    memset(res, 0, sizeof *res);
    res->err_px = NAN;
    if (pass == PASS_FFMPEG) {
        if (ffmpeg_pass(path, &res->frames) < 0)
            return -1;
        res->fps = (double)res->frames / (now_s() - t0);
        res->cpu_ms = 1e3 * (cpu_s() - cpu0) / (double)res->frames;
        return 0;
    }
    capture_read_options ro;
    capture_read_options_defaults(&ro);
    ro.decoder_threads = decoder_threads;
    ro.gray_on_demand = pass == PASS_LUMA || pass == PASS_TRACK;
    capture_reader *r = capture_open_with(path, &ro, &err);
    if (!r) {
        fprintf(stderr, "bench_track: %s\n", err.message);
        return -1;
    }
    int tracking = pass == PASS_TRACK || pass == PASS_TRACK_GRAY;
    tracking_session *s = tracking ? bench_tracker(&err) : NULL;
    trk_cv *b = pass == PASS_BASELINE ? trk_cv_create() : NULL;
    static double cx[4096], cy[4096];
    capture_frame f;
    int rc;
    while ((rc = capture_read(r, &f, &err)) == 1) {
        double tw = now_s();
        if (pass == PASS_LUMA || pass == PASS_GRAY)
            sink += f.luma[(size_t)(f.height / 2) * f.luma_stride + (size_t)f.width / 2];
        else if (pass == PASS_TRACK && !f.gray)
            rc = tracking_feed_pixels(s, f.width, f.height, capture_frame_pixels, &f, f.index,
                                      &err);
        else if (tracking)
            rc = tracking_feed(s, f.gray, f.width, f.height, f.stride, f.index, &err);
        else
            sink += (unsigned long)trk_cv_label_centroids(b, f.gray, f.width, f.height, f.stride,
                                                          90, cx, cy, 4096);
        work += now_s() - tw;
        if (rc < 0)
            break;
    }
    core_marker_table *t = NULL;
    tracking_calibration cal;
    if (rc >= 0 && tracking && tracking_finish(s, &t, &cal, &err))
        rc = -1;
    double elapsed = now_s() - t0;
    res->frames = capture_frames_read(r);
    res->fps = (double)res->frames / elapsed;
    res->cpu_ms = 1e3 * (cpu_s() - cpu0) / (double)res->frames;
    res->work_ms = 1e3 * work / (double)res->frames;
    if (rc < 0)
        fprintf(stderr, "bench_track: %s\n", err.message);
    if (t)
        res->err_px = track_error(t);
    *table = t;
    tracking_destroy(s);
    trk_cv_destroy(b);
    capture_close(r);
    return rc < 0 ? -1 : 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The median of n sorted values. */
static double median_sorted(const double *v, int n)
{
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* 1 when the two tables hold the same numbers, bit for bit. */
static int same_tracks(const core_marker_table *a, const core_marker_table *b)
{
    if (!a || !b || a->n_frames != b->n_frames || a->n_markers != b->n_markers)
        return 0;
    size_t n = a->n_frames * a->n_markers;
    return !memcmp(a->x_px, b->x_px, n * sizeof(double)) &&
           !memcmp(a->y_px, b->y_px, n * sizeof(double)) &&
           !memcmp(a->quality, b->quality, n * sizeof(double));
}

int main(int argc, char **argv)
{
    long n_frames = argc > 1 ? atol(argv[1]) : 1000;
    decoder_threads = argc > 2 ? atoi(argv[2]) : 0;
    int rounds = argc > 3 ? atoi(argv[3]) : 3, only = -1;
    if (argc > 4)
        for (int p = 0; p < N_PASSES; p++)
            if (!strcmp(argv[4], PASS_NAME[p]))
                only = p;
    if (n_frames < 10 || rounds < 1 || (argc > 4 && only < 0)) {
        fprintf(stderr, "usage: bench_track [N_FRAMES >= 10 [DECODER_THREADS [ROUNDS [PASS]]]]\n"
                        "  PASS: ffmpeg, luma, gray, track, track-gray, baseline or tracker alone\n");
        return 2;
    }
    char path[256];
    snprintf(path, sizeof path, "/tmp/smalab_bench_track_%dx%d_%ld_tv.mov", W, H, n_frames);
    struct stat st;
    if (stat(path, &st) != 0) {
        printf("writing %s (%ld frames)...\n", path, n_frames);
        fflush(stdout);
        double t0 = now_s();
        if (write_video(path, n_frames))
            return 1;
        printf("written in %.1f s\n", now_s() - t0);
    }
    /* Rounds of the passes in turn; each pass's best round is kept (its
     * least CPU per frame, its highest frame rate): on a shared machine
     * the slow rounds measure the neighbours. The shared machine also
     * drifts (the same pass's CPU per frame has been seen to vary by 40 %
     * from one minute to the next, with no steal time): tracking runs
     * right after decoding in each round, and their ratio within a round,
     * its median over the rounds, is the figure least touched by it. */
    static const int ORDER[N_PASSES] = {PASS_LUMA,      PASS_TRACK,    PASS_FFMPEG, PASS_GRAY,
                                        PASS_TRACK_GRAY, PASS_BASELINE, PASS_TRACKER};
    pass_result best[N_PASSES], r, luma_round = {0};
    for (int p = 0; p < N_PASSES; p++)
        best[p] = (pass_result){0, INFINITY, INFINITY, 0, NAN};
    double *paired_fps = calloc((size_t)rounds, sizeof(double));
    double *paired_cpu = calloc((size_t)rounds, sizeof(double));
    if (!paired_fps || !paired_cpu)
        return fprintf(stderr, "bench_track: out of memory\n"), 1;
    core_marker_table *tables[2] = {NULL, NULL};
    core_marker_table *t = NULL;
    run_pass(path, PASS_LUMA, &r, &t); /* warm the file cache */
    for (int round = 0; round < rounds; round++)
        for (int k = 0; k < N_PASSES; k++) {
            int p = ORDER[k];
            if (only >= 0 ? p != only : p == PASS_TRACKER)
                continue;
            if (run_pass(path, p, &r, &t))
                return 1;
            if (p == PASS_TRACK || p == PASS_TRACK_GRAY) {
                int k = p == PASS_TRACK ? 0 : 1;
                core_marker_table_destroy(tables[k]);
                tables[k] = t;
            }
            t = NULL;
            if (p == PASS_LUMA)
                luma_round = r;
            if (p == PASS_TRACK && only < 0) {
                paired_fps[round] = r.fps / luma_round.fps;
                paired_cpu[round] = luma_round.cpu_ms / r.cpu_ms;
            }
            best[p].fps = fmax(best[p].fps, r.fps);
            best[p].cpu_ms = fmin(best[p].cpu_ms, r.cpu_ms);
            best[p].work_ms = fmin(best[p].work_ms, r.work_ms);
            best[p].frames = r.frames;
            best[p].err_px = r.err_px;
        }
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    double load[3] = {NAN, NAN, NAN};
    FILE *fl = fopen("/proc/loadavg", "r");
    if (fl) {
        if (fscanf(fl, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3)
            load[0] = NAN;
        fclose(fl);
    }
    printf("video: %s, %dx%d, %ld frames, decoder threads %d%s; load average %.2f\n", path, W, H,
           best[only >= 0 ? only : PASS_LUMA].frames, decoder_threads,
           decoder_threads ? "" : " (FFmpeg's choice)", load[0]);
    printf("best of %d rounds of each pass (frames/s wall; CPU ms per frame, all threads):\n",
           rounds);
    static const char *const WHAT[N_PASSES] = {
        "decode, FFmpeg alone (caller's thread)",
        "decode to the luma plane (capture_read)",
        "decode + whole-frame full-range gray",
        "decode + tracking (gray on demand)",
        "decode + tracking (whole gray, before)",
        "decode + full-frame threshold + CC",
        "tracker alone, frames in memory",
    };
    for (int p = 0; p < N_PASSES; p++)
        if (best[p].frames > 0)
            printf("  %-10s %-40s %8.1f fps  %6.3f ms CPU  (caller's work %.3f ms)\n",
                   PASS_NAME[p], WHAT[p], best[p].fps, best[p].cpu_ms,
                   p == PASS_FFMPEG ? 0.0 : best[p].work_ms);
    if (tables[0])
        printf("track: %zu frames, RMS error vs truth %.4f px\n", tables[0]->n_frames,
               best[PASS_TRACK].err_px);
    if (only == PASS_TRACKER)
        printf("tracker: %ld frames, RMS error vs truth %.4f px\n", best[PASS_TRACKER].frames,
               best[PASS_TRACKER].err_px);
    if (only < 0) {
        const pass_result *d = &best[PASS_LUMA], *tr = &best[PASS_TRACK];
        const pass_result *g = &best[PASS_GRAY], *f = &best[PASS_FFMPEG];
        /* The straightforward baseline decodes and then labels, one after
         * the other: its time per frame is the decode time plus the labelling. */
        double fps_base = 1.0 / (1.0 / g->fps + 1e-3 * best[PASS_BASELINE].work_ms);
        printf("tracks on demand = tracks of the whole gray, bit for bit: %s\n",
               same_tracks(tables[0], tables[1]) ? "yes" : "NO");
        printf("ratio tracking / decode to luma:   %.3f wall, %.3f by CPU (goal >= 0.95)\n",
               tr->fps / d->fps, d->cpu_ms / tr->cpu_ms);
        qsort(paired_fps, (size_t)rounds, sizeof(double), cmp_double);
        qsort(paired_cpu, (size_t)rounds, sizeof(double), cmp_double);
        printf("  the same, paired within each round (median [least, greatest] of %d): %.3f wall "
               "[%.3f, %.3f], %.3f by CPU [%.3f, %.3f]\n",
               rounds, median_sorted(paired_fps, rounds), paired_fps[0], paired_fps[rounds - 1],
               median_sorted(paired_cpu, rounds), paired_cpu[0], paired_cpu[rounds - 1]);
        printf("ratio tracking / FFmpeg alone:     %.3f wall, %.3f by CPU\n", tr->fps / f->fps,
               f->cpu_ms / tr->cpu_ms);
        printf("ratio tracking / decode to gray:   %.3f wall, %.3f by CPU\n", tr->fps / g->fps,
               g->cpu_ms / tr->cpu_ms);
        printf("ratio tracking / before (whole gray): %.3f wall, %.3f by CPU\n",
               tr->fps / best[PASS_TRACK_GRAY].fps, best[PASS_TRACK_GRAY].cpu_ms / tr->cpu_ms);
        printf("ratio tracking / baseline (decode, then label): %.3f (goal >= 2.5); "
               "overlapped by the read-ahead: %.3f\n",
               tr->fps / fps_base, tr->fps / best[PASS_BASELINE].fps);
    }
    printf("peak memory (ru_maxrss): %ld KiB\n", ru.ru_maxrss);
    core_marker_table_destroy(tables[0]);
    core_marker_table_destroy(tables[1]);
    free(paired_fps);
    free(paired_cpu);
    return 0;
}
