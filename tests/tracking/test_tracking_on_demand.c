/* Tracking a limited-range H.264 video (as cameras write it) with its gray
 * made on demand (capture's gray_on_demand + tracking_feed_pixels: the
 * tracker stretches only the tiles it reads) against the same video's
 * whole-frame gray (tracking_feed): the tracks, their quality and the
 * calibration must be the same bit for bit, through the AprilTag search,
 * the chain search, a glint, a marker hidden and re-acquired, every marker
 * lost and the chain searched afresh, and the curl's fast motion. The
 * tile buffer starts every frame as 255s, so a pixel read but never asked
 * for changes the tracks. Once the markers are followed, only a small part
 * of each frame may be made. */
#include "capture.h"
#include "check.h"
#include "render.h"
#include "track_internal.h" /* the tile buffer's poison, for this test */
#include "tracking.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define W 640
#define H 512
#define N_MARKERS 11
#define N_FRAMES 90

static const double MARKERS_MM[N_MARKERS] = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};

/* A beam at rest, then bending from straight to a 150° curl and back, a tag, a
 * flickering glint by the clamp, marker 6 hidden in frames 30-34 and
 * every marker gone in frames 50-84 (past lost_frames_max). */
static int hidden(int f, int j)
{
    return (j == 6 && f >= 30 && f < 35) || (f >= 50 && f < 84);
}

static int write_video(const char *path)
{
    core_error err;
    core_error_clear(&err);
    capture_writer *w = capture_writer_open(path, W, H, 3, 30, &err);
    if (!w) {
        printf("writer: %s\n", err.message);
        return -1;
    }
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *gray = malloc(W * H), *rgb = malloc(3 * W * H);
    render_rng rng = {7};
    int rc = 0;
    for (int f = 0; f < N_FRAMES && rc == 0; f++) {
        render_background(&c, 40);
        render_tag(&c, 3, 40, 380, 20.0 / (8 * 0.2), 200, 25);
        if (f % 3)
            render_disc(&c, 80 - 14, 100 + 12, 2.0, 0.8, 120 + 40 * (f % 2));
        double u = f < 12 ? 0 : (double)(f - 12) / (N_FRAMES - 12); /* at rest, then move */
        double kappa = 150.0 * M_PI / 180.0 / 100.0 * (0.5 - 0.5 * cos(2 * M_PI * u));
        for (int j = 0; j < N_MARKERS; j++) {
            double x, y, bx, by;
            beam_point(80, 100, 0.05, kappa, 0.2, MARKERS_MM[j], &x, &y, &bx, &by);
            if (!hidden(f, j))
                render_disc(&c, x, y, 3.0 + 0.3 * j, 0.8, 150);
        }
        render_quantise(&c, gray, 3.0, &rng);
        for (int i = 0; i < W * H; i++)
            rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = gray[i];
        rc = capture_writer_write(w, rgb, 3 * W, &err);
    }
    rc = rc ? (capture_writer_abort(w), rc) : capture_writer_close(w, &err);
    if (rc)
        printf("write: %s\n", err.message);
    free(c.v);
    free(gray);
    free(rgb);
    return rc;
}

/* Counts the pixels the tracker asks for, per frame. */
typedef struct counted {
    const capture_frame *f;
    long px;
} counted;

static void counting_pixels(void *user, int x, int y, int w, int h, uint8_t *dst,
                            size_t dst_stride)
{
    counted *c = user;
    c->px += (long)w * h;
    capture_frame_gray_rect(c->f, x, y, w, h, dst, dst_stride);
}

typedef struct tracked {
    core_marker_table *t;
    tracking_calibration cal;
    long px[N_FRAMES]; /* pixels made per frame (on demand) */
    int limited;       /* the video came as limited-range luma */
} tracked;

