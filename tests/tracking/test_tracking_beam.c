/* Tracking a rendered bending beam against its truth: sub-pixel centroid
 * error, detection rate, identity, occlusion, AprilTag scale, beam frame;
 * a curl past 150°; and the clear errors. */
#include "capture.h"
#include "check.h"
#include "render.h"
#include "tracking.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define W 640
#define H 512
#define N_MARKERS 11

typedef struct scene {
    double mm_per_px;
    double clamp_x, clamp_y, phi; /* px, image angle */
    double kappa_rest;            /* fabrication bend, 1/mm */
    double kappa_max;             /* largest curvature of the motion */
    int n_frames, rest_frames;
    int with_tag, with_led, with_glint;
    int hidden_marker, hidden_from, hidden_to; /* frames [from, to) */
    int blackout_from, blackout_to;            /* no marker visible in [from, to) */
    double noise;
    const char *h264_path; /* non-NULL: frames go through an H.264 file first */
    int h264_crf;          /* its x264 CRF; 0: CAPTURE_DEFAULT_CRF (23) */
    long rest_before;      /* > 0: tracking_set_rest_window(-1, -1, rest_before) (a sync) */
} scene;

static double scene_kappa(const scene *sc, int f)
{
    if (f < sc->rest_frames)
        return sc->kappa_rest;
    double u = (double)(f - sc->rest_frames) / (sc->n_frames - sc->rest_frames - 1);
    double ramp = u < 0.7 ? u / 0.7 : 1.0; /* ramp, then hold */
    ramp = 0.5 - 0.5 * cos(M_PI * ramp);
    return sc->kappa_rest + (sc->kappa_max - sc->kappa_rest) * ramp;
}

static int scene_hidden(const scene *sc, int f, int j)
{
    return (j == sc->hidden_marker && f >= sc->hidden_from && f < sc->hidden_to) ||
           (f >= sc->blackout_from && f < sc->blackout_to);
}

static const double MARKERS_MM[N_MARKERS] = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100};

typedef struct result {
    double rms_px, max_px, rate, mm_per_px, axis_angle, max_beam_err_mm, rms_beam_err_mm;
    double mean_quality;
    int swaps, hidden_nan_ok;
    int status;
    double origin_px[2], rest_rms_beam_err_mm; /* beam-frame origin; error over rest frames */
    tracking_calibration cal;
    char finish_error[1024];
} result;

/* Closes the writer, then decodes the video and feeds every frame. */
static int feed_video(tracking_session *s, capture_writer *vw, const char *path, int n_frames)
{
    core_error err;
    core_error_clear(&err);
    if (capture_writer_close(vw, &err)) {
        printf("close: %s\n", err.message);
        return -1;
    }
    capture_reader *r = capture_open(path, &err);
    if (!r) {
        printf("open: %s\n", err.message);
        return -1;
    }
    capture_frame f;
    int rc, fed = 0;
    while ((rc = capture_read(r, &f, &err)) == 1) {
        if (tracking_feed(s, f.gray, f.width, f.height, f.stride, f.index, &err)) {
            printf("feed %ld: %s\n", f.index, err.message);
            rc = -1;
            break;
        }
        fed++;
    }
    capture_close(r);
    remove(path);
    if (rc < 0 || fed != n_frames) {
        printf("decoded %d of %d frames: %s\n", fed, n_frames, err.message);
        return -1;
    }
    return 0;
}

