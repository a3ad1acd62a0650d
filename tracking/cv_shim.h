/* cv_shim.h — the OpenCV side of tracking/ (cv_shim.cpp, C++) behind a C
 * interface: the detection's pixel work (threshold, connected components
 * with their statistics, the frame's histograms). Plain C types only, so
 * that the shim can be built as a separately loaded module; tracking's own
 * sub-pixel refinement (blob.c) stays in C. */
#ifndef SMALAB_TRACKING_CV_SHIM_H
#define SMALAB_TRACKING_CV_SHIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Scratch images reused across calls (one per tracking session; not shared
 * between threads). The first create also sets OpenCV's own thread pool to
 * one thread for the whole process: the detection works on small windows,
 * where OpenCV's threads cost more than they bring, and the decoder already
 * keeps the second core busy. */
typedef struct trk_cv trk_cv;

trk_cv *trk_cv_create(void);     /* NULL when out of memory */
void trk_cv_destroy(trk_cv *cv); /* NULL is fine */

/* One 8-connected region of pixels with value > threshold. Coordinates are
 * the image's (not the window's); a pixel's centre is at integer x, y. */
typedef struct trk_cv_component {
    int x0, y0, x1, y1;          /* bounding box, inclusive, px */
    int area;                    /* pixels in the region */
    double cx, cy;               /* unweighted centroid (connectedComponentsWithStats'), px */
    double wx, wy;               /* centroid weighted by (value - threshold), px */
    double weight;               /* sum of (value - threshold) over the region, DN·px */
    double mu20, mu02, mu11;     /* central second moments of the region's pixels / area, px^2
                                  * (NaN when its shape was not asked for) */
    int peak;                    /* brightest pixel, DN (-1 when its shape was not asked for) */
} trk_cv_component;

/* Thresholds the rectangle [x0, x1] × [y0, y1] (inside the image; the
 * caller clips) of the 8-bit image `pix` (rows `stride` bytes apart),
 * labels its 8-connected components (cv::connectedComponentsWithStats) and
 * writes up to `max_out` of those with area in [min_area, max_area] to
 * `out`, in the raster order of each region's first pixel. A region's
 * shape (second moments, peak) is made when its area is at least
 * `shape_min_area` (0: every region's), or when it shares its bounding box
 * with another; without it, a region alone in the rectangle costs two
 * OpenCV calls fewer (a mask and its moments, the peak: 0.66 us of ~2.6).
 * Returns the number written, or -1 when OpenCV failed (out of memory). */
int trk_cv_components(trk_cv *cv, const uint8_t *pix, int width, int height, size_t stride,
                      int x0, int y0, int x1, int y1, int threshold, double min_area,
                      double max_area, double shape_min_area, trk_cv_component *out,
                      int max_out);

/* The plain OpenCV labelling of a whole image, as a baseline to measure
 * against (bench_track): cv::threshold + cv::connectedComponentsWithStats;
 * the unweighted centroids of up to `max_out` components go to cx, cy.
 * Returns the number of components, or -1 when OpenCV failed. */
int trk_cv_label_centroids(trk_cv *cv, const uint8_t *pix, int width, int height, size_t stride,
                           int threshold, double *cx, double *cy, int max_out);

/* Histograms of every 4th row of the image: `values[v]` counts the pixels
 * of value v, `neighbour_diffs[d]` the horizontally adjacent pairs whose
 * values differ by d. Returns 0, or -1 when OpenCV failed. */
int trk_cv_histograms(const uint8_t *pix, int width, int height, size_t stride,
                      double values[256], double neighbour_diffs[256]);

#ifdef __cplusplus
}
#endif

#endif
