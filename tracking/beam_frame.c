/* beam_frame.c — tracking_finish: marker order from the clamp, the rest
 * shape, the beam frame, and the image -> beam transform. */
#include "internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

void tracking_px_to_beam(const tracking_calibration *cal, double x_px, double y_px,
                         double *x_mm, double *y_mm)
{
    double u, v;
    trk_homography_apply(cal->homography, x_px, y_px, &u, &v);
    double dx = u - cal->origin_plane_mm[0], dy = v - cal->origin_plane_mm[1];
    double c = cos(cal->axis_plane_rad), s = sin(cal->axis_plane_rad);
    *x_mm = c * dx + s * dy;
    *y_mm = cal->plane_y_sign * (-s * dx + c * dy);
}

int tracking_beam_to_px(const tracking_calibration *cal, double x_mm, double y_mm,
                        double *x_px, double *y_px)
{
    double Hi[9];
    if (trk_homography_invert(cal->homography, Hi))
        return -1;
    double c = cos(cal->axis_plane_rad), s = sin(cal->axis_plane_rad);
    double yr = cal->plane_y_sign * y_mm;
    double u = cal->origin_plane_mm[0] + c * x_mm - s * yr;
    double v = cal->origin_plane_mm[1] + s * x_mm + c * yr;
    trk_homography_apply(Hi, u, v, x_px, y_px);
    return 0;
}

/* RMS distance of one marker's track from its mean position, px. */
static double marker_motion(const core_marker_table *t, size_t j)
{
    double mx = 0, my = 0;
    size_t n = 0;
    for (size_t f = 0; f < t->n_frames; f++) {
        size_t i = f * t->n_markers + j;
        if (isnan(t->x_px[i]))
            continue;
        mx += t->x_px[i];
        my += t->y_px[i];
        n++;
    }
    if (!n)
        return 0;
    mx /= n;
    my /= n;
    double ss = 0;
    for (size_t f = 0; f < t->n_frames; f++) {
        size_t i = f * t->n_markers + j;
        if (!isnan(t->x_px[i]))
            ss += (t->x_px[i] - mx) * (t->x_px[i] - mx) + (t->y_px[i] - my) * (t->y_px[i] - my);
    }
    return sqrt(ss / n);
}

static void swap_d(double *a, double *b)
{
    double t = *a;
    *a = *b;
    *b = t;
}

void trk_reverse_markers(core_marker_table *t)
{
    size_t n = t->n_markers;
    for (size_t f = 0; f < t->n_frames; f++)
        for (size_t j = 0; j < n / 2; j++) {
            size_t a = f * n + j, b = f * n + n - 1 - j;
            swap_d(&t->x_px[a], &t->x_px[b]);
            swap_d(&t->y_px[a], &t->y_px[b]);
            swap_d(&t->quality[a], &t->quality[b]);
        }
}

/* Distance of marker j's first detection from the nearest image border. */
static double border_distance(const core_marker_table *t, size_t j, int width, int height)
{
    for (size_t f = 0; f < t->n_frames; f++) {
        size_t i = f * t->n_markers + j;
        if (isnan(t->x_px[i]))
            continue;
        double x = t->x_px[i], y = t->y_px[i];
        return fmin(fmin(x, width - 1 - x), fmin(y, height - 1 - y));
    }
    return INFINITY;
}

int trk_should_reverse(const core_marker_table *t, int width, int height)
{
    size_t last = t->n_markers - 1;
    double m0 = marker_motion(t, 0), m1 = marker_motion(t, last);
    /* The clamp end barely moves; the tip does. */
    if (fmax(m0, m1) > 1.0 && fmax(m0, m1) > 2.0 * fmin(m0, m1))
        return m1 < m0;
    /* A beam that never moves: the clamp is taken at the end nearer the
     * image border (the beam usually enters the view from its holder). */
    return border_distance(t, last, width, height) < border_distance(t, 0, width, height);
}

/* Least-squares x(s), y(s) = a + b s + c s^2 through the rest markers in
 * the plane (mm); a constant-curvature arc to second order in s. Returns
 * the origin (s = 0), the tangent angle there and the curvature. */
