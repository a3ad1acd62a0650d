/* blob.c — bright regions (labelled by OpenCV, cv_shim) and their
 * sub-pixel centroids (ours). */
#include "cv_shim.h"
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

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
                     double min_area, double max_area, double shape_min_area, trk_blob *out,
                     int max_out, trk_work *w)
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
                              threshold, min_area, max_area, shape_min_area, w->comp, max_out);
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

/* 1 when pixel x of the row dy below the centre (cx, .) lies within the
 * disc d² <= lim (inclusive) or d² < lim (strict). */
static inline int in_disc(double cx, int x, double dy, double lim, int strict)
{
    double dx = x - cx, d2 = dx * dx + dy * dy;
    return strict ? d2 < lim : d2 <= lim;
}

/* The run [*a, *b] of the pixels x in [lo, hi] of that row inside the
 * disc (*a > *b: none). The rounded d² grows with |dx|, so they form one
 * run: a guess from the square root, then the exact test at its ends,
 * which makes the run exactly the pixels the test accepts. */
static void disc_run(double cx, double dy, double lim, int strict, int lo, int hi, int *a, int *b)
{
    double h2 = lim - dy * dy;
    *a = hi + 1;
    *b = hi;
    if (h2 < 0 || lo > hi)
        return; /* then every dx² + dy² >= dy² > lim */
    double h = sqrt(h2);
    int x = (int)(cx - h), y = (int)(cx + h); /* within a pixel: the ends are tested */
    x = x < lo ? lo : x > hi ? hi : x;
    while (x > lo && in_disc(cx, x - 1, dy, lim, strict))
        x--;
    while (x <= hi && !in_disc(cx, x, dy, lim, strict))
        x++;
    if (x > hi)
        return;
    y = y < x ? x : y > hi ? hi : y;
    while (y < hi && in_disc(cx, y + 1, dy, lim, strict))
        y++;
    while (y > x && !in_disc(cx, y, dy, lim, strict))
        y--;
    *a = x;
    *b = y;
}

/* The ring's histogram: counts of each value, and the range they span. */
typedef struct ring_values {
    unsigned *hist; /* [256] */
    size_t n;
    int lo, hi;     /* least and greatest value counted */
} ring_values;

/* Pixels [x0, x1] of row y counted in the ring's histogram, those nearer
 * to another centre left out. */
static void ring_count(const trk_image *im, int y, int x0, int x1, double cx, double cy,
                       const double *others, size_t n_others, ring_values *r)
{
    const uint8_t *row = im->pix + (size_t)y * im->stride;
    for (int x = x0; x <= x1; x++) {
        if (n_others && trk_nearer_to_other(x, y, cx, cy, others, n_others))
            continue;
        int v = row[x];
        r->hist[v]++;
        r->n++;
        r->lo = v < r->lo ? v : r->lo;
        r->hi = v > r->hi ? v : r->hi;
    }
}

/* Background and noise from the ring radius+1 .. radius+3 around (cx, cy):
 * the pixels with (radius+1)² <= d² <= (radius+3)², row by row the run of
 * the outer disc less that of the inner one. */
