/* scene.c — renders a bench recording's frames: a static background built
 * once (wall, clamp, tag card, LED housing) and, per frame, only the small
 * regions of what moves or changes (strip, wire, markers, mass, LED,
 * glints), then read noise and 8-bit quantisation. */
#include "samples_internal.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Read noise: a table of 2^20 Gaussian values drawn once from the seeded
 * generator, read from a fresh random offset on every row of every frame
 * (one draw per row instead of one per pixel keeps rendering fast). */
#define NOISE_TABLE_BITS 20
#define NOISE_SIGMA_DN 2.0
#define MARKER_DN 205.0   /* plateau of a marker above nothing, DN */
#define STRIP_DN 92.0
#define WIRE_DN 70.0
#define N_GLINTS 3

struct samples_scene {
    samples_scene_config c;
    float *background, *frame, *cover;
    int *touched;
    size_t n_touched;
    float *noise;
    samples_rng rng;
    double glint_px[N_GLINTS][2];
    double tag_corners[4][2];
    /* clamp (or top bracket) in beam-frame mm */
    double clamp_x0, clamp_x1, clamp_y0, clamp_y1;
    double bolt_mm[2][2];
};

void samples_beam_to_px(const samples_geometry *g, double x_mm, double y_mm, double *px,
                        double *py)
{
    double ca = cos(g->axis_angle_rad), sa = sin(g->axis_angle_rad);
    *px = g->origin_x_px + (x_mm * ca + y_mm * sa) / g->mm_per_px;
    *py = g->origin_y_px + (x_mm * sa - y_mm * ca) / g->mm_per_px;
}

void samples_px_to_beam(const samples_geometry *g, double px, double py, double *x_mm,
                        double *y_mm)
{
    double ca = cos(g->axis_angle_rad), sa = sin(g->axis_angle_rad);
    double dx = (px - g->origin_x_px) * g->mm_per_px, dy = (py - g->origin_y_px) * g->mm_per_px;
    *x_mm = dx * ca + dy * sa;
    *y_mm = dx * sa - dy * ca;
}

static double clamp01(double v) { return v < 0 ? 0 : v > 1 ? 1 : v; }

/* --- Static background ----------------------------------------------------- */

/* Dim wall under a broad, off-centre light, with low-frequency texture. */
static void draw_wall(samples_scene *s)
{
    const int W = s->c.width, H = s->c.height;
    double cx = (0.45 + samples_rng_range(&s->rng, -0.08, 0.08)) * W;
    double cy = (0.40 + samples_rng_range(&s->rng, -0.08, 0.08)) * H;
    double spread = 0.5 * (W > H ? W : H);
    double kx[6], ky[6], ph[6];
    for (int i = 0; i < 6; i++) {
        kx[i] = samples_rng_range(&s->rng, -0.05, 0.05) * 640.0 / W;
        ky[i] = samples_rng_range(&s->rng, -0.05, 0.05) * 640.0 / W;
        ph[i] = samples_rng_range(&s->rng, 0, 2 * M_PI);
    }
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (spread * spread);
            double v = 13.0 + 27.0 * exp(-1.5 * r2) + 5.0 * x / W;
            for (int i = 0; i < 6; i++)
                v += 1.3 * sin(kx[i] * x + ky[i] * y + ph[i]);
            s->background[(size_t)y * W + x] = (float)v;
        }
}

/* The machined clamp (or the linear rig's top bracket): brushed metal,
 * a bright bevel on its face, two bolt heads. Supersampled 3x3 at edges. */
static double clamp_value(const samples_scene *s, double x_mm, double y_mm, double *cover)
{
    *cover = 0;
    if (x_mm < s->clamp_x0 || x_mm > s->clamp_x1 || y_mm < s->clamp_y0 || y_mm > s->clamp_y1)
        return 0;
    *cover = 1;
    double h = (y_mm - s->clamp_y0) / (s->clamp_y1 - s->clamp_y0);
    double v = 48.0 + 26.0 * (1.0 - fabs(2.0 * h - 1.0));
    v += 3.0 * sin(9.1 * y_mm) + 2.0 * sin(23.7 * y_mm + 1.3); /* brushing marks */
    if (s->clamp_x1 - x_mm < 1.0)
        v += 38.0; /* bevel catching the light */
    for (int b = 0; b < 2; b++) {
        double r = hypot(x_mm - s->bolt_mm[b][0], y_mm - s->bolt_mm[b][1]);
        if (r < 2.3)
            v = 28.0 + (r > 1.7 ? 30.0 : 0.0) + 6.0 * (r < 0.6);
    }
    return v;
}