static int fit_rest_shape(const double *plane, const double *s_mm, size_t n, double origin[2],
                          double *angle, double *curvature, double *residual_mm,
                          double *angle_sigma, core_error *err)
{
    int order = n >= 3 ? 2 : 1;
    lapack_int m = (lapack_int)n, k = order + 1;
    double *A = malloc(n * 3 * sizeof(double));
    double *B = malloc(n * 2 * sizeof(double));
    if (!A || !B) {
        free(A);
        free(B);
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    }
    /* Arc length scaled to ~1 for conditioning. */
    double L = s_mm[n - 1] - s_mm[0];
    for (size_t i = 0; i < n; i++) {
        double u = s_mm[i] / L;
        A[i * k + 0] = 1;
        A[i * k + 1] = u;
        if (order == 2)
            A[i * k + 2] = u * u;
        B[i * 2 + 0] = plane[2 * i];
        B[i * 2 + 1] = plane[2 * i + 1];
    }
    lapack_int info = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', m, k, 2, A, k, B, 2);
    if (info != 0) {
        free(A);
        free(B);
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "tracking: rest-shape fit failed (LAPACK dgels info %d)", (int)info);
    }
    double ax = B[0], ay = B[1], bx = B[2] / L, by = B[3] / L;
    double cx = order == 2 ? B[4] / (L * L) : 0, cy = order == 2 ? B[5] / (L * L) : 0;
    origin[0] = ax;
    origin[1] = ay;
    *angle = atan2(by, bx);
    double sp = sqrt(bx * bx + by * by);
    *curvature = (bx * 2 * cy - by * 2 * cx) / (sp * sp * sp);
    /* dgels leaves the residual in B's rows k..m-1 and R in A: the tangent's
     * variance is sigma^2 [(A^T A)^-1]_11 / L^2, (A^T A)^-1 = R^-1 R^-T. */
    double rss = 0;
    for (lapack_int i = k; i < m; i++)
        rss += B[i * 2] * B[i * 2] + B[i * 2 + 1] * B[i * 2 + 1];
    *residual_mm = sqrt(rss / (double)n);
    *angle_sigma = NAN;
    if (m > k && LAPACKE_dtrtri(LAPACK_ROW_MAJOR, 'U', 'N', k, A, k) == 0) {
        double g = 0, sigma2 = rss / (2.0 * (double)(m - k)); /* per axis */
        for (lapack_int j = 1; j < k; j++)
            g += A[1 * k + j] * A[1 * k + j];
        *angle_sigma = sqrt(sigma2 * g) / (L * sp);
    }
    free(A);
    free(B);
    return 0;
}

/* Mean beam-frame y displacement of the tip from rest, mm, with y_sign +1. */
static double tip_side(const core_marker_table *t, const tracking_calibration *cal,
                       const double *rest)
{
    size_t n = t->n_markers, j = n - 1;
    while (j > 0 && isnan(rest[2 * j])) /* the outermost marker seen at rest */
        j--;
    double x0, y0, sum = 0;
    tracking_px_to_beam(cal, rest[2 * j], rest[2 * j + 1], &x0, &y0);
    for (size_t f = 0; f < t->n_frames; f++) {
        size_t i = f * n + j;
        if (isnan(t->x_px[i]))
            continue;
        double x, y;
        tracking_px_to_beam(cal, t->x_px[i], t->y_px[i], &x, &y);
        sum += y - y0;
    }
    return sum / (double)t->n_frames;
}

/* The chord self-check: the chords between neighbouring rest markers
 * against the markers_mm spacing (a wrong spacing or scale, or a marker
 * taken for another); a marker not seen at rest (NaN) drops out (fmax). */
static double chord_error_mm(const double *plane, const double *s_mm, size_t n)
{
    double worst = 0;
    for (size_t i = 1; i < n; i++) {
        double d = hypot(plane[2 * i] - plane[2 * i - 2], plane[2 * i + 1] - plane[2 * i - 1]);
        worst = fmax(worst, fabs(d - (s_mm[i] - s_mm[i - 1])));
    }
    return worst;
}

