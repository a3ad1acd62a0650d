/* Tests of capture/'s video I/O: H.264 written and read back through the
 * decoder (quality, damage, the read-ahead thread, gray on demand), image
 * sequences and the luma stretch. The sidecar and clock: test_capture_clock.c. */
#include "av.h" /* capture-internal: the sequential reference */
#include "capture.h"
#include "check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[4096];

/* Pixel value of the test pattern at frame k. */
static uint8_t pattern(int x, int y, long k)
{
    return (uint8_t)(40 + ((x / 8 + y / 8 + k) % 4) * 40);
}

static void test_video_round_trip(void)
{
    core_error err;
    core_error_clear(&err);
    const int w = 160, h = 128;
    const long n = 45;
    char path[4200];
    snprintf(path, sizeof path, "%s/clip.mov", dir);
    capture_writer *wr = capture_writer_open(path, w, h, 1, 30.0, &err);
    check_true("writer opens (H.264 encoder present)", wr != NULL);
    if (!wr) {
        printf("%s\n", err.message);
        return;
    }
    uint8_t *img = malloc((size_t)w * h);
    for (long k = 0; k < n; k++) {
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                img[y * w + x] = pattern(x, y, k);
        capture_writer_write(wr, img, (size_t)w, &err);
        if (k == 10) {
            struct stat st;
            check_true("not visible under the final name while writing", stat(path, &st) != 0);
        }
    }
    check_true("writer close", capture_writer_close(wr, &err) == 0);

    capture_reader *r = capture_open(path, &err);
    check_true("reader opens", r != NULL);
    if (!r) {
        free(img);
        return;
    }
    const char *cc = capture_codec_fourcc(r);
    printf("decoder reports codec FourCC '%s'\n", cc);
    check_true("codec is H.264 (avc1/h264)",
               strcmp(cc, "avc1") == 0 || strcmp(cc, "h264") == 0 || strcmp(cc, "H264") == 0);
    check_near("width", capture_width(r), w, 0);
    check_near("height", capture_height(r), h, 0);
    capture_frame f;
    double max_mean_abs = 0;
    long count = 0, index_ok = 1;
    int rc;
    while ((rc = capture_read(r, &f, &err)) == 1) {
        double sum = 0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                sum += fabs((double)f.gray[y * f.stride + x] - pattern(x, y, f.index));
        if (sum / (w * h) > max_mean_abs)
            max_mean_abs = sum / (w * h);
        index_ok &= f.index == count;
        count++;
    }
    check_true("read ends with 0", rc == 0);
    check_near("decoded frame count", (double)count, (double)n, 0);
    check_near("capture_frames_read", (double)capture_frames_read(r), (double)n, 0);
    check_true("frame indices in order", index_ok);
    check_below("mean |decoded - written| (DN) per frame", max_mean_abs, 1.5);
    capture_close(r);

    /* RGB input: decoded gray is the luminance of the colour. */
    snprintf(path, sizeof path, "%s/rgb.mov", dir);
    wr = capture_writer_open(path, w, h, 3, 30.0, &err);
    uint8_t *rgb = malloc((size_t)w * h * 3);
    for (int i = 0; i < w * h; i++) {
        rgb[3 * i] = 200, rgb[3 * i + 1] = 100, rgb[3 * i + 2] = 50; /* R, G, B */
    }
    for (int k = 0; k < 5; k++)
        capture_writer_write(wr, rgb, (size_t)w * 3, &err);
    capture_writer_close(wr, &err);
    r = capture_open(path, &err);
    check_true("rgb read", r && capture_read(r, &f, &err) == 1);
    /* Rec.601 luma: 0.299 R + 0.587 G + 0.114 B = 124.3 */
    if (r)
        check_near("rgb -> gray luminance", f.gray[(h / 2) * f.stride + w / 2], 124.3, 3.0);
    capture_close(r);
    free(rgb);
    free(img);
}

/* A frame with sensor-like noise (deterministic LCG) over the pattern. */
static void noisy_frame(uint8_t *img, int w, int h, long k)
{
    uint32_t state = 12345u + (uint32_t)k * 7919u;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            state = state * 1664525u + 1013904223u;
            int v = pattern(x + (int)k, y, 0) + (int)((state >> 24) % 9) - 4;
            img[y * w + x] = (uint8_t)v;
        }
}