static void draw_clamp(samples_scene *s)
{
    const samples_geometry *g = &s->c.geom;
    const int W = s->c.width, H = s->c.height;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double sum = 0, cov_sum = 0;
            for (int sy = 0; sy < 3; sy++)
                for (int sx = 0; sx < 3; sx++) {
                    double bx, by, cov;
                    samples_px_to_beam(g, x - 1.0 / 3 + sx / 3.0, y - 1.0 / 3 + sy / 3.0, &bx, &by);
                    double v = clamp_value(s, bx, by, &cov);
                    sum += v * cov;
                    cov_sum += cov;
                }
            if (cov_sum == 0)
                continue;
            float *p = &s->background[(size_t)y * W + x];
            *p = (float)(*p * (1.0 - cov_sum / 9.0) + sum / 9.0);
        }
}

/* The AprilTag on a white card, rendered from apriltag_to_image with 4x4
 * supersampling. Tag cell coordinates: the 10x10-cell image (white outer
 * ring included) spans [0, 10); the black border square is [1, 9). */
static int draw_tag(samples_scene *s, core_error *err)
{
    apriltag_family_t *fam = tag36h11_create();
    if (!fam)
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: cannot create tag36h11");
    image_u8_t *img = apriltag_to_image(fam, s->c.tag_id);
    const int total = fam->total_width, border = fam->width_at_border;
    const double cell_px = s->c.tag_size_mm / border / s->c.geom.mm_per_px;
    const double card = total + 1.0; /* half a cell of card beyond the tag's white ring */
    const double ca = cos(s->c.tag_angle_rad), sa = sin(s->c.tag_angle_rad);
    const double cx = s->c.tag_center_px[0], cy = s->c.tag_center_px[1];
    /* tag-cell (u, v) -> px: centre at (total/2, total/2), u right, v down */
    static const double corner_uv[4][2] = {{-1, 1}, {1, 1}, {1, -1}, {-1, -1}};
    for (int k = 0; k < 4; k++) {
        double u = corner_uv[k][0] * border / 2.0, v = corner_uv[k][1] * border / 2.0;
        s->tag_corners[k][0] = cx + cell_px * (u * ca - v * sa);
        s->tag_corners[k][1] = cy + cell_px * (u * sa + v * ca);
    }
    const int W = s->c.width, H = s->c.height;
    double reach = card * cell_px * 0.75;
    int x0 = (int)floor(cx - reach), x1 = (int)ceil(cx + reach);
    int y0 = (int)floor(cy - reach), y1 = (int)ceil(cy + reach);
    for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < H; y++)
        for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < W; x++) {
            double sum = 0;
            int n_in = 0;
            for (int sy = 0; sy < 4; sy++)
                for (int sx = 0; sx < 4; sx++) {
                    double dx = x - 0.375 + sx * 0.25 - cx, dy = y - 0.375 + sy * 0.25 - cy;
                    double u = (dx * ca + dy * sa) / cell_px + total / 2.0;
                    double v = (-dx * sa + dy * ca) / cell_px + total / 2.0;
                    double m = (card - total) / 2.0;
                    if (u < -m || v < -m || u >= total + m || v >= total + m)
                        continue;
                    n_in++;
                    int white = 1;
                    if (u >= 0 && v >= 0 && u < total && v < total)
                        white = img->buf[(int)v * img->stride + (int)u] > 127;
                    sum += white ? 150.0 : 19.0;
                }
            if (!n_in)
                continue;
            float *p = &s->background[(size_t)y * W + x];
            *p = (float)(*p * (1.0 - n_in / 16.0) + sum / 16.0);
        }
    image_u8_destroy(img);
    tag36h11_destroy(fam);
    return 0;
}

