/* edge_fit.c — a marker located by its own edges, for the "pulled" case
 * of trk_refine_centroid: something bright beside it leans on its window. */
#include "internal.h"

#include <math.h>
#include <string.h>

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
        double v = trk_image_sample(im, cx + r * ux, cy + r * uy);
        if (v < 0)
            return -1;
        prof[np++] = v;
        if (r <= r_in) {
            inside += v;
            n_in++;
        } else if (v < lowest)
            lowest = v;
    }
    if (n_others && trk_nearer_to_other(cx + r_hi * ux, cy + r_hi * uy, cx, cy, others, n_others))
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
        double outside = trk_image_sample(im, cx + (r_cross + 1.0) * ux, cy + (r_cross + 1.0) * uy);
        if (outside < 0 || inside - outside < 0.25 * (inside - lowest))
            return -1;
        level = 0.5 * (inside + outside);
    }
    return r_cross;
}

/* Circle r_k = R + dx cos t_k + dy sin t_k through the rays' edges (least
 * squares, rays more than 0.75 px from the median radius left out),
 * re-centred until it settles. 0 with the centre and its 1-sigma. */
int trk_edge_fit(const trk_image *im, double x, double y, double radius_px, const double *others,
                 size_t n_others, double *out_x, double *out_y, double *sigma)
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

