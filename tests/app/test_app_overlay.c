/* `smalab run --overlay` on a rendered unimorph sample: OUT/overlay.mp4
 * has every frame of the video at its size; at the rendered (true) marker
 * positions of a mid frame the marker rings are drawn; far from the beam
 * the video's pixels are unchanged; the same input gives the same bytes;
 * report.md names the file; a run without --overlay writes none; frames
 * past the end of the power log show the markers but no beam.
 *
 * capture_read returns 8-bit gray (OpenCV's BGR -> gray luma), so the
 * drawing is seen through its luma: the sky-blue ring (#56B4E9) has luma
 * 0.299*86 + 0.587*180 + 0.114*233 = 158, far above the dark background
 * around a marker, and the video pixel the test compares against is the
 * same pixel of the recording.
 * usage: test_app_overlay PATH/TO/smalab */
#include "capture.h"
#include "check.h"
#include "core.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

static const char *smalab;
static char base[] = "/tmp/smalab-app-overlay-XXXXXX";

#define RING_LUMA 158.0 /* the sky-blue ring's luma (see above) */
#define RING_RADIUS_PX 6.0
#define BEAM_LUMA 119.0 /* the vermillion beam (#D55E00): 0.299*213 + 0.587*94 */

static int sh(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s 2>>%s/stderr.txt", smalab, args, base);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* Every frame of `path`, gray, concatenated (the sample is 320x256x200:
 * 16 MB). Returns the frame count, -1 when it cannot be read. */
static long read_all(const char *path, unsigned char **frames, int *w, int *h)
{
    core_error err;
    core_error_clear(&err);
    capture_reader *rd = capture_open(path, &err);
    if (!rd) {
        fprintf(stderr, "%s\n", err.message);
        return -1;
    }
    *w = capture_width(rd);
    *h = capture_height(rd);
    size_t size = (size_t)*w * *h, cap = 0;
    long n = 0;
    *frames = NULL;
    capture_frame f;
    int rc;
    while ((rc = capture_read(rd, &f, &err)) == 1) {
        if ((size_t)(n + 1) > cap) {
            cap = cap ? 2 * cap : 64;
            *frames = realloc(*frames, cap * size);
        }
        for (int y = 0; y < f.height; y++)
            memcpy(*frames + (size_t)n * size + (size_t)y * *w, f.gray + (size_t)y * f.stride,
                   (size_t)*w);
        n++;
    }
    capture_close(rd);
    return rc < 0 ? -1 : n;
}

/* The true marker positions of frame k from truth.json; returns how many. */
static size_t truth_markers(const cJSON *truth, int k, double *x, double *y, size_t cap)
{
    const cJSON *fr = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(truth, "frames"), k);
    const cJSON *xs = cJSON_GetObjectItemCaseSensitive(fr, "x_px");
    const cJSON *ys = cJSON_GetObjectItemCaseSensitive(fr, "y_px");
    size_t n = 0;
    for (; n < cap && n < (size_t)cJSON_GetArraySize(xs); n++) {
        x[n] = cJSON_GetArrayItem(xs, (int)n)->valuedouble;
        y[n] = cJSON_GetArrayItem(ys, (int)n)->valuedouble;
    }
    return n;
}

/* The brightest pixel within `r` px (a square) of (x, y): the shapes are
 * 2 px wide and drawn where the tracker (rings) or the model (beam) put
 * them, which is near, not at, the truth. NaN at the border. */
static double luma_near(const unsigned char *img, int w, int h, double x, double y, int r)
{
    int xi = (int)lround(x), yi = (int)lround(y);
    if (xi < r || yi < r || xi >= w - r || yi >= h - r)
        return NAN;
    unsigned best = 0;
    for (int dy = -r; dy <= r; dy++)
        for (int dx = -r; dx <= r; dx++)
            best = img[(size_t)(yi + dy) * w + xi + dx] > best
                       ? img[(size_t)(yi + dy) * w + xi + dx]
                       : best;
    return best;
}

/* Distance from (x, y) to the polyline through the n markers. */
static double distance_to_beam(const double *mx, const double *my, size_t n, double x, double y)
{
    double best = INFINITY;
    for (size_t i = 0; i + 1 < n; i++) {
        double dx = mx[i + 1] - mx[i], dy = my[i + 1] - my[i];
        double t = ((x - mx[i]) * dx + (y - my[i]) * dy) / (dx * dx + dy * dy);
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        best = fmin(best, hypot(x - mx[i] - t * dx, y - my[i] - t * dy));
    }
    return best;
}

/* On each marker's ring, on both sides across the beam (the beam line runs
 * through the marker along the chain), the overlay shows the ring's luma
 * while the video there is dark background. */