/* The LED's black housing and its dark lens. */
static void draw_led_housing(samples_scene *s)
{
    const int W = s->c.width, H = s->c.height;
    for (int y = (int)s->c.led_px[1] - 8; y <= (int)s->c.led_px[1] + 8; y++)
        for (int x = (int)s->c.led_px[0] - 8; x <= (int)s->c.led_px[0] + 8; x++) {
            if (x < 0 || y < 0 || x >= W || y >= H)
                continue;
            double r = hypot(x - s->c.led_px[0], y - s->c.led_px[1]);
            float *p = &s->background[(size_t)y * W + x];
            double c6 = clamp01(6.5 - r), c3 = clamp01(3.5 - r);
            *p = (float)(*p * (1 - c6) + 16.0 * c6);
            *p = (float)(*p * (1 - c3) + 30.0 * c3);
        }
}

samples_scene *samples_scene_create(const samples_scene_config *c, core_error *err)
{
    samples_scene *s = calloc(1, sizeof *s);
    size_t n = (size_t)c->width * c->height;
    if (!s)
        goto oom;
    s->c = *c;
    s->background = malloc(n * sizeof(float));
    s->frame = malloc(n * sizeof(float));
    s->cover = calloc(n, sizeof(float));
    s->touched = malloc(n * sizeof(int));
    s->noise = malloc(((size_t)1 << NOISE_TABLE_BITS) * sizeof(float));
    if (!s->background || !s->frame || !s->cover || !s->touched || !s->noise)
        goto oom;
    samples_rng_seed(&s->rng, c->seed * 7919 + 17);
    for (size_t i = 0; i < ((size_t)1 << NOISE_TABLE_BITS); i++)
        s->noise[i] = (float)(NOISE_SIGMA_DN * samples_rng_gauss(&s->rng));
    if (c->linear) {
        s->clamp_x0 = -25, s->clamp_x1 = -1.5, s->clamp_y0 = -42, s->clamp_y1 = 42;
        s->bolt_mm[0][0] = s->bolt_mm[1][0] = -12;
        s->bolt_mm[0][1] = -28, s->bolt_mm[1][1] = 28;
    } else {
        s->clamp_x0 = -14, s->clamp_x1 = -0.8, s->clamp_y0 = -16, s->clamp_y1 = 16;
        s->bolt_mm[0][0] = s->bolt_mm[1][0] = -7;
        s->bolt_mm[0][1] = -9, s->bolt_mm[1][1] = 9;
    }
    /* Glints: on the clamp face's bevel, away from the beam, and on a bolt rim. */
    double glint_mm[N_GLINTS][2] = {{s->clamp_x1 - 0.4, s->clamp_y1 * 0.8},
                                    {s->clamp_x1 - 0.4, s->clamp_y0 * 0.7},
                                    {s->bolt_mm[0][0] + 1.4, s->bolt_mm[0][1] + 1.2}};
    for (int k = 0; k < N_GLINTS; k++)
        samples_beam_to_px(&c->geom, glint_mm[k][0], glint_mm[k][1], &s->glint_px[k][0],
                           &s->glint_px[k][1]);
    draw_wall(s);
    draw_clamp(s);
    if (draw_tag(s, err)) {
        samples_scene_destroy(s);
        return NULL;
    }
    draw_led_housing(s);
    return s;
oom:
    samples_scene_destroy(s);
    core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory for %dx%d frames", c->width,
                   c->height);
    return NULL;
}

void samples_scene_destroy(samples_scene *s)
{
    if (!s)
        return;
    free(s->background);
    free(s->frame);
    free(s->cover);
    free(s->touched);
    free(s->noise);
    free(s);
}

void samples_scene_tag_corners(const samples_scene *s, double corners[4][2])
{
    memcpy(corners, s->tag_corners, sizeof s->tag_corners);
}

/* --- Per-frame drawing ------------------------------------------------------ */