static result run_scene(const scene *sc, uint64_t seed)
{
    result res = {0};
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = N_MARKERS;
    cfg.markers_mm = MARKERS_MM;
    if (sc->with_tag) {
        cfg.tag_family = "tag36h11";
        cfg.tag_id = 3;
        cfg.tag_size_mm = 20.0;
    } else {
        cfg.mm_per_px = sc->mm_per_px;
    }
    core_error err;
    core_error_clear(&err);
    tracking_session *s = tracking_create(&cfg, &err);
    if (!s) {
        printf("create: %s\n", err.message);
        res.status = -1;
        return res;
    }
    if (sc->rest_before > 0)
        tracking_set_rest_window(s, -1, -1, sc->rest_before);
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *frame = malloc(W * H);
    double *truth = malloc(sizeof(double) * 4 * N_MARKERS * sc->n_frames);
    render_rng rng = {seed};
    capture_writer *vw = NULL;
    capture_write_options wo;
    capture_write_options_defaults(&wo);
    if (sc->h264_crf > 0)
        wo.crf = sc->h264_crf;
    if (sc->h264_path && !(vw = capture_writer_open_with(sc->h264_path, W, H, 1, 30, &wo, &err))) {
        printf("writer: %s\n", err.message);
        res.status = -1;
    }
    float *still = malloc(sizeof(float) * W * H); /* background and tag, drawn once */
    render_background(&c, 40);
    if (sc->with_tag)
        render_tag(&c, 3, 40, 380, 20.0 / (8 * sc->mm_per_px), 200, 25);
    memcpy(still, c.v, sizeof(float) * W * H);
    for (int f = 0; f < sc->n_frames && res.status == 0; f++) {
        memcpy(c.v, still, sizeof(float) * W * H);
        if (sc->with_led && f >= 10 && f < 25)
            render_square(&c, 600, 20, 10, 215);
        if (sc->with_glint && f % 3 != 0) /* stationary, flickering, on the clamp */
            render_disc(&c, sc->clamp_x - 14, sc->clamp_y + 12, 2.0, 0.8, 120 + 40 * (f % 2));
        double kappa = scene_kappa(sc, f);
        for (int j = 0; j < N_MARKERS; j++) {
            double *t = truth + 4 * ((size_t)f * N_MARKERS + j);
            beam_point(sc->clamp_x, sc->clamp_y, sc->phi, kappa, sc->mm_per_px, MARKERS_MM[j],
                       &t[0], &t[1], &t[2], &t[3]);
            if (scene_hidden(sc, f, j))
                continue;
            render_disc(&c, t[0], t[1], 3.0 + 0.3 * j, 0.8, 150);
        }
        render_quantise(&c, frame, sc->noise, &rng);
        if (vw) {
            if (capture_writer_write(vw, frame, W, &err)) {
                printf("write %d: %s\n", f, err.message);
                res.status = -1;
            }
        } else if (tracking_feed(s, frame, W, H, W, f, &err)) {
            printf("feed %d: %s\n", f, err.message);
            res.status = -1;
        }
    }
    if (vw && res.status == 0)
        res.status = feed_video(s, vw, sc->h264_path, sc->n_frames);
    core_marker_table *t = NULL;
    tracking_calibration cal;
    if (res.status == 0 && tracking_finish(s, &t, &cal, &err)) {
        printf("finish: %s\n", err.message);
        snprintf(res.finish_error, sizeof res.finish_error, "%s", err.message);
        res.status = err.status ? err.status : -1;
    }
    if (res.status == 0) {
        double ss = 0, sb = 0, sq = 0, sr = 0;
        size_t n = 0, visible = 0, found = 0, nr = 0;
        res.hidden_nan_ok = 1;
        for (int f = 0; f < sc->n_frames; f++)
            for (int j = 0; j < N_MARKERS; j++) {
                size_t i = (size_t)f * N_MARKERS + j;
                const double *tr = truth + 4 * i;
                int hidden = scene_hidden(sc, f, j);
                if (hidden) {
                    res.hidden_nan_ok &= isnan(t->x_px[i]);
                    continue;
                }
                visible++;
                if (isnan(t->x_px[i])) {
                    if (getenv("TRACKING_TEST_VERBOSE"))
                        printf("   missing: frame %d marker %d at (%.1f, %.1f)\n", f, j, tr[0], tr[1]);
                    continue;
                }
                found++;
                double e = hypot(t->x_px[i] - tr[0], t->y_px[i] - tr[1]);
                if (e > 3.0) {
                    if (getenv("TRACKING_TEST_VERBOSE"))
                        printf("   wrong: frame %d marker %d at (%.1f, %.1f), truth (%.1f, %.1f)\n", f,
                               j, t->x_px[i], t->y_px[i], tr[0], tr[1]);
                    res.swaps++;
                    continue;
                }
                ss += e * e;
                n++;
                if (e > res.max_px)
                    res.max_px = e;
                sq += t->quality[i];
                double eb = hypot(t->x_mm[i] - tr[2], t->y_mm[i] - tr[3]);
                sb += eb * eb;
                if (f < sc->rest_frames) {
                    sr += eb * eb;
                    nr++;
                }
                if (eb > res.max_beam_err_mm)
                    res.max_beam_err_mm = eb;
            }
        res.rms_px = sqrt(ss / n);
        res.rms_beam_err_mm = sqrt(sb / n);
        res.mean_quality = sq / n;
        res.rate = (double)found / visible;
        res.mm_per_px = cal.mm_per_px;
        res.axis_angle = cal.axis_angle_rad;
        res.origin_px[0] = cal.origin_px[0];
        res.origin_px[1] = cal.origin_px[1];
        res.rest_rms_beam_err_mm = nr ? sqrt(sr / nr) : NAN;
        res.cal = cal;
    }
    core_marker_table_destroy(t);
    tracking_destroy(s);
    free(still);
    free(c.v);
    free(frame);
    free(truth);
    return res;
}