static void check_rings(const unsigned char *ov, const unsigned char *video, int w, int h,
                        const double *mx, const double *my, size_t n)
{
    int drawn = 0, samples = 0;
    double worst = 0;
    for (size_t j = 0; j < n; j++) {
        size_t a = j > 0 ? j - 1 : j, b = j + 1 < n ? j + 1 : j;
        double dx = mx[b] - mx[a], dy = my[b] - my[a], len = hypot(dx, dy);
        for (int side = -1; side <= 1; side += 2) {
            double x = mx[j] - side * dy / len * RING_RADIUS_PX;
            double y = my[j] + side * dx / len * RING_RADIUS_PX;
            double o = luma_near(ov, w, h, x, y, 1), v = luma_near(video, w, h, x, y, 1);
            if (isnan(o))
                continue;
            samples++;
            worst = fmax(worst, fabs(o - RING_LUMA));
            drawn += fabs(o - RING_LUMA) < 25 && v < RING_LUMA - 60;
        }
    }
    char label[256];
    snprintf(label, sizeof label,
             "ring luma ~%.0f on %d of %d ring samples at the true markers (worst off by %.0f)",
             RING_LUMA, drawn, samples, worst);
    check_true(label, samples == 2 * (int)n && drawn == samples);
}

/* Halfway between neighbouring true markers (outside their rings) the
 * model's beam line, where drawn, is brighter than the gray beam strip of
 * the video there (at most ~98). The model is within ~1 mm (2 px here) of
 * the truth: a 5x5 block. Returns the midpoints showing the line; `*samples`
 * the midpoints inside the frame. */
static int beam_midpoints_drawn(const unsigned char *ov, const unsigned char *video, int w,
                                int h, const double *mx, const double *my, size_t n,
                                int *samples, double *worst)
{
    int drawn = 0;
    *samples = 0;
    *worst = 0;
    for (size_t j = 0; j + 1 < n; j++) {
        double x = (mx[j] + mx[j + 1]) / 2, y = (my[j] + my[j + 1]) / 2;
        double o = luma_near(ov, w, h, x, y, 2), v = luma_near(video, w, h, x, y, 2);
        if (isnan(o))
            continue;
        (*samples)++;
        *worst = fmax(*worst, fabs(o - BEAM_LUMA));
        /* the 2 px line's brightest pixel through H.264: 122-135 measured */
        drawn += fabs(o - BEAM_LUMA) < 20 && o - v > 15;
    }
    return drawn;
}

static void check_beam(const unsigned char *ov, const unsigned char *video, int w, int h,
                       const double *mx, const double *my, size_t n, int want_drawn,
                       const char *which)
{
    int samples;
    double worst;
    int drawn = beam_midpoints_drawn(ov, video, w, h, mx, my, n, &samples, &worst);
    char label[256];
    snprintf(label, sizeof label,
             "%s: beam luma ~%.0f on %d of %d midpoints between true markers (want %s; worst "
             "off by %.0f)",
             which, BEAM_LUMA, drawn, samples, want_drawn ? "all" : "none", worst);
    check_true(label, samples == (int)n - 1 && drawn == (want_drawn ? samples : 0));
}

/* Over the pixels more than 15 px from the beam: the mean |a - b| and the
 * fraction that differ by more than 40 (where a shape was drawn). */
static double far_difference(const unsigned char *a, const unsigned char *b, int w, int h,
                             const double *mx, const double *my, size_t n, long *count,
                             double *fraction_changed)
{
    double sum = 0;
    long changed = 0;
    *count = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            if (distance_to_beam(mx, my, n, x, y) < 15)
                continue;
            double d = fabs((double)a[(size_t)y * w + x] - b[(size_t)y * w + x]);
            sum += d;
            changed += d > 40;
            (*count)++;
        }
    *fraction_changed = *count ? (double)changed / *count : 1;
    return *count ? sum / *count : INFINITY;
}

/* The reference for "unchanged": the video's own frames written as RGB
 * (R = G = B = gray) through the same H.264 writer, with nothing drawn. */
static long reencode(const char *path, const unsigned char *frames, long n, int w, int h,
                     unsigned char **out, int *ow, int *oh)
{
    core_error err;
    core_error_clear(&err);
    capture_writer *wr = capture_writer_open(path, w, h, 3, 50, &err);
    unsigned char *rgb = malloc((size_t)w * h * 3);
    int rc = wr && rgb ? 0 : -1;
    for (long k = 0; rc == 0 && k < n; k++) {
        const unsigned char *g = frames + (size_t)k * w * h;
        for (size_t i = 0; i < (size_t)w * h; i++)
            rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g[i];
        rc = capture_writer_write(wr, rgb, (size_t)w * 3, &err);
    }
    if (rc == 0) {
        rc = capture_writer_close(wr, &err);
        wr = NULL;
    }
    capture_writer_abort(wr);
    free(rgb);
    if (rc) {
        fprintf(stderr, "%s\n", err.message);
        return -1;
    }
    return read_all(path, out, ow, oh);
}

