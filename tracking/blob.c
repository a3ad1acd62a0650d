/* blob.c — bright-region labelling and sub-pixel centroids. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void trk_work_free(trk_work *w)
{
    free(w->runs);
    free(w->acc);
    free(w->ring);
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

/* Union-find over runs; parent index lives in runs[4*i+3]. */
static int run_root(int *runs, int i)
{
    while (runs[4 * i + 3] != i) {
        runs[4 * i + 3] = runs[4 * runs[4 * i + 3] + 3];
        i = runs[4 * i + 3];
    }
    return i;
}

static void run_union(int *runs, int a, int b)
{
    a = run_root(runs, a);
    b = run_root(runs, b);
    if (a < b)
        runs[4 * b + 3] = a;
    else if (b < a)
        runs[4 * a + 3] = b;
}

/* Accumulators per root run: n, sum I, sum I x, sum I y, sum x, sum y,
 * sum xx, sum yy, sum xy, peak, bbox x0 y0 x1 y1. */
enum { ACC_N, ACC_I, ACC_IX, ACC_IY, ACC_X, ACC_Y, ACC_XX, ACC_YY, ACC_XY, ACC_PEAK,
       ACC_X0, ACC_Y0, ACC_X1, ACC_Y1, ACC_SIZE };

int trk_detect_blobs(const trk_image *im, int x0, int y0, int x1, int y1, int threshold,
                     double min_area, double max_area, trk_blob *out, int max_out,
                     trk_work *w)
{
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > im->width - 1) x1 = im->width - 1;
    if (y1 > im->height - 1) y1 = im->height - 1;
    if (x1 < x0 || y1 < y0)
        return 0;
    w->n_runs = 0;
    size_t prev_start = 0, prev_end = 0; /* runs of the previous row */
    for (int y = y0; y <= y1; y++) {
        const uint8_t *row = im->pix + (size_t)y * im->stride;
        size_t row_start = w->n_runs;
        int x = x0;
        while (x <= x1) {
            while (x <= x1 && row[x] <= threshold)
                x++;
            if (x > x1)
                break;
            int start = x;
            while (x <= x1 && row[x] > threshold)
                x++;
            if (grow((void **)&w->runs, &w->cap_runs, 4 * (w->n_runs + 1), sizeof(int)))
                return -1;
            int i = (int)w->n_runs++;
            int *r = w->runs + 4 * i;
            r[0] = y;
            r[1] = start;
            r[2] = x - 1;
            r[3] = i;
            /* 8-connectivity with the runs of the previous row. */
            for (size_t k = prev_start; k < prev_end; k++) {
                const int *p = w->runs + 4 * k;
                if (p[2] + 1 < start)
                    continue;
                if (p[1] - 1 > x - 1)
                    break;
                run_union(w->runs, (int)k, i);
            }
        }
        prev_start = row_start;
        prev_end = w->n_runs;
    }
    if (grow((void **)&w->acc, &w->cap_acc, ACC_SIZE * (w->n_runs + 1), sizeof(double)))
        return -1;
    for (size_t i = 0; i < w->n_runs; i++) {
        int root = run_root(w->runs, (int)i);
        double *a = w->acc + ACC_SIZE * (size_t)root;
        const int *r = w->runs + 4 * i;
        if (root == (int)i) {
            memset(a, 0, ACC_SIZE * sizeof(double));
            a[ACC_X0] = r[1];
            a[ACC_Y0] = r[0];
            a[ACC_X1] = r[2];
            a[ACC_Y1] = r[0];
        }
        const uint8_t *row = im->pix + (size_t)r[0] * im->stride;
        double yy = r[0];
        for (int x = r[1]; x <= r[2]; x++) {
            double v = row[x] - threshold;
            a[ACC_N] += 1;
            a[ACC_I] += v;
            a[ACC_IX] += v * x;
            a[ACC_IY] += v * yy;
            a[ACC_X] += x;
            a[ACC_Y] += yy;
            a[ACC_XX] += (double)x * x;
            a[ACC_YY] += yy * yy;
            a[ACC_XY] += x * yy;
            if (row[x] > a[ACC_PEAK])
                a[ACC_PEAK] = row[x];
        }
        if (r[1] < a[ACC_X0]) a[ACC_X0] = r[1];
        if (r[2] > a[ACC_X1]) a[ACC_X1] = r[2];
        if (r[0] > a[ACC_Y1]) a[ACC_Y1] = r[0];
    }
    int n_out = 0;
    for (size_t i = 0; i < w->n_runs && n_out < max_out; i++) {
        if (run_root(w->runs, (int)i) != (int)i)
            continue;
        const double *a = w->acc + ACC_SIZE * i;
        if (a[ACC_N] < min_area || a[ACC_N] > max_area || a[ACC_I] <= 0)
            continue;
        trk_blob *b = out + n_out++;
        double n = a[ACC_N];
        double mx = a[ACC_X] / n, my = a[ACC_Y] / n;
        double cxx = a[ACC_XX] / n - mx * mx + 1.0 / 12;
        double cyy = a[ACC_YY] / n - my * my + 1.0 / 12;
        double cxy = a[ACC_XY] / n - mx * my;
        double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
        double disc = sqrt(fmax(tr * tr / 4 - det, 0));
        double l1 = tr / 2 + disc, l2 = fmax(tr / 2 - disc, 1e-6);
        b->x = a[ACC_IX] / a[ACC_I];
        b->y = a[ACC_IY] / a[ACC_I];
        b->area = n;
        b->peak = a[ACC_PEAK];
        b->elongation = sqrt(l1 / l2);
        b->x0 = (int)a[ACC_X0];
        b->y0 = (int)a[ACC_Y0];
        b->x1 = (int)a[ACC_X1];
        b->y1 = (int)a[ACC_Y1];
    }
    return n_out;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Median (sorts `v` in place). */