/* Limits: RMS and max centroid error (px); check_quality: 1 to compare the
 * reported 1-sigma with the observed error. */
static void report(const char *name, const scene *sc, const result *r, double rms_limit,
                   double max_limit, int check_quality)
{
    char label[160];
    printf("-- %s: rms %.4f px, max %.4f px, rate %.4f, mean quality %.4f px, beam rms %.4f mm\n",
           name, r->rms_px, r->max_px, r->rate, r->mean_quality, r->rms_beam_err_mm);
    snprintf(label, sizeof label, "%s: tracking ran", name);
    check_true(label, r->status == 0);
    snprintf(label, sizeof label, "%s: RMS centroid error (px)", name);
    check_below(label, r->rms_px, rms_limit);
    snprintf(label, sizeof label, "%s: max centroid error (px)", name);
    check_below(label, r->max_px, max_limit);
    snprintf(label, sizeof label, "%s: detection rate", name);
    check_near(label, r->rate, 1.0, 0.0);
    snprintf(label, sizeof label, "%s: identity swaps", name);
    check_near(label, r->swaps, 0, 0);
    snprintf(label, sizeof label, "%s: hidden marker is NaN", name);
    check_true(label, r->hidden_nan_ok);
    /* quality is a 1-sigma per-axis figure: the radial RMS is ~sqrt(2) of it. */
    snprintf(label, sizeof label, "%s: quality within 2x of the observed error", name);
    if (check_quality)
        check_true(label, r->mean_quality * sqrt(2.0) > 0.5 * r->rms_px &&
                          r->mean_quality * sqrt(2.0) < 2.0 * r->rms_px);
    snprintf(label, sizeof label, "%s: mm/px (0.5%%)", name);
    check_near(label, r->mm_per_px, sc->mm_per_px, 0.005 * sc->mm_per_px);
    snprintf(label, sizeof label, "%s: beam x axis = tangent at the clamp (rad)", name);
    check_near(label, r->axis_angle, sc->phi, 2e-3);
    snprintf(label, sizeof label, "%s: beam-frame max error (mm)", name);
    check_below(label, r->max_beam_err_mm, 0.25);
}

/* The camera looks at the beam plane at an angle: the tag's homography
 * must rectify it (a plain scale would be off by ~20 % across the view). */