/* Far from the beam the overlay is the video: it differs from it no more
 * than the undrawn re-encoding does (both are a second H.264 generation),
 * and it differs from that re-encoding almost nowhere by a drawn shape's
 * contrast. */
static void check_untouched(const unsigned char *ov, const unsigned char *video,
                            const unsigned char *plain, int w, int h, const double *mx,
                            const double *my, size_t n)
{
    long count;
    double changed, unused;
    double d_ov = far_difference(ov, video, w, h, mx, my, n, &count, &unused);
    double d_plain = far_difference(plain, video, w, h, mx, my, n, &count, &unused);
    far_difference(ov, plain, w, h, mx, my, n, &count, &changed);
    char label[200];
    snprintf(label, sizeof label,
             "far from the beam (%ld px) overlay vs video mean |diff| (re-encoded without "
             "drawing: %.3f)",
             count, d_plain);
    check_true("most of the frame is far from the beam", count > w * h / 2);
    check_below(label, d_ov, d_plain + 0.15);
    check_below("far from the beam, fraction of px the overlay changes by > 40 levels", changed,
                1e-4);
}

static int file_contains(const char *path, const char *needle)
{
    FILE *fp = fopen(path, "r");
    if (!fp)
        return 0;
    char line[4096];
    int found = 0;
    while (!found && fgets(line, sizeof line, fp))
        found = strstr(line, needle) != NULL;
    fclose(fp);
    return found;
}

/* Keeps the header and the first `n_keep` samples of an N6705 CSV log. */
static int truncate_csv_log(const char *path, long n_keep)
{
    char tmp[4300];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *in = fopen(path, "r"), *out = fopen(tmp, "w");
    int in_data = 0;
    long kept = 0;
    char line[4096];
    while (in && out && fgets(line, sizeof line, in)) {
        if (in_data && kept++ >= n_keep)
            break;
        fputs(line, out);
        in_data |= !strncmp(line, "Sample,", 7);
    }
    int ok = in && out && in_data;
    if (in)
        fclose(in);
    if (out)
        ok &= fclose(out) == 0;
    return ok && rename(tmp, path) == 0 ? 0 : -1;
}

/* A recording's video and its overlay, every frame decoded. */
typedef struct decoded_pair {
    unsigned char *ov, *vid;
    long n_ov, n_vid; /* frames; -1 when unreadable */
    int ow, oh, vw, vh;
} decoded_pair;

/* BASE/rec/truth.json (NULL with a failed check when unreadable). */
static cJSON *read_truth(const char *rec)
{
    char path[4200];
    core_error err;
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/%s/truth.json", base, rec);
    cJSON *truth = core_json_read(path, &err);
    check_true("truth.json reads", truth != NULL);
    return truth;
}

/* Decodes BASE/rec's video and BASE/out/overlay.mp4; 1 when both have the
 * same frame count (> 0) and size. */
static int read_pair(const char *rec, const char *out, const cJSON *truth, decoded_pair *p)
{
    char path[4200], video[4200];
    snprintf(video, sizeof video, "%s/%s/%s", base, rec,
             cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(truth, "video")));
    snprintf(path, sizeof path, "%s/%s/overlay.mp4", base, out);
    memset(p, 0, sizeof *p);
    p->n_ov = read_all(path, &p->ov, &p->ow, &p->oh);
    p->n_vid = read_all(video, &p->vid, &p->vw, &p->vh);
    check_true("the video decodes", p->n_vid > 0);
    check_near("overlay frames = video frames", (double)p->n_ov, (double)p->n_vid, 0);
    check_near("overlay width, px", p->ow, p->vw, 0);
    check_near("overlay height, px", p->oh, p->vh, 0);
    return p->n_vid > 0 && p->n_ov == p->n_vid && p->ow == p->vw && p->oh == p->vh;
}

static void pair_free(decoded_pair *p)
{
    free(p->ov);
    free(p->vid);
}

/* The whole video inside the power log: at the mid frame the rings and the
 * beam are drawn and the rest is the video. */