/* Writes `n` noisy frames at `crf`; returns the file size (-1 on error). */
static long write_clip(const char *path, int w, int h, long n, int crf, const char *preset)
{
    core_error err;
    core_error_clear(&err);
    capture_write_options o = {crf, preset};
    capture_writer *wr = capture_writer_open_with(path, w, h, 1, 30.0, &o, &err);
    if (!wr) {
        printf("%s\n", err.message);
        return -1;
    }
    uint8_t *img = malloc((size_t)w * h);
    for (long k = 0; k < n; k++) {
        noisy_frame(img, w, h, k);
        capture_writer_write(wr, img, (size_t)w, &err);
    }
    free(img);
    if (capture_writer_close(wr, &err))
        return -1;
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* Mean |decoded - written| over the clip (DN); -1 on error. Also checks
 * the container's presentation times (k / 30 s). */
static double clip_error(const char *path, int w, int h, long n, double *max_time_error_s)
{
    core_error err;
    core_error_clear(&err);
    capture_reader *r = capture_open(path, &err);
    if (!r)
        return -1;
    uint8_t *img = malloc((size_t)w * h);
    capture_frame f;
    double sum = 0;
    long count = 0;
    *max_time_error_s = 0;
    while (capture_read(r, &f, &err) == 1) {
        noisy_frame(img, w, h, f.index);
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                sum += fabs((double)f.gray[y * f.stride + x] - img[y * w + x]);
        double dt = fabs(f.container_time_s - f.index / 30.0);
        if (!(dt <= *max_time_error_s))
            *max_time_error_s = dt;
        count++;
    }
    capture_close(r);
    free(img);
    return count == n ? sum / ((double)count * w * h) : -1;
}

/* x264 quality options: lower CRF, smaller error; CRF 0 is lossless; the
 * same frames give the same bytes; bad options are usage errors. */
static void test_video_quality(void)
{
    const int w = 160, h = 128;
    const long n = 30;
    char a[4200], b[4200], c[4200], z[4200];
    snprintf(a, sizeof a, "%s/crf23.mov", dir);
    snprintf(b, sizeof b, "%s/crf10.mov", dir);
    snprintf(c, sizeof c, "%s/crf10_again.mov", dir);
    snprintf(z, sizeof z, "%s/crf0.mov", dir);
    long size23 = write_clip(a, w, h, n, 23, "medium");
    long size10 = write_clip(b, w, h, n, 10, "medium");
    long size10b = write_clip(c, w, h, n, 10, "medium");
    long size0 = write_clip(z, w, h, n, 0, "ultrafast");
    check_true("clips written", size23 > 0 && size10 > 0 && size10b > 0 && size0 > 0);
    double t23, t10, t0;
    double e23 = clip_error(a, w, h, n, &t23), e10 = clip_error(b, w, h, n, &t10),
           e0 = clip_error(z, w, h, n, &t0);
    printf("  noisy clip: CRF 23 %ld bytes, mean error %.3f DN; CRF 10 %ld bytes, %.3f DN; "
           "CRF 0 %ld bytes, %.3f DN\n",
           size23, e23, size10, e10, size0, e0);
    check_true("CRF 10: larger file than CRF 23", size10 > size23);
    check_true("CRF 10: smaller error than CRF 23", e10 >= 0 && e23 > 0 && e10 < 0.8 * e23);
    check_near("CRF 0 (lossless, full-range luma): exact pixels", e0, 0, 0);
    check_below("container presentation time = k / 30 s (s)", fmax(t23, fmax(t10, t0)), 1e-9);
    check_true("same frames and options: byte-identical file", check_same_bytes(b, c));

    core_error err;
    core_error_clear(&err);
    capture_write_options bad = {52, "medium"};
    check_true("CRF 52: refused",
               capture_writer_open_with(a, w, h, 1, 30, &bad, &err) == NULL &&
                   err.status == CORE_EXIT_USAGE && strstr(err.message, "52"));
    core_error_clear(&err);
    bad = (capture_write_options){12, "quick"};
    check_true("unknown preset: refused, named",
               capture_writer_open_with(a, w, h, 1, 30, &bad, &err) == NULL &&
                   err.status == CORE_EXIT_USAGE && strstr(err.message, "quick"));
}

/* Overwrites `n` bytes at `frac` of the file's length with a pattern. */
static void damage(const char *path, double frac, long n)
{
    FILE *fp = fopen(path, "r+b");
    fseek(fp, 0, SEEK_END);
    long size = ftell(fp);
    fseek(fp, (long)(frac * size), SEEK_SET);
    for (long i = 0; i < n; i++)
        fputc((int)((i * 2654435761u) >> 13) & 0xff, fp);
    fclose(fp);
}

/* Reads `path` to the end; returns capture_read's last status, the frames
 * read and the message. */
static int read_all(const char *path, int allow_truncated, long *frames, core_error *err)
{
    capture_read_options o;
    capture_read_options_defaults(&o);
    o.allow_truncated = allow_truncated;
    capture_reader *r = capture_open_with(path, &o, err);
    if (!r)
        return -2;
    capture_frame f;
    int rc;
    while ((rc = capture_read(r, &f, err)) == 1)
        ;
    *frames = capture_frames_read(r);
    if (allow_truncated && rc == 0 && capture_truncation(r)[0])
        snprintf(err->message, sizeof err->message, "%s", capture_truncation(r));
    capture_close(r);
    return rc;
}

/* A decoding failure mid-file is not the end of the video (issue 19.6). */
static void test_damaged_video(void)
{
    const int w = 160, h = 128;
    const long n = 60;
    char path[4200];
    snprintf(path, sizeof path, "%s/damaged.mov", dir);
    check_true("clip written", write_clip(path, w, h, n, 18, "veryfast") > 0);
    core_error err;
    core_error_clear(&err);
    long frames = 0;
    check_true("intact: ends with 0 after every frame",
               read_all(path, 0, &frames, &err) == 0 && frames == n);
    damage(path, 0.5, 3000);
    core_error_clear(&err);
    int rc = read_all(path, 0, &frames, &err);
    printf("  damaged mid-file: status %d after %ld frames: %s\n", rc, frames, err.message);
    check_true("damaged: an error (-1), not the end", rc == -1);
    check_true("damaged: some frames before it", frames > 0 && frames < n);
    check_true("damaged: message names the video", strstr(err.message, "damaged.mov") != NULL);
    char at[64];
    snprintf(at, sizeof at, "frame %ld", frames);
    check_true("damaged: message names the failing frame", strstr(err.message, at) != NULL);
    core_error_clear(&err);
    long kept = 0;
    rc = read_all(path, 1, &kept, &err);
    check_true("allow_truncated: ends with 0", rc == 0);
    check_near("allow_truncated: the same frames before the failure", (double)kept,
               (double)frames, 0);
    check_true("allow_truncated: capture_truncation says where",
               strstr(err.message, at) != NULL);

    /* Cut short: the index (at the end of a .mov) is lost, so it cannot open. */
    snprintf(path, sizeof path, "%s/cut.mov", dir);
    write_clip(path, w, h, n, 18, "veryfast");
    struct stat st;
    stat(path, &st);
    check_true("cut in half", truncate(path, st.st_size / 2) == 0);
    core_error_clear(&err);
    check_true("cut: an error naming the video",
               read_all(path, 1, &frames, &err) == -2 && strstr(err.message, "cut.mov"));
}

/* FNV-1a over every frame's pixels, in order; -1 frames on error. */
static uint64_t hash_frames(const char *path, int threads, long *frames)
{
    core_error err;
    core_error_clear(&err);
    capture_read_options o;
    capture_read_options_defaults(&o);
    o.decoder_threads = threads;
    capture_reader *r = capture_open_with(path, &o, &err);
    uint64_t h = 1469598103934665603ull;
    *frames = -1;
    if (!r)
        return h;
    capture_frame f;
    while (capture_read(r, &f, &err) == 1)
        for (int y = 0; y < f.height; y++)
            for (int x = 0; x < f.width; x++)
                h = (h ^ f.gray[y * f.stride + x]) * 1099511628211ull;
    *frames = capture_frames_read(r);
    capture_close(r);
    return h;
}

/* The same hash with no read-ahead thread: FFmpeg's side called in turn. */
static uint64_t hash_frames_sequential(const char *path, long *frames)
{
    char msg[512];
    capture_av_info info;
    const capture_av_api *av = capture_av(msg, sizeof msg);
    capture_av_video *v = av ? av->video_open(path, 1, &info, msg, sizeof msg) : NULL;
    uint64_t h = 1469598103934665603ull;
    *frames = -1;
    if (!v)
        return h;
    uint8_t *buf = malloc((size_t)info.width * info.height);
    capture_av_frame_info fi;
    long n = 0;
    while (av->video_read_gray(v, buf, (size_t)info.width, &fi, msg, sizeof msg) == 1) {
        for (long i = 0; i < (long)info.width * info.height; i++)
            h = (h ^ buf[i]) * 1099511628211ull;
        n++;
    }
    av->video_close(v);
    free(buf);
    *frames = n;
    return h;
}

/* The decoding thread and FFmpeg's decoder threads change nothing in the
 * frames: byte-identical to decoding in turn on the caller's thread. */
static void test_read_ahead_identical(void)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/ahead.mov", dir);
    check_true("clip written", write_clip(path, 320, 256, 80, 20, "fast") > 0);
    long n0, n1, n2, n4;
    uint64_t h0 = hash_frames_sequential(path, &n0);
    uint64_t h1 = hash_frames(path, 1, &n1), h2 = hash_frames(path, 2, &n2),
             h4 = hash_frames(path, 0, &n4);
    check_true("every reader read the 80 frames", n0 == 80 && n1 == 80 && n2 == 80 && n4 == 80);
    check_true("read-ahead, 1 decoder thread = sequential, byte for byte", h1 == h0);
    check_true("read-ahead, 2 decoder threads = sequential", h2 == h0);
    check_true("read-ahead, FFmpeg's thread count = sequential", h4 == h0);
}