static void test_perspective(void)
{
    /* plane mm -> px: 5 px/mm at the clamp, perspective along u. */
    const double Hc[9] = {5, 0, 60, 0, 5, 120, 0.002, 0, 1};
    double Hi[9];
    {
        double a = Hc[0], b = Hc[1], c = Hc[2], d = Hc[3], e = Hc[4], f = Hc[5], g = Hc[6],
               h = Hc[7], i = Hc[8];
        double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
        double inv[9] = {(e * i - f * h) / det,  -(b * i - c * h) / det, (b * f - c * e) / det,
                         -(d * i - f * g) / det, (a * i - c * g) / det,  -(a * f - c * d) / det,
                         (d * h - e * g) / det,  -(a * h - b * g) / det, (a * e - b * d) / det};
        memcpy(Hi, inv, sizeof inv);
    }
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = N_MARKERS;
    cfg.markers_mm = MARKERS_MM;
    cfg.tag_family = "tag36h11";
    cfg.tag_id = 5;
    cfg.tag_size_mm = 20;
    core_error err;
    core_error_clear(&err);
    tracking_session *s = tracking_create(&cfg, &err);
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *frame = malloc(W * H);
    render_rng rng = {31};
    enum { FRAMES = 24 };
    static double truth[FRAMES][N_MARKERS][2];
    const double phi = 0.05;
    int ok = 1;
    float *still = malloc(sizeof(float) * W * H); /* background and tag, drawn once */
    render_background(&c, 40);
    render_tag_plane(&c, 5, Hc, Hi, 50, 45, 20, 200, 25);
    memcpy(still, c.v, sizeof(float) * W * H);
    for (int f = 0; f < FRAMES && ok; f++) {
        memcpy(c.v, still, sizeof(float) * W * H);
        double kappa = f < 6 ? 4e-4 : 4e-4 + 0.008 * (f - 6) / (FRAMES - 7);
        for (int j = 0; j < N_MARKERS; j++) {
            double X, Y, x, y, dummy;
            beam_point(0, 0, 0, kappa, 1, MARKERS_MM[j], &X, &Y, &dummy, &dummy);
            truth[f][j][0] = X;
            truth[f][j][1] = Y;
            render_project(Hc, X * cos(phi) - Y * sin(phi), X * sin(phi) + Y * cos(phi), &x, &y);
            render_disc(&c, x, y, 3.5, 0.8, 150);
        }
        render_quantise(&c, frame, 2.0, &rng);
        ok = tracking_feed(s, frame, W, H, W, f, &err) == 0;
    }
    core_marker_table *t = NULL;
    tracking_calibration cal;
    ok = ok && tracking_finish(s, &t, &cal, &err) == 0;
    if (!ok)
        printf("perspective: %s\n", err.message);
    check_true("perspective: tracked", ok);
    if (ok) {
        check_true("perspective: the tag's homography is used", cal.perspective == 1);
        if (getenv("TRACKING_TEST_VERBOSE"))
            for (int k = 0; k < 4; k++) {
                static const double cu[4] = {50, 70, 70, 50}, cv[4] = {65, 65, 45, 45};
                double x, y;
                render_project(Hc, cu[k], cv[k], &x, &y);
                printf("   corner %d: detected (%.3f, %.3f), true (%.3f, %.3f)\n", k,
                       cal.tag_corners_px[k][0], cal.tag_corners_px[k][1], x, y);
            }
        double ss = 0, mx = 0;
        size_t n = 0;
        for (int f = 0; f < FRAMES; f++)
            for (int j = 0; j < N_MARKERS; j++) {
                size_t i = (size_t)f * N_MARKERS + j;
                double e = hypot(t->x_mm[i] - truth[f][j][0], t->y_mm[i] - truth[f][j][1]);
                if (isnan(e))
                    continue;
                ss += e * e;
                n++;
                mx = fmax(mx, e);
            }
        printf("-- perspective: %zu detections, beam-frame RMS %.4f mm, max %.4f mm\n", n,
               sqrt(ss / n), mx);
        check_near("perspective: every marker found", (double)n, FRAMES * N_MARKERS, 0);
        check_below("perspective: beam-frame RMS error (mm)", sqrt(ss / n), 0.1);
        check_below("perspective: beam-frame max error (mm)", mx, 0.3);
        /* tracking_beam_to_px inverts tracking_px_to_beam under a homography. */
        double worst = 0;
        for (size_t i = 0; i < (size_t)FRAMES * N_MARKERS; i++) {
            double bx, by, px, py;
            if (isnan(t->x_px[i]))
                continue;
            tracking_px_to_beam(&cal, t->x_px[i], t->y_px[i], &bx, &by);
            if (tracking_beam_to_px(&cal, bx, by, &px, &py))
                worst = INFINITY;
            worst = fmax(worst, hypot(px - t->x_px[i], py - t->y_px[i]));
        }
        check_below("perspective: beam -> px -> beam round trip (px)", worst, 1e-9);
    }
    core_marker_table_destroy(t);
    tracking_destroy(s);
    free(still);
    free(c.v);
    free(frame);
}

