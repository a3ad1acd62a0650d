/* blob.c — bright regions (labelled by OpenCV, cv_shim) and their
 * sub-pixel centroids (ours). */
#include "cv_shim.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void trk_work_free(trk_work *w)
{
    trk_cv_destroy(w->cv);
    free(w->comp);
    memset(w, 0, sizeof *w);
}

static int grow(void **p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return 0;
    size_t n = *cap ? *cap : 256;
    while (n < need)
        n *= 2;
    void *q = realloc(*p, n * elem);
    if (!q)
        return -1;
    *p = q;
    *cap = n;
    return 0;
}

int trk_detect_blobs(const trk_image *im, int x0, int y0, int x1, int y1, int threshold,
                     double min_area, double max_area, trk_blob *out, int max_out,
                     trk_work *w)
{
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > im->width - 1) x1 = im->width - 1;
    if (y1 > im->height - 1) y1 = im->height - 1;
    if (x1 < x0 || y1 < y0 || max_out <= 0)
        return 0;
    trk_tiles_need(w->tiles, x0, y0, x1, y1);
    if (!w->cv && !(w->cv = trk_cv_create()))
        return -1;
    if (grow((void **)&w->comp, &w->cap_comp, (size_t)max_out, sizeof(trk_cv_component)))
        return -1;
    int n = trk_cv_components(w->cv, im->pix, im->width, im->height, im->stride, x0, y0, x1, y1,
                              threshold, min_area, max_area, w->comp, max_out);
    for (int i = 0; i < n; i++) {
        const trk_cv_component *c = &w->comp[i];
        /* Second moments of the pixel squares (+1/12: a pixel's own extent). */
        double cxx = c->mu20 + 1.0 / 12, cyy = c->mu02 + 1.0 / 12, cxy = c->mu11;
        double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
        double disc = sqrt(fmax(tr * tr / 4 - det, 0));
        double l1 = tr / 2 + disc, l2 = fmax(tr / 2 - disc, 1e-6);
        out[i] = (trk_blob){.x = c->wx, .y = c->wy, .area = c->area, .peak = c->peak,
                            .elongation = sqrt(l1 / l2),
                            .x0 = c->x0, .y0 = c->y0, .x1 = c->x1, .y1 = c->y1};
    }
    return n;
}