static double median_of(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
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
            if (grow((void **)&w->ring, &w->cap_ring, n + 1, sizeof(double)))
                return -1;
            w->ring[n++] = im->pix[(size_t)y * im->stride + x];
        }
    }
    if (n < 8)
        return -1;
    *bg = median_of(w->ring, n);
    for (size_t i = 0; i < n; i++)
        w->ring[i] = fabs(w->ring[i] - *bg);
    /* MAD -> sigma for Gaussian noise; 8-bit quantisation floors it. */
    *sigma = fmax(1.4826 * median_of(w->ring, n), 1.0 / sqrt(12.0));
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
        for (int py = ya; py <= yb; py++) {
            const uint8_t *row = im->pix + (size_t)py * im->stride;
            for (int px = xa; px <= xb; px++) {
                double dx = px - cx, dy = py - cy;
                /* Soft edge: the weight is the pixel's approximate overlap
                 * with the disc, so the window moves continuously with the
                 * centre and the estimate has no pixel-locking. */
                double m = radius_px + 0.5 - sqrt(dx * dx + dy * dy);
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

trk_centroid trk_refine_centroid(const trk_image *im, double x, double y, double radius_px,
                                 const double *others, size_t n_others, trk_work *w)
{
    trk_centroid c = {x, y, NAN, NAN, 0, 0};
    double bg, noise;
    if (ring_background(im, x, y, radius_px, others, n_others, w, &bg, &noise))
        return c;
    int pulled = centroid_with_sigma(im, x, y, radius_px, bg, noise, 0.0, others, n_others, &c);
    if (pulled < 0)
        return (trk_centroid){x, y, NAN, NAN, 0, 0};
    if (pulled) {
        /* Something dimmer than the marker touches it: weigh only the
         * spot's upper part (measured on a marker against a lit clamp
         * face: 0.40 -> 0.23 px RMS). */
        trk_centroid upper;
        if (centroid_with_sigma(im, c.x, c.y, radius_px, bg, noise, 0.3, others, n_others,
                                &upper) >= 0)
            c = upper;
    }
    return c;
}

void trk_image_background(const trk_image *im, double *median, double *sigma, double *bright)
{
    /* Histograms of a subsample: values, and differences of horizontal
     * neighbours (their spread is the pixel noise, whatever the lighting
     * gradient). */
    unsigned long hist[256] = {0}, diff[256] = {0};
    unsigned long n = 0;
    for (int y = 0; y < im->height; y += 4) {
        const uint8_t *row = im->pix + (size_t)y * im->stride;
        for (int x = (y / 4) % 4; x + 1 < im->width; x += 4) {
            hist[row[x]]++;
            diff[abs(row[x + 1] - row[x])]++;
            n++;
        }
    }
    unsigned long acc = 0;
    int med = 0, mad = 0, hi = 255;
    for (med = 0; med < 255 && (acc += hist[med]) * 2 < n; med++)
        ;
    acc = 0;
    for (mad = 0; mad < 255 && (acc += diff[mad]) * 2 < n; mad++)
        ;
    acc = 0;
    for (hi = 255; hi > 0 && (acc += hist[hi]) * 1000 < n; hi--)
        ;
    *median = med;
    /* median |a - b| of two N(0, s) samples = 0.954 s */
    *sigma = fmax(mad / 0.954, 0.5);
    *bright = hi;
}