/* A linear actuator: two markers, the moving one hidden for 6 frames
 * (longer than a window follows it) while it keeps moving. */
static void test_two_markers(void)
{
    static const double mm[2] = {0, 80};
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = 2;
    cfg.markers_mm = mm;
    cfg.mm_per_px = 0.25;
    core_error err;
    core_error_clear(&err);
    tracking_session *s = tracking_create(&cfg, &err);
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *frame = malloc(W * H);
    render_rng rng = {41};
    enum { FRAMES = 30 };
    double truth[FRAMES][2][2];
    int ok = 1;
    for (int f = 0; f < FRAMES && ok; f++) {
        render_background(&c, 40);
        double stretch = f < 5 ? 0 : 0.6 * (f - 5); /* px per frame, downwards */
        truth[f][0][0] = 300;
        truth[f][0][1] = 60;
        truth[f][1][0] = 301.3;
        truth[f][1][1] = 60 + 80 / 0.25 + stretch;
        for (int j = 0; j < 2; j++)
            if (!(j == 1 && f >= 12 && f < 18))
                render_disc(&c, truth[f][j][0], truth[f][j][1], 4.0, 0.8, 150);
        render_quantise(&c, frame, 2.0, &rng);
        ok = tracking_feed(s, frame, W, H, W, f, &err) == 0;
    }
    core_marker_table *t = NULL;
    tracking_calibration cal;
    ok = ok && tracking_finish(s, &t, &cal, &err) == 0;
    check_true("two markers: tracked", ok);
    if (ok) {
        int nan_ok = 1, back = 0, wrong = 0;
        for (int f = 0; f < FRAMES; f++)
            for (int j = 0; j < 2; j++) {
                size_t i = (size_t)f * 2 + j;
                int hidden = j == 1 && f >= 12 && f < 18;
                if (hidden) {
                    nan_ok &= isnan(t->x_px[i]);
                    continue;
                }
                if (isnan(t->x_px[i]))
                    continue;
                double e = hypot(t->x_px[i] - truth[f][j][0], t->y_px[i] - truth[f][j][1]);
                wrong += e > 1.0;
                back += j == 1 && f >= 18;
            }
        check_true("two markers: hidden frames are NaN", nan_ok);
        check_near("two markers: moving marker back in every later frame", back, FRAMES - 18, 0);
        check_near("two markers: identity swaps", wrong, 0, 0);
    }
    core_marker_table_destroy(t);
    tracking_destroy(s);
    free(c.v);
    free(frame);
}