static inline double sample_at(const trk_image *im, double x, double y)
{
    int x0 = (int)floor(x), y0 = (int)floor(y);
    if (x0 < 0 || y0 < 0 || x0 + 1 >= im->width || y0 + 1 >= im->height)
        return -1;
    double fx = x - x0, fy = y - y0;
    const uint8_t *r0 = im->pix + (size_t)y0 * im->stride, *r1 = r0 + im->stride;
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
           fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

double trk_image_sample(const trk_image *im, double x, double y)
{
    return sample_at(im, x, y);
}

/* The k-th smallest (from 0) of the values counted in hist[0..n_bins). */
static int ranked(const unsigned *hist, int n_bins, size_t k)
{
    size_t acc = 0;
    int v = 0;
    while (v < n_bins - 1 && (acc += hist[v]) <= k)
        v++;
    return v;
}

/* Median of the `n` values counted in `hist` (the mean of the two middle
 * ones for even n, as a sort would give). */
static double hist_median(const unsigned *hist, int n_bins, size_t n)
{
    if (n % 2)
        return ranked(hist, n_bins, n / 2);
    return 0.5 * (ranked(hist, n_bins, n / 2 - 1) + ranked(hist, n_bins, n / 2));
}

static int nearer_to_other(double px, double py, double cx, double cy, const double *others,
                           size_t n_others)
{
    double d0 = (px - cx) * (px - cx) + (py - cy) * (py - cy);
    for (size_t k = 0; k < n_others; k++) {
        double dx = px - others[2 * k], dy = py - others[2 * k + 1];
        if (dx * dx + dy * dy < d0)
            return 1;
    }
    return 0;
}

/* Background and noise from the ring radius+1 .. radius+3 around (cx, cy). */
static int ring_background(const trk_image *im, double cx, double cy, double radius,
                           const double *others, size_t n_others, trk_work *w,
                           double *bg, double *sigma)
{
    double r_in = radius + 1.0, r_out = radius + 3.0;
    int xa = (int)floor(cx - r_out), xb = (int)ceil(cx + r_out);
    int ya = (int)floor(cy - r_out), yb = (int)ceil(cy + r_out);
    size_t n = 0;
    memset(w->ring_hist, 0, sizeof w->ring_hist);
    memset(w->dev_hist, 0, sizeof w->dev_hist);
    for (int y = ya; y <= yb; y++) {
        if (y < 0 || y >= im->height)
            continue;
        for (int x = xa; x <= xb; x++) {
            if (x < 0 || x >= im->width)
                continue;
            double d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
            if (d2 < r_in * r_in || d2 > r_out * r_out)
                continue;
            if (nearer_to_other(x, y, cx, cy, others, n_others))
                continue;
            w->ring_hist[im->pix[(size_t)y * im->stride + x]]++;
            n++;
        }
    }
    if (n < 8)
        return -1;
    *bg = hist_median(w->ring_hist, 256, n);
    /* |value - bg| doubled is an integer (bg is one or a half): the
     * deviations' median from their histogram, exactly. */
    int bg2 = (int)lround(2 * *bg);
    for (int v = 0; v < 256; v++)
        w->dev_hist[abs(2 * v - bg2)] += w->ring_hist[v];
    /* MAD -> sigma for Gaussian noise; 8-bit quantisation floors it. */
    *sigma = fmax(1.4826 * 0.5 * hist_median(w->dev_hist, 511, n), 1.0 / sqrt(12.0));
    return 0;
}

/* Iterated soft-window centroid of (pixel - bg) from (x, y); returns 0 on
 * convergence with the position, the noise variance per axis and the
 * signal. With floor_fraction > 0 the weights are (pixel - bg - floor)+,
 * floor = floor_fraction x (peak - bg): only the upper part of the spot
 * counts, which a dimmer structure touching it (the clamp face, a motion
 * tail) does not reach. */
static int centroid_iterate(const trk_image *im, double x, double y, double radius_px, double bg,
                            double noise, double floor_fraction, const double *others,
                            size_t n_others, double *out_x, double *out_y, double *var,
                            double *signal)
{
    double cx = x, cy = y;
    double floor_dn = 0;
    if (floor_fraction > 0) {
        int xa = (int)floor(cx - radius_px), xb = (int)ceil(cx + radius_px);
        int ya = (int)floor(cy - radius_px), yb = (int)ceil(cy + radius_px);
        double peak = bg;
        for (int py = ya; py <= yb; py++)
            for (int px = xa; px <= xb; px++)
                if (px >= 0 && py >= 0 && px < im->width && py < im->height &&
                    im->pix[(size_t)py * im->stride + px] > peak)
                    peak = im->pix[(size_t)py * im->stride + px];
        floor_dn = floor_fraction * (peak - bg);
    }
    for (int iter = 0; iter < 12; iter++) {
        int xa = (int)floor(cx - radius_px - 1), xb = (int)ceil(cx + radius_px + 1);
        int ya = (int)floor(cy - radius_px - 1), yb = (int)ceil(cy + radius_px + 1);
        if (xa < 0 || ya < 0 || xb >= im->width || yb >= im->height)
            return -1; /* too close to the edge for an unbiased window */
        double sw = 0, swx = 0, swy = 0, s2x = 0, s2y = 0;
        /* Soft edge: the weight is the pixel's approximate overlap with the
         * disc, so the window moves continuously with the centre and the
         * estimate has no pixel-locking. Only the edge band r -+ 0.5 needs
         * the square root: inside it the weight is 1, outside 0. */
        double r_full = radius_px - 0.5, r_none = radius_px + 0.5;
        double full2 = r_full > 0 ? r_full * r_full : -1.0, none2 = r_none * r_none;
        for (int py = ya; py <= yb; py++) {
            const uint8_t *row = im->pix + (size_t)py * im->stride;
            double dy = py - cy;
            for (int px = xa; px <= xb; px++) {
                double dx = px - cx, d2 = dx * dx + dy * dy;
                if (d2 >= none2)
                    continue;
                double m = d2 <= full2 ? 1.0 : r_none - sqrt(d2);
                if (m <= 0)
                    continue;
                if (m > 1)
                    m = 1;
                if (n_others && nearer_to_other(px, py, cx, cy, others, n_others))
                    continue;
                double v = row[px] - bg - floor_dn;
                if (floor_dn > 0 && v < 0)
                    v = 0;
                v *= m;
                sw += v;
                swx += v * dx;
                swy += v * dy;
                s2x += m * m * dx * dx;
                s2y += m * m * dy * dy;
            }
        }
        if (sw <= 0)
            return -1;
        double sx = swx / sw, sy = swy / sw;
        cx += sx;
        cy += sy;
        if (fabs(cx - x) > radius_px || fabs(cy - y) > radius_px)
            return -1; /* ran away: not a compact spot */
        if (sx * sx + sy * sy < 0.005 * 0.005 || iter == 11) {
            *out_x = cx;
            *out_y = cy;
            *var = noise * noise * 0.5 * (s2x + s2y) / (sw * sw);
            *signal = sw;
            return 0;
        }
    }
    return -1;
}

/* Centroid and its 1-sigma: the noise propagated, plus the shift of the
 * centroid when the window grows by a pixel (a spot distorted by its
 * surroundings or by compression moves; a clean one does not). */
static int centroid_with_sigma(const trk_image *im, double x, double y, double radius_px,
                               double bg, double noise, double floor_fraction,
                               const double *others, size_t n_others, trk_centroid *c)
{
    double var, signal, x2, y2, var2, signal2;
    if (centroid_iterate(im, x, y, radius_px, bg, noise, floor_fraction, others, n_others, &c->x,
                         &c->y, &var, &signal))
        return -1;
    double sys2 = 0;
    if (!centroid_iterate(im, c->x, c->y, radius_px + 1, bg, noise, floor_fraction, others,
                          n_others, &x2, &y2, &var2, &signal2))
        sys2 = 0.5 * ((x2 - c->x) * (x2 - c->x) + (y2 - c->y) * (y2 - c->y));
    c->sigma_px = sqrt(var + sys2);
    c->background = bg;
    c->signal = signal;
    c->ok = 1;
    return sys2 > fmax(4 * var, 0.05 * 0.05); /* 1: the surroundings pull it */
}

/* Marker edges along rays (the pulled case): the radius along each of
 * EDGE_RAYS directions where the profile crosses half-way between the
 * spot's inside and what lies just outside it on that ray, and a circle
 * fitted through those edge points. A marker covers what lies behind it,
 * so a lit clamp face, a bevel or the beam beside it only changes the
 * level outside the edge on its own rays: each ray's own half level keeps
 * the edge where it is, where a window centroid weighs that light in
 * (measured: the clamp marker of unimorph-curl, 0.3 mm/px, -0.23 px in x
 * with the upper-part centroid; see trk_refine_centroid). */
#define EDGE_RAYS 24
#define EDGE_STEP 0.25

/* The edge radius along direction (ux, uy) from (cx, cy); -1 when the ray
 * shows no edge (no fall from the inside, or it reaches another centre). */
static double ray_edge(const trk_image *im, double cx, double cy, double ux, double uy,
                       double radius_px, const double *others, size_t n_others)
{
    double r_lo = 0.35 * radius_px, r_in = 0.6 * radius_px, r_hi = radius_px + 1.5;
    double prof[64];
    int np = 0, n_in = 0;
    double inside = 0, lowest = INFINITY;
    for (double r = r_lo; r <= r_hi + 1e-9 && np < 64; r += EDGE_STEP) {
        double v = sample_at(im, cx + r * ux, cy + r * uy);
        if (v < 0)
            return -1;
        prof[np++] = v;
        if (r <= r_in) {
            inside += v;
            n_in++;
        } else if (v < lowest)
            lowest = v;
    }
    if (n_others && nearer_to_other(cx + r_hi * ux, cy + r_hi * uy, cx, cy, others, n_others))
        return -1;
    inside /= n_in;
    double level = 0.5 * (inside + lowest), r_cross = -1;
    for (int pass = 0; pass < 2; pass++) {
        r_cross = -1;
        for (int i = n_in; i < np; i++)
            if (prof[i] < level && prof[i - 1] >= level) {
                double f = (prof[i - 1] - level) / (prof[i - 1] - prof[i]);
                r_cross = r_lo + (i - 1 + f) * EDGE_STEP;
                break;
            }
        if (r_cross < 0 || pass)
            break;
        /* What lies just outside this ray's edge sets its half level. */
        double outside = sample_at(im, cx + (r_cross + 1.0) * ux, cy + (r_cross + 1.0) * uy);
        if (outside < 0 || inside - outside < 0.25 * (inside - lowest))
            return -1;
        level = 0.5 * (inside + outside);
    }
    return r_cross;
}

/* Circle r_k = R + dx cos t_k + dy sin t_k through the rays' edges (least
 * squares, rays more than 0.75 px from the median radius left out),
 * re-centred until it settles. 0 with the centre and its 1-sigma. */
static int edge_fit(const trk_image *im, double x, double y, double radius_px,
                    const double *others, size_t n_others, double *out_x, double *out_y,
                    double *sigma)
{
    double cx = x, cy = y, r[EDGE_RAYS], sorted[EDGE_RAYS], u[EDGE_RAYS][2];
    for (int k = 0; k < EDGE_RAYS; k++) {
        u[k][0] = cos(2 * M_PI * k / EDGE_RAYS);
        u[k][1] = sin(2 * M_PI * k / EDGE_RAYS);
    }
    for (int iter = 0; iter < 6; iter++) {
        int n = 0;
        for (int k = 0; k < EDGE_RAYS; k++) {
            r[k] = ray_edge(im, cx, cy, u[k][0], u[k][1], radius_px, others, n_others);
            if (r[k] > 0)
                sorted[n++] = r[k];
        }
        if (n < EDGE_RAYS * 3 / 4)
            return -1;
        for (int i = 1; i < n; i++) /* insertion sort: 32 values */
            for (int j = i; j > 0 && sorted[j] < sorted[j - 1]; j--) {
                double tmp = sorted[j];
                sorted[j] = sorted[j - 1];
                sorted[j - 1] = tmp;
            }
        double median = sorted[n / 2];
        double A[3][3] = {{0}}, b[3] = {0};
        int used = 0;
        for (int k = 0; k < EDGE_RAYS; k++) {
            if (r[k] <= 0 || fabs(r[k] - median) > 0.75)
                continue;
            double a[3] = {1, u[k][0], u[k][1]};
            for (int i = 0; i < 3; i++) {
                for (int j = 0; j < 3; j++)
                    A[i][j] += a[i] * a[j];
                b[i] += a[i] * r[k];
            }
            used++;
        }
        if (used < EDGE_RAYS * 3 / 4)
            return -1;
        /* Cramer's rule on the 3 x 3 normal equations. */
        double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) -
                     A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                     A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
        if (fabs(det) < 1e-9)
            return -1;
        double p[3];
        for (int c = 0; c < 3; c++) {
            double M[3][3];
            memcpy(M, A, sizeof M);
            for (int i = 0; i < 3; i++)
                M[i][c] = b[i];
            p[c] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                    M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                    M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
        }
        cx += p[1];
        cy += p[2];
        if (fabs(cx - x) > radius_px || fabs(cy - y) > radius_px)
            return -1;
        /* Each step shrinks the next ~15 times (measured): after one under
         * 0.03 px the rest is under 0.002 px. */
        if (p[1] * p[1] + p[2] * p[2] < 0.03 * 0.03 || iter == 5) {
            double ss = 0;
            for (int k = 0; k < EDGE_RAYS; k++) {
                if (r[k] > 0 && fabs(r[k] - median) <= 0.75) {
                    double e = r[k] - p[0] - p[1] * u[k][0] - p[2] * u[k][1];
                    ss += e * e;
                }
            }
            *out_x = cx;
            *out_y = cy;
            *sigma = sqrt(ss / (used > 3 ? used - 3 : 1) * 2.0 / used);
            return 0;
        }
    }
    return -1;
}