static void cover_pixel(samples_scene *s, int x, int y, double c)
{
    size_t i = (size_t)y * s->c.width + x;
    if (s->cover[i] == 0)
        s->touched[s->n_touched++] = (int)i;
    if (c > s->cover[i])
        s->cover[i] = (float)c;
}

/* Accumulates the coverage of a line of half-width `hw` px through the
 * polyline (px) into s->cover (max over segments). */
static void cover_polyline(samples_scene *s, const double *px, const double *py, size_t n,
                           double hw)
{
    const int W = s->c.width, H = s->c.height;
    for (size_t i = 0; i + 1 < n; i++) {
        double ax = px[i], ay = py[i], bx = px[i + 1], by = py[i + 1];
        double dx = bx - ax, dy = by - ay, len2 = dx * dx + dy * dy;
        int x0 = (int)floor(fmin(ax, bx) - hw - 1), x1 = (int)ceil(fmax(ax, bx) + hw + 1);
        int y0 = (int)floor(fmin(ay, by) - hw - 1), y1 = (int)ceil(fmax(ay, by) + hw + 1);
        for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < H; y++)
            for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < W; x++) {
                double t = len2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / len2 : 0;
                t = clamp01(t);
                double ex = x - ax - t * dx, ey = y - ay - t * dy;
                double d = sqrt(ex * ex + ey * ey);
                double c = clamp01(hw + 0.5 - d);
                if (c > 0)
                    cover_pixel(s, x, y, c);
            }
    }
}

/* Composites the accumulated coverage with `value` and clears it. */
static void flush_cover(samples_scene *s, double value)
{
    for (size_t k = 0; k < s->n_touched; k++) {
        int i = s->touched[k];
        double c = s->cover[i];
        s->frame[i] = (float)(s->frame[i] * (1.0 - c) + value * c);
        s->cover[i] = 0;
    }
    s->n_touched = 0;
}

static void draw_line_mm(samples_scene *s, const samples_pose *p, double offset_mm, double hw,
                         double value)
{
    size_t n = p->n_points;
    double *px = malloc(2 * n * sizeof *px);
    if (!px)
        return;
    double *py = px + n;
    for (size_t i = 0; i < n; i++) {
        /* offset along the local normal (toward beam +y) */
        size_t a = i > 0 ? i - 1 : 0, b = i + 1 < n ? i + 1 : n - 1;
        double tx = p->x_mm[b] - p->x_mm[a], ty = p->y_mm[b] - p->y_mm[a];
        double tl = hypot(tx, ty);
        double nx = tl > 0 ? -ty / tl : 0, ny = tl > 0 ? tx / tl : 1;
        samples_beam_to_px(&s->c.geom, p->x_mm[i] + offset_mm * nx, p->y_mm[i] + offset_mm * ny,
                           &px[i], &py[i]);
    }
    cover_polyline(s, px, py, n, hw);
    flush_cover(s, value);
    free(px);
}

/* The bias mass (linear rig): a block hanging from the lower crimp. */
static void draw_mass(samples_scene *s, double top_mm)
{
    const samples_geometry *g = &s->c.geom;
    const double x0 = top_mm, x1 = top_mm + 30.0, half = 12.0;
    double cx[4], cy[4];
    samples_beam_to_px(g, x0, -half, &cx[0], &cy[0]);
    samples_beam_to_px(g, x1, half, &cx[1], &cy[1]);
    samples_beam_to_px(g, x0, half, &cx[2], &cy[2]);
    samples_beam_to_px(g, x1, -half, &cx[3], &cy[3]);
    double lo_x = fmin(fmin(cx[0], cx[1]), fmin(cx[2], cx[3])) - 2;
    double hi_x = fmax(fmax(cx[0], cx[1]), fmax(cx[2], cx[3])) + 2;
    double lo_y = fmin(fmin(cy[0], cy[1]), fmin(cy[2], cy[3])) - 2;
    double hi_y = fmax(fmax(cy[0], cy[1]), fmax(cy[2], cy[3])) + 2;
    const double mpp = g->mm_per_px;
    for (int y = (int)fmax(0, lo_y); y <= (int)hi_y && y < s->c.height; y++)
        for (int x = (int)fmax(0, lo_x); x <= (int)hi_x && x < s->c.width; x++) {
            double bx, by;
            samples_px_to_beam(g, x, y, &bx, &by);
            /* signed distance inside the box, px, for a one-pixel soft edge */
            double inside = fmin(fmin(bx - x0, x1 - bx), half - fabs(by)) / mpp;
            double c = clamp01(inside + 0.5);
            if (c <= 0)
                continue;
            double v = 40.0 + 22.0 * (1.0 - fabs(by) / half) + 10.0 * ((bx - x0) < 1.2);
            size_t i = (size_t)y * s->c.width + x;
            s->frame[i] = (float)(s->frame[i] * (1 - c) + v * c);
        }
}

