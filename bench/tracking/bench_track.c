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
 * Three passes over the file, each decoding through capture_read (whose
 * read-ahead thread decodes while the caller works):
 *   decode    capture_read only (the floor);
 *   track     capture_read + tracking_feed for every frame + tracking_finish;
 *   baseline  capture_read + OpenCV's cv::threshold +
 *             cv::connectedComponentsWithStats (8-connected, with the
 *             centroid of every component) on every full frame, through
 *             tracking's OpenCV shim (one OpenCV thread, as in tracking).
 * Each pass runs 3 times, in turn with the others, and its best round is
 * kept. Goals (issue 17): track >= 0.95 x decode, track >= 2.5 x baseline.
 * Each pass also reports its CPU time per frame (all threads), which a
 * shared machine disturbs far less than the wall clock: on 2 cores that
 * both passes keep busy, decode CPU / track CPU bounds the throughput ratio.
 *
 * usage: bench_track [N_FRAMES [DECODER_THREADS]] — threads 0 (default):
 * FFmpeg's choice, as `smalab track` of one recording. */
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
/* The baseline: threshold + connected components + centroid, full frame    */
/* ------------------------------------------------------------------------ */

/* ------------------------------------------------------------------------ */
/* The three passes                                                         */
/* ------------------------------------------------------------------------ */

enum { PASS_DECODE, PASS_TRACK, PASS_BASELINE };

static int decoder_threads; /* capture_read_options.decoder_threads of every pass */

/* Frames per second of one pass; *work_s gets the time spent in the
 * per-frame work alone (outside capture_read), *cpu_s the process's CPU
 * time over the pass (every thread: decoder, read-ahead, caller). */
static double run_pass(const char *path, int pass, long *frames_out, double *track_err_px,
                       double *work_s, double *cpu_s_out)
{
    core_error err;
    core_error_clear(&err);
    capture_read_options ro;
    capture_read_options_defaults(&ro);
    ro.decoder_threads = decoder_threads;
    double cpu0 = cpu_s();
    capture_reader *r = capture_open_with(path, &ro, &err);
    if (!r) {
        fprintf(stderr, "bench_track: %s\n", err.message);
        return -1;
    }
    tracking_session *s = NULL;
    trk_cv *b = NULL;
    if (pass == PASS_TRACK) {
        tracking_config cfg;
        tracking_config_defaults(&cfg);
        cfg.n_markers = N_MARKERS;
        cfg.markers_mm = MARKERS_MM;
        cfg.mm_per_px = MM_PER_PX;
        s = tracking_create(&cfg, &err);
    } else if (pass == PASS_BASELINE) {
        b = trk_cv_create();
    }
    double cx[4096], cy[4096];
    volatile unsigned long sink = 0;
    capture_frame f;
    int rc;
    double t0 = now_s();
    double work = 0;
    while ((rc = capture_read(r, &f, &err)) == 1) {
        double tw = now_s();
        if (pass == PASS_DECODE)
            sink += f.gray[(size_t)(f.height / 2) * f.stride + (size_t)f.width / 2];
        else if (pass == PASS_TRACK)
            rc = tracking_feed(s, f.gray, f.width, f.height, f.stride, f.index, &err);
        else
            sink += (unsigned long)trk_cv_label_centroids(b, f.gray, f.width, f.height, f.stride,
                                                          90, cx, cy, 4096);
        work += now_s() - tw;
        if (rc < 0)
            break;
    }
    *work_s = work;
    core_marker_table *t = NULL;
    tracking_calibration cal;
    if (rc >= 0 && pass == PASS_TRACK && tracking_finish(s, &t, &cal, &err))
        rc = -1;
    double elapsed = now_s() - t0;
    *cpu_s_out = cpu_s() - cpu0;
    *frames_out = capture_frames_read(r);
    if (rc < 0)
        fprintf(stderr, "bench_track: %s\n", err.message);
    if (t) {
        /* Accuracy on this video, for the record: RMS error vs the truth. */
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
        *track_err_px = n ? sqrt(ss / n) : NAN;
        printf("track: %zu of %zu frames with all markers, RMS error vs truth %.4f px\n",
               tracking_complete_frames(s), t->n_frames, *track_err_px);
    }
    core_marker_table_destroy(t);
    tracking_destroy(s);
    trk_cv_destroy(b);
    capture_close(r);
    (void)sink;
    return rc < 0 ? -1 : (double)*frames_out / elapsed;
}