trk_centroid trk_refine_centroid(const trk_image *im, double x, double y, double radius_px,
                                 const double *others, size_t n_others, trk_work *w)
{
    trk_centroid c = {x, y, NAN, NAN, 0, 0, 0};
    double bg, noise;
    if (ring_background(im, x, y, radius_px, others, n_others, w, &bg, &noise))
        return c;
    int pulled = centroid_with_sigma(im, x, y, radius_px, bg, noise, 0.0, others, n_others, &c);
    if (pulled < 0)
        return (trk_centroid){x, y, NAN, NAN, 0, 0, 0};
    if (pulled) {
        /* Something beside the marker leans on its window: the marker's
         * own edges (the clamp marker of unimorph-curl, 0.3 mm/px: -0.23 -> 0.01 px in x at
         * rest). */
        double ex, ey, es;
        if (!edge_fit(im, c.x, c.y, radius_px, others, n_others, &ex, &ey, &es)) {
            c.x = ex;
            c.y = ey;
            c.sigma_px = fmax(es, 0.01);
            return c;
        }
        /* No clean edge all round: weigh only the spot's upper part
         * (measured on a marker against a lit clamp face: 0.40 -> 0.23 px
         * RMS). */
        trk_centroid upper;
        if (centroid_with_sigma(im, c.x, c.y, radius_px, bg, noise, 0.3, others, n_others,
                                &upper) >= 0)
            c = upper;
    }
    return c;
}

int trk_image_background(const trk_image *im, double *median, double *sigma, double *bright)
{
    /* Histograms of the values and of the differences of horizontal
     * neighbours (their spread is the pixel noise, whatever the lighting
     * gradient). */
    double hist[256], diff[256];
    if (trk_cv_histograms(im->pix, im->width, im->height, im->stride, hist, diff))
        return -1;
    double n = 0, n_diff = 0;
    for (int v = 0; v < 256; v++) {
        n += hist[v];
        n_diff += diff[v];
    }
    double acc = 0;
    int med = 0, mad = 0, hi = 255;
    for (med = 0; med < 255 && (acc += hist[med]) * 2 < n; med++)
        ;
    acc = 0;
    for (mad = 0; mad < 255 && (acc += diff[mad]) * 2 < n_diff; mad++)
        ;
    acc = 0;
    for (hi = 255; hi > 0 && (acc += hist[hi]) * 1000 < n; hi--)
        ;
    *median = med;
    /* median |a - b| of two N(0, s) samples = 0.954 s */
    *sigma = fmax(mad / 0.954, 0.5);
    *bright = hi;
    return 0;
}