static int ring_background(const trk_image *im, double cx, double cy, double radius,
                           const double *others, size_t n_others, trk_work *w,
                           double *bg, double *sigma)
{
    double r_in = radius + 1.0, r_out = radius + 3.0;
    int xa = (int)floor(cx - r_out), xb = (int)ceil(cx + r_out);
    int ya = (int)floor(cy - r_out), yb = (int)ceil(cy + r_out);
    xa = xa < 0 ? 0 : xa;
    xb = xb > im->width - 1 ? im->width - 1 : xb;
    ya = ya < 0 ? 0 : ya;
    yb = yb > im->height - 1 ? im->height - 1 : yb;
    ring_values r = {w->ring_hist, 0, 255, 0};
    memset(w->ring_hist, 0, sizeof w->ring_hist);
    for (int y = ya; y <= yb; y++) {
        double dy = y - cy;
        int a, b, ia, ib;
        disc_run(cx, dy, r_out * r_out, 0, xa, xb, &a, &b);
        if (a > b)
            continue;
        disc_run(cx, dy, r_in * r_in, 1, a, b, &ia, &ib);
        if (ia > ib) { /* the row misses the hole */
            ring_count(im, y, a, b, cx, cy, others, n_others, &r);
            continue;
        }
        ring_count(im, y, a, ia - 1, cx, cy, others, n_others, &r);
        ring_count(im, y, ib + 1, b, cx, cy, others, n_others, &r);
    }
    if (r.n < 8)
        return -1;
    /* Only the bins from the least to the greatest value counted are
     * read (the ring spans a few tens of values). */
    int span = r.hi - r.lo + 1;
    *bg = r.lo + hist_median(w->ring_hist + r.lo, span, r.n);
    /* |value - bg| doubled is an integer (bg is one or a half), at most
     * 2 (hi - lo): the deviations' median from their histogram, exactly. */
    int bg2 = (int)lround(2 * *bg), n_dev = 2 * span - 1;
    memset(w->dev_hist, 0, (size_t)n_dev * sizeof *w->dev_hist);
    for (int v = r.lo; v <= r.hi; v++)
        w->dev_hist[abs(2 * v - bg2)] += w->ring_hist[v];
    /* MAD -> sigma for Gaussian noise; 8-bit quantisation floors it. */
    *sigma = fmax(1.4826 * 0.5 * hist_median(w->dev_hist, n_dev, r.n), 1.0 / sqrt(12.0));
    return 0;
}

/* The soft-window centroid's sums: of the weights v, of v dx, v dy, and of
 * m² dx², m² dy² (for the noise propagation). */
typedef struct soft_sums {
    double sw, swx, swy, s2x, s2y;
} soft_sums;

/* Row py - cy = dy, pixels [xa, xb], added to the sums. Soft edge: the
 * weight is the pixel's approximate overlap with the disc, m = r + 1/2 - d
 * clamped to [0, 1] (1 inside r - 1/2, 0 past r + 1/2), so the window
 * moves continuously with the centre and the estimate has no
 * pixel-locking. A pixel's weight is (value - level) m, its negative part
 * cut off when `clip` (a floor is set: only the spot's upper part
 * counts).
 *
 * Speed: the row's sums of v, v dx, m² and m² dx² are formed in single
 * precision (a row has tens of terms: their relative error ~1e-7 moves a
 * centroid by ~1e-6 px) and added to the window's double sums;
 * dy, constant along the row, multiplies in there. With SSE2 four pixels
 * at a time and no branch on the distance: a refinement (both centroids
 * and the ring, clean 6 px markers) takes 2.7 us against 4.7 with the
 * per-pixel loop in double that branched on the distance (mispredicted
 * wherever the disc's edge crosses a row); positions move by <= 1e-6 px. */
#ifdef __SSE2__
static inline float sum_lanes(__m128 v)
{
    __m128 h = _mm_add_ps(v, _mm_movehl_ps(v, v));              /* l0 + l2, l1 + l3 */
    return _mm_cvtss_f32(_mm_add_ss(h, _mm_shuffle_ps(h, h, 1))); /* + each other */
}