int trk_beam_frame(core_marker_table *t, const double *markers_mm, int stretching_wire,
                   const double *rest,
                   tracking_calibration *cal, core_error *err)
{
    size_t n = t->n_markers, n_seen = 0, first = n;
    double *plane = malloc(2 * n * sizeof(double));
    double *seen = malloc(3 * n * sizeof(double)); /* the markers seen at rest: plane, s */
    int rc = -1;
    if (!plane || !seen) {
        core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
        goto done;
    }
    for (size_t j = 0; j < n; j++) {
        trk_homography_apply(cal->homography, rest[2 * j], rest[2 * j + 1], &plane[2 * j],
                             &plane[2 * j + 1]);
        if (isnan(rest[2 * j]))
            continue;
        first = first < n ? first : j;
        seen[2 * n_seen] = plane[2 * j];
        seen[2 * n_seen + 1] = plane[2 * j + 1];
        seen[2 * n + n_seen++] = markers_mm[j];
    }
    if (n_seen < (n < 3 ? n : 3)) {
        core_error_set(err, CORE_EXIT_FAILURE,
                       "only %zu of the %zu markers were seen in the frames at rest: the rest "
                       "shape (and the beam frame) cannot be fitted", n_seen, n);
        goto done;
    }
    double kappa = 0;
    if (fit_rest_shape(seen, seen + 2 * n, n_seen, cal->origin_plane_mm, &cal->axis_plane_rad,
                       &kappa, &cal->rest_fit_residual_mm, &cal->axis_sigma_rad, err))
        goto done;
    /* A wire hangs stretched by its bias load: only a beam keeps its spacing. */
    cal->rest_chord_error_mm = stretching_wire ? NAN : chord_error_mm(plane, markers_mm, n);
    cal->self_check_ok = !(cal->rest_chord_error_mm > TRACKING_CHORD_TOL_MM) &&
                         cal->rest_fit_residual_mm <= TRACKING_RESIDUAL_TOL_MM;
    cal->plane_y_sign = 1;
    double side = tip_side(t, cal, rest);
    /* Motion decides the side when the tip moves on average by more than
     * half a pixel; a still beam takes the side of its fabrication bend. */
    double u0, v0, u1, v1;
    trk_homography_apply(cal->homography, rest[2 * first], rest[2 * first + 1], &u0, &v0);
    trk_homography_apply(cal->homography, rest[2 * first] + 0.5, rest[2 * first + 1], &u1, &v1);
    if (fabs(side) > hypot(u1 - u0, v1 - v0))
        cal->plane_y_sign = side > 0 ? 1 : -1;
    else if (kappa != 0)
        cal->plane_y_sign = kappa > 0 ? 1 : -1;
    cal->rest_curvature_per_mm = cal->plane_y_sign * kappa;
    /* The same frame expressed in the image. */
    double Hi[9];
    if (trk_homography_invert(cal->homography, Hi)) {
        core_error_set(err, CORE_EXIT_FAILURE, "tracking: singular calibration homography");
        goto done;
    }
    double ox, oy, xx, xy, yx, yy;
    double c = cos(cal->axis_plane_rad), s = sin(cal->axis_plane_rad);
    double o[2] = {cal->origin_plane_mm[0], cal->origin_plane_mm[1]};
    trk_homography_apply(Hi, o[0], o[1], &ox, &oy);
    trk_homography_apply(Hi, o[0] + c, o[1] + s, &xx, &xy);
    trk_homography_apply(Hi, o[0] - cal->plane_y_sign * s, o[1] + cal->plane_y_sign * c, &yx,
                         &yy);
    cal->origin_px[0] = ox;
    cal->origin_px[1] = oy;
    cal->axis_angle_rad = atan2(xy - oy, xx - ox);
    double cross = (xx - ox) * (yy - oy) - (xy - oy) * (yx - ox);
    cal->y_sign = cross > 0 ? 1 : -1;
    double du, dv, ex, ey, fx, fy;
    trk_homography_apply(cal->homography, ox, oy, &du, &dv);
    trk_homography_apply(cal->homography, ox + 1, oy, &ex, &ey);
    trk_homography_apply(cal->homography, ox, oy + 1, &fx, &fy);
    cal->mm_per_px = sqrt(fabs((ex - du) * (fy - dv) - (fx - du) * (ey - dv)));
    for (size_t i = 0; i < t->n_frames * n; i++) {
        if (isnan(t->x_px[i]))
            continue;
        tracking_px_to_beam(cal, t->x_px[i], t->y_px[i], &t->x_mm[i], &t->y_mm[i]);
    }
    rc = 0;
done:
    free(plane);
    free(seen);
    return rc;
}
