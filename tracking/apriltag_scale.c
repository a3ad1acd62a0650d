/* apriltag_scale.c — the AprilTag in the beam plane: corners and the
 * homography image px -> tag plane mm (AprilTag 3 library). */
#include "internal.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <lapacke.h>
#include <math.h>
#include <string.h>

typedef struct family_entry {
    const char *name;
    apriltag_family_t *(*create)(void);
    void (*destroy)(apriltag_family_t *);
} family_entry;

static const family_entry FAMILIES[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
};

static const family_entry *family_lookup(const char *name)
{
    for (size_t i = 0; i < sizeof FAMILIES / sizeof FAMILIES[0]; i++)
        if (!strcmp(FAMILIES[i].name, name))
            return &FAMILIES[i];
    return NULL;
}

int trk_apriltag_family_known(const char *family)
{
    return family_lookup(family) != NULL;
}

void trk_homography_apply(const double H[9], double x, double y, double *u, double *v)
{
    double w = H[6] * x + H[7] * y + H[8];
    *u = (H[0] * x + H[1] * y + H[2]) / w;
    *v = (H[3] * x + H[4] * y + H[5]) / w;
}

int trk_homography_invert(const double H[9], double Hi[9])
{
    double a = H[0], b = H[1], c = H[2], d = H[3], e = H[4], f = H[5], g = H[6], h = H[7],
           i = H[8];
    double A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
    double det = a * A + b * B + c * C;
    if (fabs(det) < 1e-300)
        return -1;
    Hi[0] = A / det;
    Hi[1] = -(b * i - c * h) / det;
    Hi[2] = (b * f - c * e) / det;
    Hi[3] = B / det;
    Hi[4] = (a * i - c * g) / det;
    Hi[5] = -(a * f - c * d) / det;
    Hi[6] = C / det;
    Hi[7] = -(a * h - b * g) / det;
    Hi[8] = (a * e - b * d) / det;
    return 0;
}

/* Bilinear sample at (x, y) px; -1 outside. */
static double sample(const trk_image *im, double x, double y)
{
    int x0 = (int)floor(x), y0 = (int)floor(y);
    if (x0 < 0 || y0 < 0 || x0 + 1 >= im->width || y0 + 1 >= im->height)
        return -1;
    double fx = x - x0, fy = y - y0;
    const uint8_t *r0 = im->pix + (size_t)y0 * im->stride, *r1 = r0 + im->stride;
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
           fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

/* Refines the black square's corners to the image's edges: each edge is
 * located along its normal every pixel (from the profile within 0.4 cell
 * on either side, clear of the data cells), a line is fitted through
 * those points, and each corner becomes the intersection of its two
 * lines. AprilTag's own corners can be a few tenths of a pixel off, which
 * a perspective map extrapolates into millimetres across the view. */
static int refine_corners(const trk_image *im, double corners[4][2], int cells)
{
    double cx = 0, cy = 0;
    for (int c = 0; c < 4; c++) {
        cx += 0.25 * corners[c][0];
        cy += 0.25 * corners[c][1];
    }
    double line[4][3]; /* a x + b y = c with (a, b) the unit normal */
    for (int e = 0; e < 4; e++) {
        const double *p = corners[e], *q = corners[(e + 1) % 4];
        double L = hypot(q[0] - p[0], q[1] - p[1]);
        if (L < 16)
            return -1;
        double tx = (q[0] - p[0]) / L, ty = (q[1] - p[1]) / L, nx = -ty, ny = tx;
        if (nx * (cx - p[0]) + ny * (cy - p[1]) > 0) { /* normal points out, to the white */
            nx = -nx;
            ny = -ny;
        }
        double half_cell = fmin(fmax(0.4 * L / cells, 1.5), 8.0);
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        int n = 0;
        for (double sa = 0.15 * L; sa <= 0.85 * L; sa += 1.0) {
            double bx = p[0] + sa * tx, by = p[1] + sa * ty;
            /* Black and white levels: the profile's outer quarters. */
            double black = 0, white = 0, prof[64];
            int np = 0, ok = 1;
            for (double d = -half_cell; d < half_cell - 1e-9 && np < 64; d += 0.25) {
                prof[np] = sample(im, bx + (d + 0.125) * nx, by + (d + 0.125) * ny);
                ok &= prof[np] >= 0;
                np++;
            }
            int quarter = np / 4;
            if (!ok || quarter < 1)
                continue;
            for (int i = 0; i < quarter; i++) {
                black += prof[i] / quarter;
                white += prof[np - 1 - i] / quarter;
            }
            if (white - black < 20)
                continue;
            /* The edge by the area of the normalised profile (the position
             * of the step with the same area): unbiased for any symmetric
             * blur, wherever the edge falls within a pixel. Not clipped:
             * clipping the noise would bias it. */
            double area = 0;
            for (int i = 0; i < np; i++)
                area += 0.25 * (prof[i] - black) / (white - black);
            double d_cross = -half_cell + 0.25 * np - area;
            double x = bx + d_cross * nx, y = by + d_cross * ny;
            sx += x;
            sy += y;
            sxx += x * x;
            syy += y * y;
            sxy += x * y;
            n++;
        }
        if (n < 8)
            return -1;
        double mx = sx / n, my = sy / n;
        double cxx = sxx / n - mx * mx, cyy = syy / n - my * my, cxy = sxy / n - mx * my;
        /* Normal of the best line: the eigenvector of the smaller eigenvalue. */
        double ang = 0.5 * atan2(2 * cxy, cxx - cyy) + M_PI / 2;
        double a = cos(ang), b = sin(ang);
        line[e][0] = a;
        line[e][1] = b;
        line[e][2] = a * mx + b * my;
    }
    double refined[4][2];
    for (int c = 0; c < 4; c++) {
        const double *l1 = line[(c + 3) % 4], *l2 = line[c];
        double det = l1[0] * l2[1] - l1[1] * l2[0];
        if (fabs(det) < 1e-9)
            return -1;
        refined[c][0] = (l1[2] * l2[1] - l1[1] * l2[2]) / det;
        refined[c][1] = (l1[0] * l2[2] - l1[2] * l2[0]) / det;
        if (hypot(refined[c][0] - corners[c][0], refined[c][1] - corners[c][1]) > 2.0)
            return -1; /* not the same square: keep AprilTag's corners */
    }
    memcpy(corners, refined, sizeof refined);
    return 0;
}

/* The homography image px -> plane mm through four corner pairs (DLT with
 * h22 = 1, coordinates normalised about the tag's centre for conditioning). */
static int homography_from_corners(const double px[4][2], const double mm[4][2], double H[9])
{
    double cx = 0, cy = 0, scale = 0;
    for (int c = 0; c < 4; c++) {
        cx += 0.25 * px[c][0];
        cy += 0.25 * px[c][1];
    }
    for (int c = 0; c < 4; c++)
        scale += 0.25 * hypot(px[c][0] - cx, px[c][1] - cy);
    double A[64] = {0}, b[8];
    for (int c = 0; c < 4; c++) {
        double x = (px[c][0] - cx) / scale, y = (px[c][1] - cy) / scale;
        double u = mm[c][0], v = mm[c][1];
        double r0[8] = {x, y, 1, 0, 0, 0, -x * u, -y * u};
        double r1[8] = {0, 0, 0, x, y, 1, -x * v, -y * v};
        memcpy(A + 16 * c, r0, sizeof r0);
        memcpy(A + 16 * c + 8, r1, sizeof r1);
        b[2 * c] = u;
        b[2 * c + 1] = v;
    }
    lapack_int ipiv[8];
    if (LAPACKE_dgesv(LAPACK_ROW_MAJOR, 8, 1, A, 8, ipiv, b, 1) != 0)
        return -1;
    double Hn[9] = {b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], 1};
    /* H = Hn * N, N: px -> normalised coordinates. */
    double N[9] = {1 / scale, 0, -cx / scale, 0, 1 / scale, -cy / scale, 0, 0, 1};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            H[3 * r + c] = Hn[3 * r] * N[c] + Hn[3 * r + 1] * N[3 + c] + Hn[3 * r + 2] * N[6 + c];
    return 0;
}