/* Writes `n` noisy frames from RGB (so limited-range YUV, as cameras
 * write it); 0 or -1. */
static int write_rgb_clip(const char *path, int w, int h, long n)
{
    core_error err;
    core_error_clear(&err);
    capture_writer *wr = capture_writer_open(path, w, h, 3, 30.0, &err);
    if (!wr)
        return -1;
    uint8_t *img = malloc((size_t)w * h), *rgb = malloc((size_t)w * h * 3);
    for (long k = 0; k < n; k++) {
        noisy_frame(img, w, h, k);
        for (int i = 0; i < w * h; i++)
            rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = img[i];
        capture_writer_write(wr, rgb, (size_t)w * 3, &err);
    }
    free(img);
    free(rgb);
    return capture_writer_close(wr, &err);
}

/* gray_on_demand: the gray of any rectangle (capture_frame_gray_rect) is
 * the whole-frame gray there, byte for byte, for limited-range video (no
 * whole gray handed over) and full-range video (the decoder's plane itself). */
static void check_on_demand(const char *path, int limited)
{
    core_error err;
    core_error_clear(&err);
    capture_read_options o;
    capture_read_options_defaults(&o);
    capture_reader *whole = capture_open(path, &err);
    o.gray_on_demand = 1;
    capture_reader *parts = capture_open_with(path, &o, &err);
    check_true("both readers open", whole && parts);
    if (!whole || !parts) {
        capture_close(whole);
        capture_close(parts);
        return;
    }
    int w = capture_width(whole), h = capture_height(whole);
    uint8_t *buf = malloc((size_t)w * h);
    capture_frame a, b;
    long frames = 0, differ = 0, shape_ok = 1;
    uint32_t state = 99;
    while (capture_read(whole, &a, &err) == 1 && capture_read(parts, &b, &err) == 1) {
        frames++;
        shape_ok &= a.luma_limited == limited && b.luma_limited == limited &&
                    (limited ? b.gray == NULL : b.gray == b.luma && a.gray == a.luma);
        capture_frame_gray_rect(&b, 0, 0, w, h, buf, (size_t)w);
        for (int y = 0; y < h; y++)
            differ += memcmp(buf + (size_t)y * w, a.gray + (size_t)y * a.stride, (size_t)w) != 0;
        for (int k = 0; k < 20; k++) { /* rectangles anywhere, down to one pixel */
            state = state * 1664525u + 1013904223u;
            int x0 = (int)(state >> 8) % w, y0 = (int)(state >> 16) % h;
            int rw = 1 + (int)(state >> 4) % (w - x0), rh = 1 + (int)(state >> 12) % (h - y0);
            capture_frame_gray_rect(&b, x0, y0, rw, rh, buf, (size_t)rw);
            for (int y = 0; y < rh; y++)
                differ += memcmp(buf + (size_t)y * rw, a.gray + (size_t)(y0 + y) * a.stride + x0,
                                 (size_t)rw) != 0;
        }
    }
    check_true(limited ? "limited range: luma_limited, no whole gray on demand"
                       : "full range: gray is the decoder's own luma plane (no copy)",
               shape_ok && frames == 30);
    check_true("gray on demand = whole-frame gray, every rectangle, byte for byte", differ == 0);
    free(buf);
    capture_close(whole);
    capture_close(parts);
}