static void test_errors(void)
{
    tracking_config cfg;
    core_error err;
    tracking_config_defaults(&cfg);
    cfg.n_markers = N_MARKERS;
    cfg.markers_mm = MARKERS_MM;
    core_error_clear(&err);
    check_true("no tag and no mm_per_px: create fails with status 2",
               !tracking_create(&cfg, &err) && err.status == CORE_EXIT_USAGE);
    printf("   message: %s\n", err.message);

    /* A tag named but absent, no fallback: a clear error at the end of the search. */
    cfg.tag_family = "tag36h11";
    cfg.tag_size_mm = 20;
    core_error_clear(&err);
    tracking_session *s = tracking_create(&cfg, &err);
    uint8_t *frame = calloc(W * H, 1);
    int failed_at = -1;
    for (int f = 0; f < 10 && s; f++)
        if (tracking_feed(s, frame, W, H, W, f, &err)) {
            failed_at = f;
            break;
        }
    check_true("missing tag: feed fails at the last searched frame", failed_at == 4);
    check_true("missing tag: message names the tag",
               strstr(err.message, "tag36h11 id 0 not found") != NULL);
    printf("   message: %s\n", err.message);
    tracking_destroy(s);

    /* Only 5 of 11 markers visible: the chain never matches. */
    cfg.tag_family = NULL;
    cfg.mm_per_px = 0.2;
    core_error_clear(&err);
    s = tracking_create(&cfg, &err);
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    render_rng rng = {7};
    for (int f = 0; f < 6; f++) {
        render_background(&c, 40);
        for (int j = 0; j < 5; j++)
            render_disc(&c, 100 + 50 * j, 250, 4, 0.8, 150);
        render_quantise(&c, frame, 2, &rng);
        tracking_feed(s, frame, W, H, W, f, &err);
    }
    core_marker_table *t = NULL;
    tracking_calibration cal;
    check_true("marker count never matches: finish fails",
               tracking_finish(s, &t, &cal, &err) != 0 && t == NULL);
    check_true("marker count never matches: message names the frames",
               strstr(err.message, "frames 0-5") != NULL);
    printf("   message: %s\n", err.message);
    tracking_destroy(s);
    free(c.v);
    free(frame);
}

/* The rest shape from the still frames before the onset, with a curl to
 * 175° after it; the same motion from frame 0 has no still window. */
static void test_rest_window(const scene *base)
{
    scene rw = *base;
    rw.with_tag = 0;
    rw.clamp_x = 100;
    rw.clamp_y = 60;
    rw.phi = 0.03;
    rw.hidden_marker = -1;
    rw.kappa_max = 175.0 * M_PI / 180.0 / 100.0;
    rw.n_frames = 50;
    rw.rest_frames = 14;
    rw.rest_before = 14;
    result r = run_scene(&rw, 21);
    printf("-- rest window before the onset, curl to 175 deg: origin error %.4f px, axis error "
           "%.5f deg, beam RMS %.4f mm (rest %.4f mm), rest frames %ld-%ld (%zu), residual "
           "%.4f mm, chord error %.4f mm, axis sigma %.5f deg\n",
           hypot(r.origin_px[0] - rw.clamp_x, r.origin_px[1] - rw.clamp_y),
           (r.axis_angle - rw.phi) * 180 / M_PI, r.rms_beam_err_mm, r.rest_rms_beam_err_mm,
           r.cal.rest_first_frame, r.cal.rest_last_frame, r.cal.rest_frames_used,
           r.cal.rest_fit_residual_mm, r.cal.rest_chord_error_mm,
           r.cal.axis_sigma_rad * 180 / M_PI);
    check_near("rest window: finish", r.status, 0, 0);
    check_below("rest window: origin error (px)",
                hypot(r.origin_px[0] - rw.clamp_x, r.origin_px[1] - rw.clamp_y), 0.3);
    check_below("rest window: axis error (deg)", fabs(r.axis_angle - rw.phi) * 180 / M_PI, 0.1);
    check_below("rest window: beam-frame RMS at rest (mm)", r.rest_rms_beam_err_mm, 0.05);
    check_below("rest window: beam-frame RMS over the curl (mm)", r.rms_beam_err_mm, 0.1);
    check_true("rest window: only frames before the onset",
               r.cal.rest_first_frame >= 0 && r.cal.rest_last_frame < rw.rest_before &&
                   r.cal.rest_frames_used >= 10);
    check_true("rest window: self-check passes", r.cal.self_check_ok);
    /* In motion from the first frame: no still window, a clear error. */
    scene moving = rw;
    moving.rest_frames = 0;
    moving.rest_before = 0;
    r = run_scene(&moving, 22);
    check_near("no still window: finish fails with status 1", r.status, 1, 0);
    check_true("no still window: the message says so and names rest_frames",
               strstr(r.finish_error, "no still window") &&
                   strstr(r.finish_error, "rest_frames"));
}

