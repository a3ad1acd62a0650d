/* Tests of capture/: the sidecar (both firmware schemas, round trip), the
 * frame clock, and H.264 writing read back through the decoder. */
#include "av.h" /* capture-internal: the sequential reference */
#include "capture.h"
#include "check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[4096];

/* Older firmware: one `Frame Rate:`. */
static const char OLD_SCHEMA[] =
    "Camera:\tSC1\t\n"
    "Serial number:\t1234\t\n"
    "\n"
    "Horizontal:\t1280\tpixels\n"
    "Vertical:\t1024\tpixels\n"
    "Frame Rate:\t500\tfps\n"
    "Shutter:\t1/1000\t\n"
    "Frame count:\t2500\tframes\n"
    "Pre-trigger frames:\t100\tframes\n"
    "Trigger delay:\t0\tus\n"
    "\n"
    "Date:\t2020-09-01 16:19:49\t\n";

/* Newer firmware, CRLF, three rate segments with durations. */
static const char NEW_SCHEMA[] =
    "Camera:\tSC2+\t\r\n"
    "\r\n"
    "Horizontal:\t640\tpixels\r\n"
    "Vertical:\t512\tpixels\r\n"
    "Pre-trigger Frame Rate:\t100\tfps\r\n"
    "Pre-trigger Duration:\t2\ts\r\n"
    "Post-trigger 1 Frame Rate:\t1000\tfps\r\n"
    "Post-trigger 1 Duration:\t0.5\ts\r\n"
    "Post-trigger 2 Frame Rate:\t200\tfps\r\n"
    "Post-trigger 2 Duration:\t3\ts\r\n"
    "Shutter:\t1/2000\t\r\n"
    "Frame count:\t1300\tframes\r\n"
    "Sensor gain:\t2.0\tx\r\n";

