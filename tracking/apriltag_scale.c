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
#include <stdlib.h>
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

/* The black-to-white edge crossed by the line through (bx, by) along the
 * unit normal (nx, ny) (pointing to the white), within `half` px either
 * side: its offset along the normal by the area of the normalised profile
 * (the position of the step with the same area): unbiased for any
 * symmetric blur, wherever the edge falls within a pixel. Not clipped:
 * clipping the noise would bias it. -1 when the profile leaves the image
 * or shows no edge. */
static int edge_crossing(const trk_image *im, double bx, double by, double nx, double ny,
                         double half, double *d_cross)
{
    /* Black and white levels: the profile's outer quarters. */
    double black = 0, white = 0, prof[64];
    int np = 0;
    for (double d = -half; d < half - 1e-9 && np < 64; d += 0.25) {
        prof[np] = trk_image_sample(im, bx + (d + 0.125) * nx, by + (d + 0.125) * ny);
        if (prof[np++] < 0)
            return -1;
    }
    int quarter = np / 4;
    if (quarter < 1)
        return -1;
    for (int i = 0; i < quarter; i++) {
        black += prof[i] / quarter;
        white += prof[np - 1 - i] / quarter;
    }
    if (white - black < 20)
        return -1;
    double area = 0;
    for (int i = 0; i < np; i++)
        area += 0.25 * (prof[i] - black) / (white - black);
    *d_cross = -half + 0.25 * np - area;
    return 0;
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
            double bx = p[0] + sa * tx, by = p[1] + sa * ty, d_cross;
            if (edge_crossing(im, bx, by, nx, ny, half_cell, &d_cross))
                continue;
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

static int cmp_abs(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
/* Least squares for the similarity px = [a -b; b a] cell + t, from rows
 * r . (a, b, tx, ty) = rhs; rows with use[k] == 0 left out. */
static int solve_similarity(const double (*rows)[5], const unsigned char *use, size_t n,
                            double th[4])
{
    double A[16] = {0}, b[4] = {0};
    size_t m = 0;
    for (size_t k = 0; k < n; k++) {
        if (!use[k])
            continue;
        for (int i = 0; i < 4; i++) {
            for (int j = 0; j < 4; j++)
                A[4 * i + j] += rows[k][i] * rows[k][j];
            b[i] += rows[k][i] * rows[k][4];
        }
        m++;
    }
    if (m < 16 || LAPACKE_dposv(LAPACK_ROW_MAJOR, 'U', 4, 1, A, 4, b, 1) != 0)
        return -1;
    memcpy(th, b, sizeof b);
    return 0;
}

#define GRID_MAX_ROWS 4096

/* The tag's whole cell grid, seen square-on: every boundary between two
 * cells of different colour (the black border's outer and inner edges and
 * the data cells', known from the decoded code), located along its normal
 * about every pixel of its middle 60 %, and one similarity (scale,
 * rotation, shift) fitted through all of them, points beyond 3 sigma
 * (MAD) left out. Four outer edges are a few hundred samples that an H.264
 * block or two can shift together (a column of pixels dimmed beside one
 * edge moved a corner 0.37 px, the scale 0.17 %); the grid's hundreds of
 * cell edges average such blocks out. Replaces the corners and sets
 * `*cell_px` (px per cell); -1 when it cannot (keep the corners). */
static int fit_tag_grid(const trk_image *im, apriltag_family_t *tf, int id, double corners[4][2],
                        double *cell_px)
{
    image_u8_t *code = apriltag_to_image(tf, id);
    if (!code)
        return -1;
    int total = tf->total_width, border = tf->width_at_border, off = (total - border) / 2;
    const double cell_uv[4][2] = {{off, off + border}, {off + border, off + border},
                                  {off + border, off}, {off, off}};
    /* The starting similarity: from the four corners (centred least squares). */
    double mu[2] = {0}, mp[2] = {0}, su = 0, sa = 0, sb = 0;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 2; i++) {
            mu[i] += 0.25 * cell_uv[c][i];
            mp[i] += 0.25 * corners[c][i];
        }
    for (int c = 0; c < 4; c++) {
        double ux = cell_uv[c][0] - mu[0], uy = cell_uv[c][1] - mu[1];
        double px = corners[c][0] - mp[0], py = corners[c][1] - mp[1];
        su += ux * ux + uy * uy;
        sa += ux * px + uy * py;
        sb += ux * py - uy * px;
    }
    double th[4] = {sa / su, sb / su, 0, 0};
    th[2] = mp[0] - (th[0] * mu[0] - th[1] * mu[1]);
    th[3] = mp[1] - (th[1] * mu[0] + th[0] * mu[1]);
    double (*rows)[5] = malloc(GRID_MAX_ROWS * sizeof *rows);
    unsigned char *use = malloc(GRID_MAX_ROWS);
    int rc = -1;
    if (!rows || !use)
        goto done;
    for (int c = 0; c < 4; c++) { /* a mirrored view or not this square */
        double x = th[0] * cell_uv[c][0] - th[1] * cell_uv[c][1] + th[2];
        double y = th[1] * cell_uv[c][0] + th[0] * cell_uv[c][1] + th[3];
        if (hypot(x - corners[c][0], y - corners[c][1]) > 1.0)
            goto done;
    }
    for (int pass = 0; pass < 2; pass++) {
        double s = hypot(th[0], th[1]);
        double half = fmin(fmax(0.4 * s, 1.5), 8.0);
        int per_edge = (int)fmax(2, floor(0.6 * s));
        size_t n = 0;
        /* dir 0: the boundary u = i between cells (i-1, v) and (i, v); 1: v = i. */
        for (int dir = 0; dir < 2; dir++)
            for (int i = 1; i < total; i++)
                for (int k = 0; k < total; k++) {
                    int u0 = dir ? k : i - 1, v0 = dir ? i - 1 : k;
                    int u1 = dir ? k : i, v1 = dir ? i : k;
                    int w0 = code->buf[v0 * code->stride + u0] > 127;
                    int w1 = code->buf[v1 * code->stride + u1] > 127;
                    if (w0 == w1)
                        continue;
                    /* unit normal in px towards the white cell */
                    double gx = dir ? -th[1] : th[0], gy = dir ? th[0] : th[1];
                    double nx = (w1 ? 1 : -1) * gx / s, ny = (w1 ? 1 : -1) * gy / s;
                    for (int q = 0; q < per_edge && n < GRID_MAX_ROWS; q++) {
                        double along = k + 0.2 + 0.6 * (q + 0.5) / per_edge;
                        double ux = dir ? along : i, uy = dir ? i : along;
                        double bx = th[0] * ux - th[1] * uy + th[2];
                        double by = th[1] * ux + th[0] * uy + th[3], d;
                        if (edge_crossing(im, bx, by, nx, ny, half, &d))
                            continue;
                        double r[5] = {nx * ux + ny * uy, ny * ux - nx * uy, nx, ny,
                                       nx * (bx + d * nx) + ny * (by + d * ny)};
                        memcpy(rows[n], r, sizeof r);
                        use[n++] = 1;
                    }
                }
        for (int robust = 0; robust < 3; robust++) {
            if (solve_similarity((const double(*)[5])rows, use, n, th))
                goto done;
            /* residuals' MAD over the kept rows (a histogram-free selection:
             * the median of |res| by sorting a copy) */
            double *res = malloc(n * sizeof *res);
            size_t m = 0;
            if (!res)
                goto done;
            for (size_t k = 0; k < n; k++)
                if (use[k])
                    res[m++] = fabs(rows[k][0] * th[0] + rows[k][1] * th[1] +
                                    rows[k][2] * th[2] + rows[k][3] * th[3] - rows[k][4]);
            qsort(res, m, sizeof *res, cmp_abs);
            double limit = fmax(3 * 1.4826 * res[m / 2], 0.05);
            free(res);
            for (size_t k = 0; k < n; k++)
                use[k] = fabs(rows[k][0] * th[0] + rows[k][1] * th[1] + rows[k][2] * th[2] +
                              rows[k][3] * th[3] - rows[k][4]) <= limit;
        }
        if (solve_similarity((const double(*)[5])rows, use, n, th))
            goto done;
    }
    double refined[4][2];
    for (int c = 0; c < 4; c++) {
        refined[c][0] = th[0] * cell_uv[c][0] - th[1] * cell_uv[c][1] + th[2];
        refined[c][1] = th[1] * cell_uv[c][0] + th[0] * cell_uv[c][1] + th[3];
        if (hypot(refined[c][0] - corners[c][0], refined[c][1] - corners[c][1]) > 1.0)
            goto done; /* not the same square: keep the corners */
    }
    memcpy(corners, refined, sizeof refined);
    *cell_px = hypot(th[0], th[1]);
    rc = 0;
done:
    free(rows);
    free(use);
    image_u8_destroy(code);
    return rc;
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
            /* Seen square-on: a plain scale, from the whole cell grid (else
             * from all four edges). A full homography would extrapolate the
             * corners' noise into a perspective that is not there, far from
             * the tag. */
            double cell_px;
            if (fit_tag_grid(im, tf, id, corners_px, &cell_px) == 0)
                edge = cell_px * tf->width_at_border;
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