int main(void)
{
    scene base = {.mm_per_px = 0.2, .clamp_x = 60, .clamp_y = 120, .phi = 0.08,
                  .kappa_rest = 6e-4, .kappa_max = 0.012, .n_frames = 40, .rest_frames = 8,
                  .with_tag = 1, .with_led = 1, .with_glint = 1, .hidden_marker = 6,
                  .hidden_from = 20, .hidden_to = 24, .noise = 3.0};
    result r = run_scene(&base, 11);
    report("moderate bend, tag, LED, glint, occlusion", &base, &r, 0.05, 0.2, 1);

    /* Curl to 170° (kappa L = 2.97 rad): the tip turns back toward the clamp. */
    scene curl = base;
    curl.clamp_x = 100;
    curl.clamp_y = 60;
    curl.phi = 0.03;
    curl.kappa_max = 170.0 * M_PI / 180.0 / 100.0;
    curl.with_tag = 0;
    curl.hidden_marker = 9;
    curl.hidden_from = 30;
    curl.hidden_to = 33;
    curl.n_frames = 50;
    r = run_scene(&curl, 12);
    report("curl to 170 deg, fallback scale", &curl, &r, 0.05, 0.2, 1);

    /* Every marker gone for longer than lost_frames_max (30) while the beam
     * keeps bending: the chain is searched afresh and each marker gets its
     * own identity back. */
    scene dark = curl;
    dark.hidden_marker = -1;
    dark.n_frames = 60;
    dark.blackout_from = 14;
    dark.blackout_to = 48;
    r = run_scene(&dark, 15);
    report("blackout of 34 frames during a curl", &dark, &r, 0.05, 0.2, 1);

    /* Through H.264 (capture's writer: x264 at the default CRF 23, and at
     * the high quality CRF 12) and back. Still markers keep the goal of
     * 0.05 px; moving ones carry the encoder's motion-compensation error at
     * CRF 23 (measured ~0.056 px RMS); at CRF 12 the goal is 0.03 px
     * (issue 17). The codec also smooths the ring's noise,
     * so `quality` (noise propagation) reads about half the observed error
     * after H.264: it is not checked against it there. */
    char path[256];
    snprintf(path, sizeof path, "%s/smalab_test_tracking_%ld.mov",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    scene coded = base;
    coded.h264_path = path;
    coded.kappa_max = coded.kappa_rest;
    r = run_scene(&coded, 13);
    report("still beam through H.264", &coded, &r, 0.05, 0.2, 0);
    coded = base;
    coded.h264_path = path;
    r = run_scene(&coded, 14);
    report("moving beam through H.264 (CRF 23)", &coded, &r, 0.08, 0.25, 0);
    coded.h264_crf = 12;
    r = run_scene(&coded, 14);
    report("moving beam through H.264 (CRF 12)", &coded, &r, 0.03, 0.15, 0);

    test_rest_window(&base);
    test_perspective();
    test_two_markers();
    test_errors();
    return check_exit_status();
}