static void test_old_schema(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    check_true("old schema parses",
               capture_sidecar_parse(OLD_SCHEMA, strlen(OLD_SCHEMA), "old.txt", &sc, &err) == 0);
    check_near("old: entries kept (unknown labels too)", (double)sc.n, 10, 0);
    const capture_sidecar_entry *e = capture_sidecar_find(&sc, "camera:");
    check_true("old: unknown label kept", e && strcmp(e->value, "SC1") == 0);
    e = capture_sidecar_find(&sc, "Date");
    check_true("old: value with colons kept whole", e && strcmp(e->value, "2020-09-01 16:19:49") == 0);
    check_near("old: Date line number", e ? (double)e->line : 0, 12, 0);
    check_near("old: groups", e ? e->group : -1, 2, 0);
    e = capture_sidecar_find(&sc, "Frame Rate");
    check_true("old: unit", e && strcmp(e->unit, "fps") == 0);
    capture_clock clk;
    check_true("old: clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("old: one segment", (double)clk.n_segments, 1, 0);
    check_near("old: shutter 1/1000 s", clk.shutter_s, 1e-3, 1e-15);
    check_near("old: frame count", (double)clk.frame_count, 2500, 0);
    check_near("old: width", clk.width, 1280, 0);
    check_near("old: height", clk.height, 1024, 0);
    check_near("old: t(1234) = 1234/500", capture_clock_time(&clk, 1234), 1234.0 / 500, 1e-12);
    check_near("old: frame(t) inverse", capture_clock_frame(&clk, 2.468), 1234, 1e-9);
    char warning[8192];
    check_true("count agrees: no warning",
               capture_clock_check_count(&clk, 2500, "v.mov", warning, sizeof warning) == 0);
    check_true("count differs: warning",
               capture_clock_check_count(&clk, 2499, "v.mov", warning, sizeof warning) == 1);
    check_true("warning names both numbers",
               strstr(warning, "2500") && strstr(warning, "2499") && strstr(warning, "v.mov"));
    capture_sidecar_free(&sc);
}

static void test_new_schema(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    check_true("new schema parses (CRLF)",
               capture_sidecar_parse(NEW_SCHEMA, strlen(NEW_SCHEMA), "new.txt", &sc, &err) == 0);
    const capture_sidecar_entry *e = capture_sidecar_find(&sc, "Sensor gain");
    check_true("new: unknown label kept, no CR in unit", e && strcmp(e->unit, "x") == 0);
    capture_clock clk;
    check_true("new: clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("new: three segments", (double)clk.n_segments, 3, 0);
    check_near("new: segment 1 starts at frame 200", (double)clk.segments[1].first_frame, 200, 0);
    check_near("new: segment 2 starts at frame 700", (double)clk.segments[2].first_frame, 700, 0);
    check_near("new: shutter", clk.shutter_s, 0.0005, 1e-15);
    /* Independent reference: segment-wise k / fps with the earlier segments' durations. */
    check_near("new: t(150) pre-trigger", capture_clock_time(&clk, 150), 1.5, 1e-12);
    check_near("new: t(200) = 2 s", capture_clock_time(&clk, 200), 2.0, 1e-12);
    check_near("new: t(450) = 2 + 250/1000", capture_clock_time(&clk, 450), 2.25, 1e-12);
    check_near("new: t(900) = 2.5 + 200/200", capture_clock_time(&clk, 900), 3.5, 1e-12);
    check_near("new: fps at 450", capture_clock_fps(&clk, 450), 1000, 0);
    check_near("new: fps at 1299", capture_clock_fps(&clk, 1299), 200, 0);
    check_near("new: frame(2.25)", capture_clock_frame(&clk, 2.25), 450, 1e-9);
    check_near("new: frame(3.5)", capture_clock_frame(&clk, 3.5), 900, 1e-9);
    capture_sidecar_free(&sc);

    /* A zero-duration segment is dropped. */
    const char zero[] = "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t0\ts\n"
                        "Post-trigger 1 Frame Rate:\t250\tfps\n";
    check_true("zero-duration parse",
               capture_sidecar_parse(zero, strlen(zero), "z.txt", &sc, &err) == 0);
    check_true("zero-duration clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("zero-duration: one segment", (double)clk.n_segments, 1, 0);
    check_near("zero-duration: t(25) at 250 fps", capture_clock_time(&clk, 25), 0.1, 1e-12);
    capture_sidecar_free(&sc);

    /* Space-separated values with units, a heading line without a colon. */
    const char spaced[] = "Metadata\nFrame Rate: 250 fps\nShutter: 500 us\nNotes: a b c\n";
    check_true("space-separated parse",
               capture_sidecar_parse(spaced, strlen(spaced), "sp.txt", &sc, &err) == 0);
    check_true("space-separated clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("space-separated rate", capture_clock_fps(&clk, 0), 250, 0);
    check_near("shutter 500 us", clk.shutter_s, 500e-6, 1e-15);
    const capture_sidecar_entry *notes = capture_sidecar_find(&sc, "Notes");
    check_true("text value kept whole", notes && strcmp(notes->value, "a b c") == 0 && !notes->unit[0]);
    check_true("heading kept as a label", capture_sidecar_find(&sc, "Metadata") != NULL);
    capture_sidecar_free(&sc);

    const char none[] = "Camera:\tSC1\nShutter:\t1/500\n";
    capture_sidecar_parse(none, strlen(none), "none.txt", &sc, &err);
    check_true("no rate: error", capture_clock_from_sidecar(&sc, &clk, &err) != 0);
    check_true("no rate: message names file", strstr(err.message, "none.txt") != NULL);
    capture_sidecar_free(&sc);

    core_error_clear(&err);
    const char bad[] = "Frame Rate:\tfast\tfps\n";
    capture_sidecar_parse(bad, strlen(bad), "bad.txt", &sc, &err);
    check_true("bad rate: error", capture_clock_from_sidecar(&sc, &clk, &err) != 0);
    check_true("bad rate: names file:line", strstr(err.message, "bad.txt:1") != NULL);
    capture_sidecar_free(&sc);
}

static void test_round_trip(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    capture_sidecar_init(&sc);
    capture_sidecar_add(&sc, 0, "Camera", "SC1", "", &err);
    capture_sidecar_add(&sc, 1, "Frame Rate", "250", "fps", &err);
    capture_sidecar_add(&sc, 1, "Shutter", "1/500", "", &err);
    capture_sidecar_add(&sc, 1, "Frame count", "77", "frames", &err);
    capture_sidecar_add(&sc, 2, "Notes", "left: clamp", "", &err);
    char path[4200];
    snprintf(path, sizeof path, "%s/rt.txt", dir);
    check_true("sidecar write", capture_sidecar_write(&sc, path, &err) == 0);
    capture_sidecar back;
    check_true("sidecar read back", capture_sidecar_read(path, &back, &err) == 0);
    check_near("round trip: count", (double)back.n, (double)sc.n, 0);
    int same = back.n == sc.n;
    for (size_t i = 0; same && i < sc.n; i++)
        same = strcmp(sc.entries[i].label, back.entries[i].label) == 0 &&
               strcmp(sc.entries[i].value, back.entries[i].value) == 0 &&
               strcmp(sc.entries[i].unit, back.entries[i].unit) == 0 &&
               sc.entries[i].group == back.entries[i].group;
    check_true("round trip: labels, values, units, groups", same);
    FILE *fp = fopen(path, "rb");
    char text[512] = "";
    size_t n = fread(text, 1, sizeof text - 1, fp);
    fclose(fp);
    text[n] = '\0';
    check_true("written layout is Label:\\tvalue\\tunit with blank lines between groups",
               strcmp(text, "Camera:\tSC1\n\nFrame Rate:\t250\tfps\nShutter:\t1/500\n"
                            "Frame count:\t77\tframes\n\nNotes:\tleft: clamp\n") == 0);
    capture_sidecar_free(&sc);
    capture_sidecar_free(&back);
}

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

/* One sidecar text that the clock must refuse, with a message naming
 * `where` (file:line) and `what` (the value or the limit). */
static void check_refused(const char *name, const char *text, const char *where, const char *what)
{
    capture_sidecar sc;
    capture_clock clk;
    core_error err;
    core_error_clear(&err);
    int parsed = capture_sidecar_parse(text, strlen(text), "imp.txt", &sc, &err) == 0;
    int refused = parsed && capture_clock_from_sidecar(&sc, &clk, &err) != 0;
    check_true(name, refused && strstr(err.message, where) && strstr(err.message, what));
    printf("  (message: %s)\n", err.message);
    capture_sidecar_free(&sc);
}

/* Implausible or self-contradicting sidecars (issue 19 items 4, 5, 11). */
static void test_implausible(void)
{
    check_refused("rate 1e9 refused", "Frame Rate:\t1e9\tfps\n", "imp.txt:1", "1e+07");
    check_refused("rate 1e300 refused", "Frame Rate:\t1e300\tfps\n", "imp.txt:1", "1e+300");
    check_refused("rate 1e-6 refused", "Frame Rate:\t1e-6\tfps\n", "imp.txt:1", "0.1 to");
    check_refused("shutter 10 s refused", "Frame Rate:\t100\tfps\nShutter:\t10\ts\n",
                  "imp.txt:2", "0.01 s");
    check_refused("multi-rate shutter beyond the fastest interval",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\nShutter:\t1/500\n",
                  "imp.txt:4", "0.001 s");
    check_refused("missing post-trigger rate",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Duration:\t2\ts\n",
                  "imp.txt:3", "without a Post-trigger 1 Frame Rate");
    check_refused("pre-trigger only", "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n",
                  "imp.txt:1", "Post-trigger 1 Frame Rate");
    check_refused("single rate beside multi-rate lines",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\nFrame Rate:\t500\tfps\n",
                  "imp.txt:4", "contradicts");
    check_refused("pre-trigger duration 1e300",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1e300\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\n",
                  "imp.txt:2", "86400");
    check_refused("frame count 1e30", "Frame Rate:\t100\tfps\nFrame count:\t1e30\n",
                  "imp.txt:2", "1000000000000");
    check_refused("horizontal 1e30", "Horizontal:\t1e30\nFrame Rate:\t100\tfps\n",
                  "imp.txt:1", "65536");
    check_refused("vertical -4", "Vertical:\t-4\nFrame Rate:\t100\tfps\n", "imp.txt:1", "65536");

    /* Agreeing single and multi-rate lines, and limits reached exactly, pass. */
    const char ok[] = "Post-trigger 1 Frame Rate:\t1e7\tfps\nFrame Rate:\t1e7\tfps\n"
                      "Shutter:\t0.1\tus\nHorizontal:\t65536\n";
    capture_sidecar sc;
    capture_clock clk;
    core_error err;
    core_error_clear(&err);
    capture_sidecar_parse(ok, strlen(ok), "ok.txt", &sc, &err);
    check_true("limits reached exactly: accepted", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("limits: width", clk.width, 65536, 0);
    capture_sidecar_free(&sc);
    check_true("capture_fps 1e9 refused", capture_clock_constant(1e9, &clk, &err) != 0 &&
                                              err.status == CORE_EXIT_USAGE);
}

static void test_errors(void)
{
    core_error err;
    core_error_clear(&err);
    char path[4200];
    snprintf(path, sizeof path, "%s/missing.mov", dir);
    check_true("missing video: NULL", capture_open(path, &err) == NULL);
    check_true("missing video: message names file", strstr(err.message, "missing.mov") != NULL);
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/garbage.mov", dir);
    FILE *fp = fopen(path, "wb");
    for (int i = 0; i < 5000; i++)
        fputc((i * 7919) & 0xff, fp);
    fclose(fp);
    check_true("garbage video: NULL", capture_open(path, &err) == NULL);
    check_true("garbage video: message names file", strstr(err.message, "garbage.mov") != NULL);
    printf("  (message: %s)\n", err.message);

    capture_clock clk;
    core_error_clear(&err);
    check_true("no sidecar, no fps: error",
               capture_clock_for_video(path, 0, &clk, &err) != 0 && err.status == CORE_EXIT_USAGE);
    check_true("no sidecar: names capture_fps", strstr(err.message, "capture_fps") != NULL);
    core_error_clear(&err);
    check_true("no sidecar, manifest fps",
               capture_clock_for_video(path, 120, &clk, &err) == 0 &&
                   capture_clock_time(&clk, 60) == 0.5);
    snprintf(path, sizeof path, "%s/garbage.txt", dir);
    fp = fopen(path, "w");
    fputs("Frame Rate:\t400\tfps\n", fp);
    fclose(fp);
    snprintf(path, sizeof path, "%s/garbage.mov", dir);
    check_true("sidecar found next to the video, beats capture_fps",
               capture_clock_for_video(path, 120, &clk, &err) == 0 &&
                   capture_clock_fps(&clk, 0) == 400);
    char side[4200];
    capture_sidecar_path("a/b.c/slomo_1.mov", side, sizeof side);
    check_true("sidecar path", strcmp(side, "a/b.c/slomo_1.txt") == 0);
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
    snprintf(dir, sizeof dir, "/tmp/smalab_test_capture.%ld", (long)getpid());
    mkdir(dir, 0777);
    test_old_schema();
    test_new_schema();
    test_round_trip();
    test_video_round_trip();
    test_video_quality();
    test_damaged_video();
    test_read_ahead_identical();
    test_gray_on_demand();
    test_image_sequence();
    test_errors();
    test_implausible();
    char cmd[4200 + 16];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
    return check_exit_status();
}