static void soft_row(const uint8_t *row, int xa, int xb, double dy, double cx, double level,
                     int clip, double radius_px, soft_sums *s)
{
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), four = _mm_set1_ps(4.0f);
    const __m128 lane = _mm_setr_ps(0, 1, 2, 3);
    const __m128 rn = _mm_set1_ps((float)(radius_px + 0.5)), d2y = _mm_set1_ps((float)(dy * dy));
    const __m128 lv = _mm_set1_ps((float)level);
    __m128 dx = _mm_add_ps(_mm_set1_ps((float)(xa - cx)), lane);
    __m128 av = zero, avx = zero, am2 = zero, am2x2 = zero;
    for (int px = xa; px <= xb; px += 4) {
        int left = xb - px + 1; /* pixels of the row from px on */
        int32_t w = 0;
        if (left >= 4)
            memcpy(&w, row + px, 4);
        else
            for (int k = 0; k < left; k++) /* not past the row's end */
                w |= (int32_t)row[px + k] << (8 * k);
        __m128i i = _mm_unpacklo_epi8(_mm_cvtsi32_si128(w), _mm_setzero_si128());
        __m128 val = _mm_cvtepi32_ps(_mm_unpacklo_epi16(i, _mm_setzero_si128()));
        __m128 m = _mm_sub_ps(rn, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(dx, dx), d2y)));
        m = _mm_min_ps(_mm_max_ps(m, zero), one);
        if (left < 4) /* lanes past the row's end weigh nothing */
            m = _mm_and_ps(m, _mm_cmplt_ps(lane, _mm_set1_ps((float)left)));
        __m128 v = _mm_sub_ps(val, lv);
        if (clip)
            v = _mm_max_ps(v, zero);
        v = _mm_mul_ps(v, m);
        __m128 m2 = _mm_mul_ps(m, m);
        av = _mm_add_ps(av, v);
        avx = _mm_add_ps(avx, _mm_mul_ps(v, dx));
        am2 = _mm_add_ps(am2, m2);
        am2x2 = _mm_add_ps(am2x2, _mm_mul_ps(m2, _mm_mul_ps(dx, dx)));
        dx = _mm_add_ps(dx, four);
    }
    double sv = sum_lanes(av), sm2 = sum_lanes(am2);
    s->sw += sv;
    s->swx += sum_lanes(avx);
    s->swy += sv * dy;
    s->s2x += sum_lanes(am2x2);
    s->s2y += sm2 * dy * dy;
}
#else
static void soft_row(const uint8_t *row, int xa, int xb, double dy, double cx, double level,
                     int clip, double radius_px, soft_sums *s)
{
    float r_none = (float)(radius_px + 0.5), dy2 = (float)(dy * dy), lv = (float)level;
    float sv = 0, svx = 0, sm2 = 0, sm2x2 = 0;
    for (int px = xa; px <= xb; px++) {
        float dx = (float)(px - cx), m = r_none - sqrtf(dx * dx + dy2);
        m = m < 0 ? 0 : m > 1 ? 1 : m;
        float v = row[px] - lv;
        v = (clip && v < 0 ? 0 : v) * m;
        sv += v;
        svx += v * dx;
        sm2 += m * m;
        sm2x2 += m * m * dx * dx;
    }
    s->sw += sv;
    s->swx += svx;
    s->swy += (double)sv * dy;
    s->s2x += sm2x2;
    s->s2y += (double)sm2 * dy * dy;
}
#endif

/* soft_row with the pixels nearer to another centre left out (a close
 * neighbour's own pixels): those nearer to a centre than to (cx, cy) lie
 * on one side of a line, so the pixels kept form one run of the row. */
static void soft_row_excluding(const uint8_t *row, int xa, int xb, int py, double cx, double cy,
                               double level, int clip, double radius_px, const double *others,
                               size_t n_others, soft_sums *s)
{
    while (xa <= xb && trk_nearer_to_other(xa, py, cx, cy, others, n_others))
        xa++;
    while (xb >= xa && trk_nearer_to_other(xb, py, cx, cy, others, n_others))
        xb--;
    if (xa <= xb)
        soft_row(row, xa, xb, py - cy, cx, level, clip, radius_px, s);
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
        soft_sums sum = {0, 0, 0, 0, 0};
        for (int py = ya; py <= yb; py++) {
            const uint8_t *row = im->pix + (size_t)py * im->stride;
            if (n_others)
                soft_row_excluding(row, xa, xb, py, cx, cy, bg + floor_dn, floor_dn > 0,
                                   radius_px, others, n_others, &sum);
            else
                soft_row(row, xa, xb, py - cy, cx, bg + floor_dn, floor_dn > 0, radius_px, &sum);
        }
        double sw = sum.sw, swx = sum.swx, swy = sum.swy, s2x = sum.s2x, s2y = sum.s2y;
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
    trk_centroid c = {x, y, NAN, NAN, 0, 0, 0};
    double bg, noise;
    if (ring_background(im, x, y, radius_px, others, n_others, w, &bg, &noise))
        return c;
    int pulled = centroid_with_sigma(im, x, y, radius_px, bg, noise, 0.0, others, n_others, &c);
    if (pulled < 0)
        return (trk_centroid){x, y, NAN, NAN, 0, 0, 0};
    if (pulled) {
        trk_tiles_need_around(w->tiles, x, y, TRK_PULLED_REACH(radius_px));
        /* Something beside the marker leans on its window: the marker's
         * own edges (the clamp marker of unimorph-curl, 0.3 mm/px: -0.23 -> 0.01 px in x at
         * rest). */
        double ex, ey, es;
        if (!trk_edge_fit(im, c.x, c.y, radius_px, others, n_others, &ex, &ey, &es)) {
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
