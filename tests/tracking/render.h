/* render.h — synthetic frames with known truth for the tracking tests:
 * noisy unevenly lit background, blurred disc markers at sub-pixel
 * centres, an AprilTag, an LED and a clamp glint. */
#ifndef SMALAB_TESTS_TRACKING_RENDER_H
#define SMALAB_TESTS_TRACKING_RENDER_H

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct render_rng {
    uint64_t s;
} render_rng;

static inline double render_uniform(render_rng *r)
{
    r->s ^= r->s << 13;
    r->s ^= r->s >> 7;
    r->s ^= r->s << 17;
    return ((r->s >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

static inline double render_normal(render_rng *r)
{
    double u = render_uniform(r), v = render_uniform(r);
    return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}

/* A float canvas, quantised to 8 bits with noise at the end. */
typedef struct render_canvas {
    int w, h;
    float *v;
} render_canvas;

static inline void render_background(render_canvas *c, double level)
{
    for (int y = 0; y < c->h; y++)
        for (int x = 0; x < c->w; x++)
            c->v[(size_t)y * c->w + x] =
                (float)(level * (0.8 + 0.4 * x / c->w) * (0.9 + 0.2 * y / c->h));
}

/* Disc of radius r blurred by a Gaussian PSF of sigma psf, peak `amp`,
 * integrated over each pixel (4x4 subsamples): radially symmetric, so its
 * centroid is (cx, cy) exactly. */
static inline void render_disc(render_canvas *c, double cx, double cy, double r, double psf,
                               double amp)
{
    int reach = (int)ceil(r + 4 * psf + 1);
    for (int y = (int)floor(cy) - reach; y <= (int)ceil(cy) + reach; y++) {
        if (y < 0 || y >= c->h)
            continue;
        for (int x = (int)floor(cx) - reach; x <= (int)ceil(cx) + reach; x++) {
            if (x < 0 || x >= c->w)
                continue;
            double acc = 0;
            for (int sy = 0; sy < 4; sy++)
                for (int sx = 0; sx < 4; sx++) {
                    double px = x - 0.375 + 0.25 * sx, py = y - 0.375 + 0.25 * sy;
                    double d = sqrt((px - cx) * (px - cx) + (py - cy) * (py - cy));
                    acc += 0.5 * erfc((d - r) / (sqrt(2.0) * psf));
                }
            c->v[(size_t)y * c->w + x] += (float)(amp * acc / 16);
        }
    }
}

/* A filled square (the LED), brightness `amp` above the background. */
static inline void render_square(render_canvas *c, int x0, int y0, int size, double amp)
{
    for (int y = y0; y < y0 + size; y++)
        for (int x = x0; x < x0 + size; x++)
            if (x >= 0 && y >= 0 && x < c->w && y < c->h)
                c->v[(size_t)y * c->w + x] += (float)amp;
}

/* Adds Gaussian read noise of `noise_sigma` DN and rounds to 8 bits. The
 * normal deviates come from a table of 2^20 (drawn once from the seeded
 * generator) read from a random offset each frame: the same statistics at
 * a fraction of the cost of drawing per pixel. */
static inline void render_quantise(const render_canvas *c, uint8_t *out, double noise_sigma,
                                   render_rng *rng)
{
    enum { TABLE = 1 << 20 };
    static float *table;
    if (!table) {
        render_rng tr = {0x9e3779b97f4a7c15ull};
        table = malloc(sizeof(float) * TABLE);
        for (size_t i = 0; i < TABLE; i++)
            table[i] = (float)render_normal(&tr);
    }
    size_t k = (size_t)(render_uniform(rng) * TABLE);
    size_t step = 1 + 2 * (size_t)(render_uniform(rng) * 64); /* odd: visits every entry */
    for (size_t i = 0; i < (size_t)c->w * c->h; i++) {
        double v = c->v[i] + noise_sigma * table[k];
        k = (k + step) & (TABLE - 1);
        out[i] = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : lround(v));
    }
}

/* A constant-curvature beam: clamp at (cx, cy) px, tangent angle phi (image
 * angle), curvature kappa (1/mm, positive bends toward the tangent turned
 * +90° in the image), scale mm_per_px. Position of arc s (mm) in px and in
 * the true beam frame (mm). */
static inline void beam_point(double cx, double cy, double phi, double kappa, double mm_per_px,
                              double s, double *x_px, double *y_px, double *bx, double *by)
{
    double X, Y;
    if (fabs(kappa) < 1e-12) {
        X = s;
        Y = 0;
    } else {
        X = sin(kappa * s) / kappa;
        Y = (1 - cos(kappa * s)) / kappa;
    }
    double tx = cos(phi), ty = sin(phi), nx = -ty, ny = tx;
    *x_px = cx + (X * tx + Y * nx) / mm_per_px;
    *y_px = cy + (X * ty + Y * ny) / mm_per_px;
    *bx = X;
    *by = Y;
}


/* Plane mm (u, v) -> image px through the row-major homography H. */
static inline void render_project(const double H[9], double u, double v, double *x, double *y)
{
    double w = H[6] * u + H[7] * v + H[8];
    *x = (H[0] * u + H[1] * v + H[2]) / w;
    *y = (H[3] * u + H[4] * v + H[5]) / w;
}

/* The tag36h11 tag `id` lying in the plane with its black square
 * [u0, u0 + size_mm] x [v0, v0 + size_mm] (mm), seen through H (plane mm ->
 * px, Hinv its inverse); 16x16 subsamples per pixel (edges placed to
 * 1/16 px: the corner refinement resolves a coarser grid). */
static inline void render_tag_plane(render_canvas *c, int id, const double H[9],
                                    const double Hinv[9], double u0, double v0, double size_mm,
                                    double white, double black)
{
    apriltag_family_t *tf = tag36h11_create();
    image_u8_t *im = apriltag_to_image(tf, id);
    int border = (im->width - tf->width_at_border) / 2;
    double cell = size_mm / tf->width_at_border;
    double ou = u0 - border * cell, ov = v0 - border * cell;
    int n = im->width;
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (int k = 0; k < 4; k++) {
        double x, y;
        render_project(H, ou + (k & 1) * n * cell, ov + (k >> 1) * n * cell, &x, &y);
        xmin = fmin(xmin, x);
        xmax = fmax(xmax, x);
        ymin = fmin(ymin, y);
        ymax = fmax(ymax, y);
    }
    for (int y = (int)floor(ymin) - 1; y <= (int)ceil(ymax) + 1; y++)
        for (int x = (int)floor(xmin) - 1; x <= (int)ceil(xmax) + 1; x++) {
            if (x < 0 || y < 0 || x >= c->w || y >= c->h)
                continue;
            double acc = 0;
            int hits = 0;
            for (int sy = 0; sy < 16; sy++)
                for (int sx = 0; sx < 16; sx++) {
                    double u, v;
                    render_project(Hinv, x - 15.0 / 32 + sx / 16.0, y - 15.0 / 32 + sy / 16.0, &u,
                                   &v);
                    double cu = (u - ou) / cell, cv = (v - ov) / cell;
                    if (cu < 0 || cv < 0 || cu >= n || cv >= n)
                        continue;
                    hits++;
                    acc += im->buf[(int)cv * im->stride + (int)cu] ? white : black;
                }
            if (hits)
                c->v[(size_t)y * c->w + x] =
                    (float)((acc + (256 - hits) * c->v[(size_t)y * c->w + x]) / 256);
        }
    image_u8_destroy(im);
    tag36h11_destroy(tf);
}

/* The tag square-on: black square's top-left corner at (x0, y0) px,
 * `cell` px per cell. */
static inline void render_tag(render_canvas *c, int id, double x0, double y0, double cell,
                              double white, double black)
{
    const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    render_tag_plane(c, id, I, I, x0, y0, 8 * cell, white, black);
}

#endif
