/* Sub-pixel centroids against rendered truth: tracking's own refinement
 * (trk_refine_centroid: ring background, soft circular window, re-centred)
 * against what OpenCV gives on the same thresholded component
 * (cv::connectedComponentsWithStats' centroid, and cv::moments weighted by
 * value - threshold). The refinement is kept because it is measurably
 * better; this test fails if it stops being so. */
#include "check.h"
#include "cv_shim.h"
#include "internal.h"
#include "render.h"

#include <stdio.h>

#define W 640
#define H 512
#define COLS 8
#define ROWS 6
#define FRAMES 12
#define MAX_COMP 256

typedef struct errors {
    double ss_binary, ss_moments, ss_ours;
    int n, found;
} errors;

static void add_err(double *ss, double x, double y, double tx, double ty)
{
    *ss += (x - tx) * (x - tx) + (y - ty) * (y - ty);
}

/* One frame of COLS x ROWS markers with radii 2.5..6 px at random
 * sub-pixel centres; every centroid of every marker against its truth. */
static void measure_frame(render_rng *rng, double noise, trk_cv *cv, trk_work *work,
                          uint8_t *gray, render_canvas *c, errors *e)
{
    double truth[COLS * ROWS][3];
    render_background(c, 40);
    for (int k = 0; k < COLS * ROWS; k++) {
        double x = 40 + 75 * (k % COLS) + render_uniform(rng);
        double y = 40 + 80 * (k / COLS) + render_uniform(rng);
        double r = 2.5 + 3.5 * render_uniform(rng);
        render_disc(c, x, y, r, 0.8, 150);
        truth[k][0] = x;
        truth[k][1] = y;
        truth[k][2] = r;
    }
    render_quantise(c, gray, noise, rng);
    trk_image im = {gray, W, H, W};
    double bg, sigma, bright;
    if (trk_image_background(&im, &bg, &sigma, &bright)) {
        check_true("background estimate ran", 0);
        return;
    }
    /* The first threshold level of tracking's chain search (track.c). */
    int threshold = (int)(bg + fmax(0.5 * (bright - bg), fmax(6 * sigma, 15.0)));
    trk_cv_component comp[MAX_COMP];
    int n = trk_cv_components(cv, gray, W, H, W, 0, 0, W - 1, H - 1, threshold, 3, 1e4, 0, comp,
                              MAX_COMP);
    for (int i = 0; i < n; i++) {
        int best = -1;
        double d_best = 9;
        for (int k = 0; k < COLS * ROWS; k++) {
            double d = hypot(comp[i].wx - truth[k][0], comp[i].wy - truth[k][1]);
            if (d < d_best) {
                d_best = d;
                best = k;
            }
        }
        if (best < 0)
            continue;
        double tx = truth[best][0], ty = truth[best][1];
        /* The window radius tracking uses (blob_window_radius in track.c). */
        double radius = fmax(sqrt(comp[i].area / M_PI) + 1.0, 3.0);
        trk_centroid ours = trk_refine_centroid(&im, comp[i].wx, comp[i].wy, radius, NULL, 0,
                                                work);
        if (!ours.ok)
            continue;
        add_err(&e->ss_binary, comp[i].cx, comp[i].cy, tx, ty);
        add_err(&e->ss_moments, comp[i].wx, comp[i].wy, tx, ty);
        add_err(&e->ss_ours, ours.x, ours.y, tx, ty);
        e->n++;
    }
    e->found += COLS * ROWS;
}

static void compare(double noise, double min_gain)
{
    render_rng rng = {0x5eed0000ull + (uint64_t)(noise * 10)};
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *gray = malloc((size_t)W * H);
    trk_cv *cv = trk_cv_create();
    trk_work work = {0};
    errors e = {0};
    for (int f = 0; f < FRAMES; f++)
        measure_frame(&rng, noise, cv, &work, gray, &c, &e);
    double rms_binary = sqrt(e.ss_binary / e.n), rms_moments = sqrt(e.ss_moments / e.n);
    double rms_ours = sqrt(e.ss_ours / e.n);
    printf("-- noise %.1f DN, %d markers, radius 2.5-6 px: RMS error (px) "
           "unweighted (connectedComponentsWithStats) centroid %.4f, cv::moments of value - threshold %.4f, "
           "ours %.4f (%.1fx better than the moments)\n",
           noise, e.n, rms_binary, rms_moments, rms_ours, rms_moments / rms_ours);
    char label[128];
    snprintf(label, sizeof label, "noise %.1f: every marker centroided", noise);
    check_near(label, e.n, e.found, 0);
    snprintf(label, sizeof label, "noise %.1f: our RMS error (px)", noise);
    check_below(label, rms_ours, 0.03);
    snprintf(label, sizeof label, "noise %.1f: OpenCV's moments / ours", noise);
    check_true(label, rms_moments > min_gain * rms_ours && rms_binary > min_gain * rms_ours);
    trk_work_free(&work);
    trk_cv_destroy(cv);
    free(gray);
    free(c.v);
}