static void test_gray_on_demand(void)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/limited.mov", dir);
    check_true("limited-range clip written", write_rgb_clip(path, 162, 130, 30) == 0);
    check_on_demand(path, 1);
    long n0, n1, n2;
    check_true("limited range: read-ahead = sequential, byte for byte",
               hash_frames(path, 0, &n0) == hash_frames_sequential(path, &n1) && n0 == 30 &&
                   n1 == 30 && hash_frames(path, 1, &n2) == hash_frames_sequential(path, &n1));
    snprintf(path, sizeof path, "%s/full.mov", dir);
    check_true("full-range clip written", write_clip(path, 160, 128, 30, 18, "veryfast") > 0);
    check_on_demand(path, 0);
}

static void test_image_sequence(void)
{
    core_error err;
    core_error_clear(&err);
    char path[4200];
    snprintf(path, sizeof path, "%s/frames", dir);
    mkdir(path, 0777);
    const int w = 32, h = 24;
    for (int k = 0; k < 4; k++) {
        snprintf(path, sizeof path, "%s/frames/%05d.pgm", dir, k);
        FILE *fp = fopen(path, "wb");
        fprintf(fp, "P5\n%d %d\n255\n", w, h);
        for (int i = 0; i < w * h; i++)
            fputc(10 * k + i % 7, fp);
        fclose(fp);
    }
    snprintf(path, sizeof path, "%s/frames/%%05d.pgm", dir);
    capture_reader *r = capture_open(path, &err);
    check_true("image sequence opens", r != NULL);
    if (!r) {
        printf("%s\n", err.message);
        return;
    }
    capture_frame f;
    long count = 0;
    int exact = 1;
    while (capture_read(r, &f, &err) == 1) {
        for (int i = 0; i < w * h; i++)
            exact &= f.gray[(i / w) * f.stride + i % w] == 10 * f.index + i % 7;
        count++;
    }
    check_near("image sequence frame count", (double)count, 4, 0);
    check_true("image sequence pixels exact (lossless)", exact);
    capture_close(r);
}