static int track(const char *path, int on_demand, tracked *out)
{
    core_error err;
    core_error_clear(&err);
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = N_MARKERS;
    cfg.markers_mm = MARKERS_MM;
    cfg.tag_family = "tag36h11";
    cfg.tag_id = 3;
    cfg.tag_size_mm = 20.0;
    tracking_session *s = tracking_create(&cfg, &err);
    if (s)
        s->tiles.poison = 1; /* a pixel read but never made is 255, not last frame's */
    capture_read_options o;
    capture_read_options_defaults(&o);
    o.gray_on_demand = on_demand;
    capture_reader *r = s ? capture_open_with(path, &o, &err) : NULL;
    capture_frame f;
    int rc = r ? 0 : -1;
    while (rc == 0 && capture_read(r, &f, &err) == 1) {
        out->limited = f.luma_limited;
        counted c = {&f, 0};
        if (on_demand && !f.gray)
            rc = tracking_feed_pixels(s, f.width, f.height, counting_pixels, &c, f.index, &err);
        else
            rc = tracking_feed(s, f.gray, f.width, f.height, f.stride, f.index, &err);
        if (f.index < N_FRAMES)
            out->px[f.index] = c.px;
    }
    if (rc == 0)
        rc = tracking_finish(s, &out->t, &out->cal, &err);
    if (rc)
        printf("tracking %s: %s\n", path, err.message);
    capture_close(r);
    tracking_destroy(s);
    return rc;
}

static int same_doubles(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof(double)) == 0;
}

int main(void)
{
    char path[256];
    snprintf(path, sizeof path, "%s/smalab_test_on_demand_%ld.mov",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    if (!check_true("limited-range video written", write_video(path) == 0))
        return check_exit_status();
    static tracked whole, parts;
    int ok = track(path, 0, &whole) == 0 && track(path, 1, &parts) == 0;
    remove(path);
    if (!check_true("tracked both ways", ok))
        return check_exit_status();
    check_true("the video is limited range (the gray is a stretch of the luma)", parts.limited);
    const core_marker_table *a = whole.t, *b = parts.t;
    size_t n = a->n_frames * a->n_markers;
    size_t found = 0;
    for (size_t i = 0; i < n; i++)
        found += !isnan(a->x_px[i]);
    printf("%zu frames, %zu of %zu detections\n", a->n_frames, found, n);
    check_true("the markers were followed (most detections made)", found > n / 2);
    check_true("same frames and markers", a->n_frames == b->n_frames && a->n_markers == b->n_markers);
    check_true("x, y, quality bit for bit",
               a->n_frames == b->n_frames && same_doubles(a->x_px, b->x_px, n) &&
                   same_doubles(a->y_px, b->y_px, n) && same_doubles(a->quality, b->quality, n));
    check_true("beam-frame x, y bit for bit",
               a->n_frames == b->n_frames && same_doubles(a->x_mm, b->x_mm, n) &&
                   same_doubles(a->y_mm, b->y_mm, n));
    check_true("calibration bit for bit (tag corners, homography, rest shape)",
               !memcmp(whole.cal.tag_corners_px, parts.cal.tag_corners_px,
                       sizeof whole.cal.tag_corners_px) &&
                   !memcmp(whole.cal.homography, parts.cal.homography,
                           sizeof whole.cal.homography) &&
                   whole.cal.rest_first_frame == parts.cal.rest_first_frame &&
                   whole.cal.rest_chord_error_mm == parts.cal.rest_chord_error_mm);
    /* Followed markers (frames 10-29 and 36-49, all in view; the hidden
     * marker comes back in frame 35 through a full-frame search): the
     * windows and refinement reach of 11 markers, 13 % of this small frame
     * (6.5 % of 1280x1024, bench_track). */
    long most = 0;
    for (int f = 10; f < 50; f++)
        if (f < 30 || f > 35)
            most = parts.px[f] > most ? parts.px[f] : most;
    printf("frame 0: %ld px made; following: at most %ld px (%.1f %% of a frame)\n", parts.px[0],
           most, 100.0 * most / (W * H));
    check_true("frame 0 (the tag search) made whole", parts.px[0] == (long)W * H);
    check_below("share of a frame made while following the markers", (double)most / (W * H),
                0.2);
    core_marker_table_destroy(whole.t);
    core_marker_table_destroy(parts.t);
    return check_exit_status();
}