int trk_find_apriltag(const trk_image *im, const char *family, int id, double size_mm,
                      double corners_px[4][2], double H_img_to_mm[9], int *perspective,
                      core_error *err)
{
    const family_entry *fe = family_lookup(family);
    if (!fe)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "unknown AprilTag family '%s' (expected tag36h11, tag25h9, "
                              "tag16h5 or tagStandard41h12)", family);
    apriltag_family_t *tf = fe->create();
    apriltag_detector_t *td = apriltag_detector_create();
    apriltag_detector_add_family(td, tf);
    /* Decimation finds the quads fast; the corners are then refined on the
     * full-resolution edges (refine_edges, then refine_corners). */
    td->quad_decimate = 2.0f;
    td->nthreads = 1;
    td->refine_edges = 1;
    image_u8_t img = {.width = im->width, .height = im->height, .stride = (int32_t)im->stride,
                      .buf = (uint8_t *)im->pix};
    zarray_t *dets = apriltag_detector_detect(td, &img);
    int found = 0;
    for (int k = 0; k < zarray_size(dets) && !found; k++) {
        apriltag_detection_t *det;
        zarray_get(dets, k, &det);
        if (det->id != id)
            continue;
        /* AprilTag puts the origin at the top-left pixel's corner; smalab
         * at its centre (interfaces.md §3). */
        for (int c = 0; c < 4; c++) {
            corners_px[c][0] = det->p[c][0] - 0.5;
            corners_px[c][1] = det->p[c][1] - 0.5;
        }
        refine_corners(im, corners_px, tf->width_at_border);
        double edge_min = INFINITY, edge_max = 0, edge_sum = 0;
        for (int c = 0; c < 4; c++) {
            const double *a = corners_px[c], *b = corners_px[(c + 1) % 4];
            double e = hypot(b[0] - a[0], b[1] - a[1]);
            edge_sum += e;
            edge_min = fmin(edge_min, e);
            edge_max = fmax(edge_max, e);
        }
        double d0 = hypot(corners_px[2][0] - corners_px[0][0], corners_px[2][1] - corners_px[0][1]);
        double d1 = hypot(corners_px[3][0] - corners_px[1][0], corners_px[3][1] - corners_px[1][1]);
        double edge = edge_sum / 4;
        *perspective = (edge_max - edge_min) / edge > 0.02 || fabs(d0 - d1) / (d0 + d1) > 0.01;
        if (!*perspective) {
            /* Seen square-on: a plain scale, from all four edges. A full
             * homography would extrapolate the corners' noise into a
             * perspective that is not there, far from the tag. */
            double m = size_mm / edge;
            double Hs[9] = {m, 0, 0, 0, m, 0, 0, 0, 1};
            memcpy(H_img_to_mm, Hs, sizeof Hs);
            found = 1;
            continue;
        }
        /* Tag coordinates of the corners, (-1,1),(1,1),(1,-1),(-1,-1) x half. */
        double h = 0.5 * size_mm;
        const double mm[4][2] = {{-h, h}, {h, h}, {h, -h}, {-h, -h}};
        found = homography_from_corners(corners_px, mm, H_img_to_mm) == 0;
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    fe->destroy(tf);
    return found;
}