static void check_mid_frame(void)
{
    cJSON *truth = read_truth("rec");
    decoded_pair p = {0};
    if (!truth || !read_pair("rec", "out", truth, &p)) {
        pair_free(&p);
        cJSON_Delete(truth);
        return;
    }
    int k = (int)(p.n_vid / 2), w = p.vw, h = p.vh;
    size_t size = (size_t)w * h;
    const unsigned char *o = p.ov + k * size, *v = p.vid + k * size;
    double mx[64], my[64];
    size_t n = truth_markers(truth, k, mx, my, 64);
    unsigned char *plain = NULL;
    int pw = 0, ph = 0;
    char path[4200];
    snprintf(path, sizeof path, "%s/plain.mp4", base);
    long n_plain = reencode(path, p.vid, p.n_vid, w, h, &plain, &pw, &ph);
    check_true("the re-encoded reference decodes", n_plain == p.n_vid && pw == w && ph == h);
    if (check_true("truth has markers at the mid frame", n >= 2)) {
        check_rings(o, v, w, h, mx, my, n);
        check_beam(o, v, w, h, mx, my, n, 1, "mid frame");
        if (n_plain == p.n_vid)
            check_untouched(o, v, plain + k * size, w, h, mx, my, n);
    }
    free(plain);
    pair_free(&p);
    cJSON_Delete(truth);
}

/* The power log ends 3 s into the 4 s video: a frame past its end shows the
 * markers and no beam; a frame inside still shows the beam. */
static void check_log_ends_early(void)
{
    char args[4096], path[4200];
    snprintf(args, sizeof args,
             "sample unimorph-step --size 320x256 --fps 50 --duration 4 --log n6705-csv -o "
             "%s/short",
             base);
    check_true("smalab sample --log n6705-csv writes the recording", sh(args) == 0);
    cJSON *truth = read_truth("short");
    if (!truth)
        return;
    double offset_s = cJSON_GetObjectItemCaseSensitive(truth, "offset_s")->valuedouble;
    double dt = cJSON_GetObjectItemCaseSensitive(truth, "log_sample_interval_s")->valuedouble;
    snprintf(path, sizeof path, "%s/short/datalog.csv", base);
    check_true("the log is cut at video time 3 s",
               truncate_csv_log(path, lround((offset_s + 3.0) / dt)) == 0);
    snprintf(args, sizeof args, "run %s/short --overlay -o %s/short-out", base, base);
    check_true("short: smalab run --overlay exits 0", sh(args) == 0);
    decoded_pair p = {0};
    if (read_pair("short", "short-out", truth, &p) && p.n_vid == 200) {
        size_t size = (size_t)p.vw * p.vh;
        const int frames[2] = {100, 175}; /* video time 2.0 s (in the log), 3.5 s (past it) */
        for (int i = 0; i < 2; i++) {
            double mx[64], my[64];
            size_t n = truth_markers(truth, frames[i], mx, my, 64);
            const unsigned char *o = p.ov + frames[i] * size, *v = p.vid + frames[i] * size;
            check_rings(o, v, p.vw, p.vh, mx, my, n);
            check_beam(o, v, p.vw, p.vh, mx, my, n, i == 0,
                       i == 0 ? "frame 100 (in the log)" : "frame 175 (past the log)");
        }
    }
    pair_free(&p);
    cJSON_Delete(truth);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s PATH/TO/smalab\n", argv[0]);
        return 2;
    }
    smalab = argv[1];
    if (!mkdtemp(base))
        return 1;
    char args[4096], path[4200], again[4200];
    snprintf(args, sizeof args,
             "sample unimorph-step --size 320x256 --fps 50 --duration 4 -o %s/rec", base);
    check_true("smalab sample writes the recording", sh(args) == 0);
    snprintf(args, sizeof args, "run %s/rec --overlay -o %s/out", base, base);
    check_true("smalab run --overlay exits 0", sh(args) == 0);
    check_mid_frame();

    snprintf(path, sizeof path, "%s/out/report.md", base);
    check_true("report.md names overlay.mp4", file_contains(path, "overlay.mp4"));
    snprintf(args, sizeof args, "run %s/rec --overlay -o %s/again", base, base);
    check_true("a second smalab run --overlay exits 0", sh(args) == 0);
    snprintf(path, sizeof path, "%s/out/overlay.mp4", base);
    snprintf(again, sizeof again, "%s/again/overlay.mp4", base);
    check_true("same input -> byte-identical overlay.mp4", check_same_bytes(path, again));
    snprintf(args, sizeof args, "run %s/rec -o %s/plain", base, base);
    check_true("smalab run without --overlay exits 0", sh(args) == 0);
    snprintf(path, sizeof path, "%s/plain/overlay.mp4", base);
    check_true("without --overlay no overlay.mp4", !exists(path));
    snprintf(path, sizeof path, "%s/plain/report.md", base);
    check_true("without --overlay report.md does not name it", !file_contains(path, "overlay.mp4"));

    check_log_ends_early();

    snprintf(args, sizeof args, "rm -rf %s", base);
    if (system(args) != 0)
        fprintf(stderr, "could not remove %s\n", base);
    return check_exit_status();
}