/* Limited-range luma to full range: every Y against the closed form
 * lround((Y - 16) 255 / 219) clamped to 0..255 (BT.601 levels), in a row
 * long enough for the vectorised loop and its scalar tail. */
static void test_stretch_luma(void)
{
    enum { N = 256 * 3 + 7 };
    uint8_t src[N], dst[N];
    for (int i = 0; i < N; i++)
        src[i] = (uint8_t)((i * 7) % 256); /* every value, in no particular order */
    capture_av_stretch_luma(src, dst, N);
    int wrong = 0;
    for (int i = 0; i < N; i++) {
        long want = lround((src[i] - 16) * 255.0 / 219.0);
        want = want < 0 ? 0 : want > 255 ? 255 : want;
        wrong += dst[i] != want;
    }
    check_true("limited-range luma stretched exactly as lround((Y - 16) 255 / 219), all Y",
               wrong == 0);
    const uint8_t levels[4] = {16, 235, 126, 0};
    uint8_t out[4];
    capture_av_stretch_luma(levels, out, 4);
    check_true("... black 16 -> 0, white 235 -> 255, 126 -> 128, 0 -> 0",
               out[0] == 0 && out[1] == 255 && out[2] == 128 && out[3] == 0);
}

int main(void)
{
    test_stretch_luma();
    snprintf(dir, sizeof dir, "/tmp/smalab_test_capture_video.%ld", (long)getpid());
    mkdir(dir, 0777);
    test_video_round_trip();
    test_video_quality();
    test_damaged_video();
    test_read_ahead_identical();
    test_gray_on_demand();
    test_image_sequence();
    check_remove_tree(dir);
    return check_exit_status();
}