int main(int argc, char **argv)
{
    long n_frames = argc > 1 ? atol(argv[1]) : 1000;
    decoder_threads = argc > 2 ? atoi(argv[2]) : 0;
    if (n_frames < 10) {
        fprintf(stderr, "usage: bench_track [N_FRAMES >= 10]\n");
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
    /* Rounds of the three passes in turn; each pass's best round is kept:
     * on a shared machine the slow rounds measure the neighbours. */
    long nd = 0, nt = 0, nb = 0;
    double err_px = NAN, work_d, work_t = 0, work_b = 0, c;
    double fps_decode = 0, fps_track = 0, fps_base = 0;
    double cpu_decode = INFINITY, cpu_track = INFINITY, cpu_base = INFINITY; /* min, s */
    run_pass(path, PASS_DECODE, &nd, &err_px, &work_d, &c); /* warm the file cache */
    if (argc > 3) { /* one pass only, for a profiler */
        int pass = !strcmp(argv[3], "track") ? PASS_TRACK
                   : !strcmp(argv[3], "baseline") ? PASS_BASELINE : PASS_DECODE;
        double w, f = run_pass(path, pass, &nd, &err_px, &w, &c);
        printf("%s: %.1f frames/s, CPU %.3f ms/frame\n", argv[3], f, 1e3 * c / (double)nd);
        return f > 0 ? 0 : 1;
    }
    for (int round = 0; round < ROUNDS; round++) {
        double w, f = run_pass(path, PASS_DECODE, &nd, &err_px, &w, &c);
        if (f > fps_decode)
            fps_decode = f;
        cpu_decode = fmin(cpu_decode, c);
        f = run_pass(path, PASS_TRACK, &nt, &err_px, &w, &c);
        if (f > fps_track) {
            fps_track = f;
            work_t = w;
        }
        cpu_track = fmin(cpu_track, c);
        f = run_pass(path, PASS_BASELINE, &nb, &err_px, &w, &c);
        if (f > fps_base) {
            fps_base = f;
            work_b = w;
        }
        cpu_base = fmin(cpu_base, c);
        if (fps_decode <= 0 || fps_track <= 0 || fps_base <= 0)
            return 1;
    }
    /* The straightforward baseline decodes and then labels, one after the
     * other: its time per frame is the decode time plus the labelling time. */
    double fps_base_serial = 1.0 / (1.0 / fps_decode + work_b / (double)nb);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("video: %s, %dx%d, %ld frames, decoder threads %d%s\n", path, W, H, nd,
           decoder_threads, decoder_threads ? "" : " (FFmpeg's choice)");
    printf("best of %d rounds of each pass:\n", ROUNDS);
    printf("decode only:                    %8.1f frames/s\n", fps_decode);
    printf("decode + tracking:              %8.1f frames/s (tracking %.3f ms/frame)\n", fps_track,
           1e3 * work_t / (double)nt);
    printf("decode + full-frame CC, serial: %8.1f frames/s (labelling %.3f ms/frame)\n",
           fps_base_serial, 1e3 * work_b / (double)nb);
    printf("decode + full-frame CC, overlapped by capture's read-ahead: %8.1f frames/s\n",
           fps_base);
    printf("CPU per frame, all threads (best round): decode %.3f ms, track %.3f ms, "
           "full-frame CC %.3f ms\n", 1e3 * cpu_decode / (double)nd, 1e3 * cpu_track / (double)nt,
           1e3 * cpu_base / (double)nb);
    printf("ratio tracking / decode:            %.3f (goal >= 0.95); by CPU time %.3f\n",
           fps_track / fps_decode, (cpu_decode / (double)nd) / (cpu_track / (double)nt));
    printf("ratio tracking / baseline (serial): %.3f (goal >= 2.5)\n", fps_track / fps_base_serial);
    printf("ratio tracking / baseline (overlapped): %.3f\n", fps_track / fps_base);
    printf("peak memory (ru_maxrss): %ld KiB\n", ru.ru_maxrss);
    return 0;
}