/* A marker's emission relative to its plateau at squared radius r2:
 * slightly brighter at the centre, like a retro-reflective dot. */
static double marker_profile(double r2, double R2) { return 1.0 - 0.12 * r2 / R2; }

/* Renders marker j from its sub-exposure centres (px), composites it and
 * returns the exact centroid of its rendered emission. Pixels cut by the
 * rim are supersampled 8 x 8. */
static void draw_marker(samples_scene *s, const double *cx, const double *cy, size_t n_sub,
                        double *centroid)
{
    const double R = s->c.marker_radius_px, R2 = R * R;
    const double inner2 = (R - 0.71) * (R - 0.71), outer2 = (R + 0.71) * (R + 0.71);
    double lo_x = cx[0], hi_x = cx[0], lo_y = cy[0], hi_y = cy[0];
    for (size_t k = 1; k < n_sub; k++) {
        lo_x = fmin(lo_x, cx[k]), hi_x = fmax(hi_x, cx[k]);
        lo_y = fmin(lo_y, cy[k]), hi_y = fmax(hi_y, cy[k]);
    }
    int x0 = (int)floor(lo_x - R - 1), x1 = (int)ceil(hi_x + R + 1);
    int y0 = (int)floor(lo_y - R - 1), y1 = (int)ceil(hi_y + R + 1);
    double sw = 0, sx = 0, sy = 0;
    for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < s->c.height; y++)
        for (int x = x0 < 0 ? 0 : x0; x <= x1 && x < s->c.width; x++) {
            double emit = 0, cov = 0;
            for (size_t k = 0; k < n_sub; k++) {
                double dx = x - cx[k], dy = y - cy[k], d2 = dx * dx + dy * dy;
                if (d2 >= outer2)
                    continue;
                if (d2 <= inner2) {
                    cov += 1.0;
                    emit += marker_profile(d2 + 1.0 / 6.0, R2); /* pixel mean of r^2 */
                    continue;
                }
                for (int qy = 0; qy < 8; qy++)
                    for (int qx = 0; qx < 8; qx++) {
                        double ux = dx - 0.4375 + 0.125 * qx, uy = dy - 0.4375 + 0.125 * qy;
                        double r2 = ux * ux + uy * uy;
                        if (r2 < R2) {
                            cov += 1.0 / 64;
                            emit += marker_profile(r2, R2) / 64;
                        }
                    }
            }
            if (cov == 0)
                continue;
            cov /= (double)n_sub;
            emit /= (double)n_sub;
            size_t i = (size_t)y * s->c.width + x;
            s->frame[i] = (float)(s->frame[i] * (1.0 - cov) + MARKER_DN * emit);
            sw += emit;
            sx += emit * x;
            sy += emit * y;
        }
    centroid[0] = sw > 0 ? sx / sw : NAN;
    centroid[1] = sw > 0 ? sy / sw : NAN;
}

static void add_spot(samples_scene *s, double cx, double cy, double sigma, double amp)
{
    int r = (int)ceil(3 * sigma);
    for (int y = (int)cy - r; y <= (int)cy + r + 1; y++)
        for (int x = (int)cx - r; x <= (int)cx + r + 1; x++) {
            if (x < 0 || y < 0 || x >= s->c.width || y >= s->c.height)
                continue;
            double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            s->frame[(size_t)y * s->c.width + x] += (float)(amp * exp(-0.5 * d2 / (sigma * sigma)));
        }
}

