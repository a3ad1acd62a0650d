/* bench_decode — decode-only throughput of capture_read on a 1280x1024
 * H.264 video of 1000 frames that the bench writes itself (the floor that
 * bench/tracking compares tracking against). The read-ahead thread is then
 * measured against a baseline on the same file: decoding and a per-frame
 * consumer in turn on one thread (capture's FFmpeg side called directly).
 *
 * usage: bench_decode [VIDEO] — with no argument the video is written to
 * /tmp/smalab_bench_1280x1024.mov (kept, and reused when present). */
#include "capture.h"
#include "av.h" /* capture-internal: the no-read-ahead baseline */

#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The simulated consumer: `passes` sums over every 4th pixel of a frame. */
static unsigned long consume(const uint8_t *gray, int width, int height, size_t stride, int passes)
{
    unsigned long sum = 0;
    for (int p = 0; p < passes; p++)
        for (int y = 0; y < height; y++)
            for (int x = 0; x < width; x += 4)
                sum += gray[(size_t)y * stride + x];
    return sum;
}

/* Baseline: decode then consume, one after the other on this thread. */
static double serial_fps(const char *path, int work_passes)
{
    char msg[512];
    const capture_av_api *av = capture_av(msg, sizeof msg);
    capture_av_info info;
    capture_av_video *v = av ? av->video_open(path, 0, &info, msg, sizeof msg) : NULL;
    if (!v)
        return -1;
    int w = info.width, h = info.height;
    capture_av_frame_info fi;
    uint8_t *buf = malloc((size_t)w * h);
    volatile unsigned long sink = 0;
    long n = 0;
    double t0 = now_s();
    while (av->video_read_gray(v, buf, (size_t)w, &fi, msg, sizeof msg) == 1) {
        sink += consume(buf, w, h, (size_t)w, work_passes);
        n++;
    }
    double t = now_s() - t0;
    av->video_close(v);
    free(buf);
    (void)sink;
    return (double)n / t;
}

/* Decodes the whole video; `work_passes` > 0 adds a simulated per-frame
 * consumer (sums the frame that many times) to show the read-ahead overlap. */
static double decode_fps(const char *path, int work_passes, long *frames, core_error *err)
{
    capture_reader *r = capture_open(path, err);
    if (!r)
        return -1;
    capture_frame f;
    volatile unsigned long sink = 0;
    double t0 = now_s();
    int rc;
    while ((rc = capture_read(r, &f, err)) == 1)
        sink += consume(f.gray, f.width, f.height, f.stride, work_passes);
    double t = now_s() - t0;
    *frames = capture_frames_read(r);
    capture_close(r);
    (void)sink;
    return rc < 0 ? -1 : (double)*frames / t;
}

int main(int argc, char **argv)
{
    core_error err;
    core_error_clear(&err);
    const char *path = argc > 1 ? argv[1] : "/tmp/smalab_bench_1280x1024.mov";
    struct stat st;
    if (argc <= 1 && stat(path, &st) != 0) {
        fprintf(stderr, "bench_decode: writing %s (1280x1024, 1000 frames)...\n", path);
        double t0 = now_s();
        if (capture_write_test_video(path, 1280, 1024, 1000, 11, &err)) {
            fprintf(stderr, "%s\n", err.message);
            return 1;
        }
        fprintf(stderr, "bench_decode: written in %.1f s\n", now_s() - t0);
    }
    long n = 0;
    double fps = decode_fps(path, 0, &n, &err);
    if (fps < 0) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    printf("decode only (capture_read, read-ahead thread): %ld frames, %.1f frames/s\n", n, fps);
    const int passes = 6;
    long n2 = 0;
    double fps_work = decode_fps(path, passes, &n2, &err);
    double fps_serial = serial_fps(path, passes);
    double fps_consumer_only = 0;
    {
        uint8_t *img = calloc(1280 * 1024, 1);
        volatile unsigned long sink = 0;
        double t0 = now_s();
        for (int k = 0; k < 200; k++)
            sink += consume(img, 1280, 1024, 1280, passes);
        fps_consumer_only = 200 / (now_s() - t0);
        free(img);
        (void)sink;
    }
    printf("simulated consumer alone (%d passes over each frame): %.1f frames/s\n", passes,
           fps_consumer_only);
    printf("decode + consumer, read-ahead thread: %.1f frames/s\n", fps_work);
    printf("decode + consumer, serial baseline:   %.1f frames/s\n", fps_serial);
    printf("ratio read-ahead / serial: %.2f (ideal overlap: %.2f)\n", fps_work / fps_serial,
           (1.0 / fps + 1.0 / fps_consumer_only) /
               (1.0 / fps > 1.0 / fps_consumer_only ? 1.0 / fps : 1.0 / fps_consumer_only));
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("peak memory (max RSS, includes writing the video when it was written in this run): "
           "%.1f MB\n",
           (double)ru.ru_maxrss / 1024.0);
    return 0;
}
