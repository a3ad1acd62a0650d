/* apriltag_scale.c — the AprilTag in the beam plane: corners and the
 * homography image px -> tag plane mm (AprilTag 3 library). */
#include "internal.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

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
    /* Decimation finds the quads fast; refine_edges puts the corners back
     * on the full-resolution edges, which is what the scale rests on. */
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
             * homography would extrapolate the corners' noise (a few 0.1 px)
             * into a perspective that is not there, far from the tag. */
            double m = size_mm / edge;
            double Hs[9] = {m, 0, 0, 0, m, 0, 0, 0, 1};
            memcpy(H_img_to_mm, Hs, sizeof Hs);
            found = 1;
            continue;
        }
        /* det->H maps tag coordinates (-1..1; 1 is half the black square's
         * edge) to AprilTag px. */
        double half = 0.5 * size_mm, Hm[9];
        for (int r = 0; r < 3; r++) {
            Hm[3 * r + 0] = MATD_EL(det->H, r, 0) / half;
            Hm[3 * r + 1] = MATD_EL(det->H, r, 1) / half;
            Hm[3 * r + 2] = MATD_EL(det->H, r, 2);
        }
        /* Rows 0 and 1 minus 0.5 x row 2: the same half-pixel shift. */
        for (int c = 0; c < 3; c++) {
            Hm[c] -= 0.5 * Hm[6 + c];
            Hm[3 + c] -= 0.5 * Hm[6 + c];
        }
        found = trk_homography_invert(Hm, H_img_to_mm) == 0;
    }
    apriltag_detections_destroy(dets);
    apriltag_detector_destroy(td);
    fe->destroy(tf);
    return found;
}