/* A dark rod in front of everything (the probe), with its edges' pixel
 * coverage so that it cuts a marker at sub-pixel precision. */
static void draw_probe(samples_scene *s, const double r[4])
{
    const double PROBE_DN = 24.0;
    for (int y = (int)floor(r[1]); y <= (int)ceil(r[3]); y++)
        for (int x = (int)floor(r[0]); x <= (int)ceil(r[2]); x++) {
            if (x < 0 || y < 0 || x >= s->c.width || y >= s->c.height)
                continue;
            double cx = fmin(x + 0.5, r[2]) - fmax(x - 0.5, r[0]);
            double cy = fmin(y + 0.5, r[3]) - fmax(y - 0.5, r[1]);
            double cov = clamp01(cx) * clamp01(cy);
            size_t i = (size_t)y * s->c.width + x;
            s->frame[i] = (float)(s->frame[i] * (1.0 - cov) + PROBE_DN * cov);
        }
}

static void draw_extras(samples_scene *s, const samples_extras *ex)
{
    for (int k = 0; k < ex->n_discs; k++) {
        double c[2];
        draw_marker(s, &ex->disc[k][0], &ex->disc[k][1], 1, c);
    }
    for (int k = 0; k < ex->n_spots; k++)
        add_spot(s, ex->spot[k][0], ex->spot[k][1], ex->spot[k][2], ex->spot[k][3]);
    if (ex->probe)
        draw_probe(s, ex->probe_rect);
}

int samples_scene_render(samples_scene *s, const samples_pose *poses, size_t n_sub,
                         double led_lit, uint8_t *out, double *centroid_px)
{
    return samples_scene_render_extras(s, poses, n_sub, led_lit, NULL, out, centroid_px);
}

int samples_scene_render_extras(samples_scene *s, const samples_pose *poses, size_t n_sub,
                                double led_lit, const samples_extras *ex, uint8_t *out,
                                double *centroid_px)
{
    const int W = s->c.width, H = s->c.height;
    memcpy(s->frame, s->background, (size_t)W * H * sizeof(float));
    const samples_pose *mid = &poses[n_sub / 2];
    if (s->c.linear) {
        if (!isnan(mid->mass_x_mm))
            draw_mass(s, mid->mass_x_mm);
        draw_line_mm(s, mid, 0.0, s->c.strip_half_width_px, WIRE_DN + 30.0);
    } else {
        draw_line_mm(s, mid, s->c.wire_offset_mm, 0.3, WIRE_DN);
        draw_line_mm(s, mid, 0.0, s->c.strip_half_width_px, STRIP_DN);
    }
    double cx[16], cy[16];
    if (n_sub > 16)
        n_sub = 16;
    for (size_t j = 0; j < mid->n_markers; j++) {
        for (size_t k = 0; k < n_sub; k++)
            samples_beam_to_px(&s->c.geom, poses[k].marker_x_mm[j], poses[k].marker_y_mm[j], &cx[k],
                               &cy[k]);
        draw_marker(s, cx, cy, n_sub, &centroid_px[2 * j]);
    }
    /* LED: a saturating red source seen through the lens. */
    add_spot(s, s->c.led_px[0], s->c.led_px[1], 1.6, 185.0 * clamp01(led_lit));
    for (int k = 0; k < N_GLINTS; k++) {
        double u = samples_rng_uniform(&s->rng);
        add_spot(s, s->glint_px[k][0], s->glint_px[k][1], 0.8, 30.0 + 190.0 * u * u * u);
    }
    if (ex)
        draw_extras(s, ex);
    const size_t mask = ((size_t)1 << NOISE_TABLE_BITS) - 1;
    for (int y = 0; y < H; y++) {
        size_t off = (size_t)samples_rng_next(&s->rng) & mask;
        const float *f = s->frame + (size_t)y * W;
        uint8_t *o = out + (size_t)y * W;
        for (int x = 0; x < W; x++) {
            float v = f[x] + s->noise[(off + (size_t)x) & mask] + 0.5f;
            o[x] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
    }
    return 0;
}