/* A marker that covers a lit clamp face: a background of 30 DN, a face of
 * 110 DN beyond x = cx - 0.6 r (the bevel under the marker's side), the
 * disc (blurred edge, 190 DN) in front of it; covered pixels show the
 * disc, the rest the scene. Returns the window radius tracking would use. */
static double render_on_face(render_canvas *c, double cx, double cy, double r, double psf)
{
    double face_x = cx - 0.6 * r;
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++) {
            double f = fmin(fmax(face_x - (x - 0.5), 0), 1); /* pixel's part on the face */
            c->v[(size_t)y * c->w + x] = (float)(30 + 80 * f);
        }
    int reach = (int)ceil(r + 4 * psf + 1), area = 0;
    for (int y = (int)floor(cy) - reach; y <= (int)ceil(cy) + reach; y++)
        for (int x = (int)floor(cx) - reach; x <= (int)ceil(cx) + reach; x++) {
            double cov = 0;
            for (int sy = 0; sy < 4; sy++)
                for (int sx = 0; sx < 4; sx++) {
                    double px = x - 0.375 + 0.25 * sx, py = y - 0.375 + 0.25 * sy;
                    cov += 0.5 * erfc((hypot(px - cx, py - cy) - r) / (sqrt(2.0) * psf)) / 16;
                }
            float *v = &c->v[(size_t)y * c->w + x];
            *v = (float)((1 - cov) * *v + cov * 190);
            area += *v > 150;
        }
    return fmax(sqrt(area / M_PI) + 1.0, 3.0);
}

/* The clamp marker's case (issue #14: 0.23 px in x at 0.3 mm/px through the
 * window centroid): located by its edges. Measured: 0.039 px RMS, 0.036 px
 * away from the face on average (rays leaving the disc just beside the
 * face's edge take the face for their outside level). */
static void on_clamp_face(void)
{
    render_rng rng = {0x5eedface};
    render_canvas c = {96, 96, malloc(sizeof(float) * 96 * 96)};
    uint8_t *gray = malloc(96 * 96);
    trk_work work = {0};
    double ss = 0, sx = 0;
    int n = 0;
    for (int k = 0; k < 40; k++) {
        double x = 48 + render_uniform(&rng), y = 48 + render_uniform(&rng);
        double r = 3.5 + 2.0 * render_uniform(&rng);
        double radius = render_on_face(&c, x, y, r, 0.6);
        render_quantise(&c, gray, 1.5, &rng);
        trk_image im = {gray, 96, 96, 96};
        trk_centroid m = trk_refine_centroid(&im, x + 0.5, y - 0.3, radius, NULL, 0, &work);
        if (!m.ok)
            continue;
        ss += (m.x - x) * (m.x - x) + (m.y - y) * (m.y - y);
        sx += m.x - x;
        n++;
    }
    printf("-- a marker over a lit face (40, radius 3.5-5.5 px): RMS %.4f px, mean x %.4f px\n",
           sqrt(ss / n), sx / n);
    check_near("marker over a lit face: every one centroided", n, 40, 0);
    check_below("marker over a lit face: RMS error (px)", sqrt(ss / n), 0.05);
    check_below("marker over a lit face: |mean x error| (px)", fabs(sx / n), 0.05);
    trk_work_free(&work);
    free(gray);
    free(c.v);
}

int main(void)
{
    /* Measured: 2.5x (noise 1 DN) and 1.9x (3 DN) better than the moments,
     * 13x and 7x better than the unweighted centroid. */
    compare(1.0, 1.5);
    compare(3.0, 1.5);
    on_clamp_face();
    return check_exit_status();
}
