/* internal.h — tracking's private pieces (not included by other stages). */
#ifndef SMALAB_TRACKING_INTERNAL_H
#define SMALAB_TRACKING_INTERNAL_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "tracking.h"

/* A gray image view (borrowed pixels). */
typedef struct trk_image {
    const uint8_t *pix;
    int width, height;
    size_t stride;
} trk_image;

/* tiles.c: the frame buffer of tracking_feed_pixels, tile by tile. */
typedef struct trk_tiles {
    tracking_pixels_fn fill; /* the caller's gray, and its argument */
    void *user;
    uint8_t *pix;            /* width x height, rows `stride` apart */
    size_t stride;
    int width, height, cols, rows; /* px; tiles across and down */
    unsigned *stamp;         /* per tile: the frame it holds (the `frame` counter) */
    unsigned frame;          /* the current frame's stamp (from 1) */
    int poison;              /* tests: every frame starts as 255s, so that a read of a
                                tile never asked for shows */
} trk_tiles;

/* Starts a frame of `width` x `height` px (allocating the buffer on first
 * use or a new size): no tile holds it yet. -1 when out of memory. */
int trk_tiles_begin(trk_tiles *t, int width, int height, tracking_pixels_fn fill, void *user);
void trk_tiles_free(trk_tiles *t);
/* Makes [x0, x1] x [y0, y1] (clipped to the frame) of the tile buffer hold
 * the current frame; nothing to do for NULL (a whole frame was fed). Every
 * read of the frame's pixels lies in a region asked for first. */
void trk_tiles_need(trk_tiles *t, int x0, int y0, int x1, int y1);
/* The tiles within `reach` px of (x, y) made (trk_tiles_need). */
void trk_tiles_need_around(trk_tiles *t, double x, double y, double reach);

/* A connected region of pixels above the threshold. */
typedef struct trk_blob {
    double x, y;        /* intensity-weighted centroid of the region (coarse), px */
    double area;        /* pixels above the threshold */
    double peak;        /* brightest pixel, DN (-1: not made, trk_detect_blobs) */
    double elongation;  /* sqrt(major/minor second moment) of the region, >= 1
                         * (NaN: not made) */
    int x0, y0, x1, y1; /* bounding box, inclusive */
} trk_blob;

/* Scratch memory reused across frames (grows as needed; zero-initialised
 * before first use, released by trk_work_free). */
typedef struct trk_work {
    struct trk_cv *cv;             /* OpenCV's scratch images (cv_shim.h) */
    struct trk_cv_component *comp; /* components of the last labelling */
    size_t cap_comp;
    unsigned ring_hist[256]; /* background ring: counts of each value */
    unsigned dev_hist[511];  /* ... and of 2 |value - median| */
    struct trk_tiles *tiles; /* the image's pixels on demand (tiles.c); NULL: whole */
} trk_work;

void trk_work_free(trk_work *w);

/* Labels 8-connected regions with pixel value > threshold inside the
 * rectangle [x0, x1] × [y0, y1] (clipped to the image; OpenCV's
 * connectedComponentsWithStats) and appends up to `max_out` of them, with
 * area in [min_area, max_area], to `out`, in the raster order of each
 * region's first pixel; a blob's elongation and peak only when its area is
 * at least shape_min_area (0: every blob's; trk_cv_components), else NaN
 * and -1.
 * Returns the number of blobs appended, or -1 on allocation failure. */
int trk_detect_blobs(const trk_image *im, int x0, int y0, int x1, int y1, int threshold,
                     double min_area, double max_area, double shape_min_area, trk_blob *out,
                     int max_out, trk_work *w);

/* The refined sub-pixel position of one marker. */
typedef struct trk_centroid {
    double x, y;       /* px */
    double sigma_px;   /* 1-sigma per-axis uncertainty, px */
    double background; /* DN */
    double signal;     /* background-subtracted integrated intensity, DN·px */
    int ok;            /* 0 when the window held no positive signal */
    int crowded;       /* 1: a bright region that is no marker lay beside it (a glint):
                          its light may lean on the centroid (set by trk_refine_marker) */
} trk_centroid;

/* Background-subtracted, intensity-weighted centroid in a soft circular
 * window of radius `radius_px` starting at (x, y), re-centred until it
 * converges. Pixels nearer to one of the `n_others` other centres
 * (others[2k], others[2k+1]) than to this one are left out, so that close
 * neighbours do not pull the centroid. */
trk_centroid trk_refine_centroid(const trk_image *im, double x, double y, double radius_px,
                                 const double *others, size_t n_others, trk_work *w);
/* How far from (x, y), on either axis, trk_refine_centroid reads pixels:
 * the ring (radius + 3 px), and windows reaching 2 px past their radius
 * around centres that stay within that radius of where their pass
 * started: (x, y), then the result with radius + 1 (3 radius + 4: what a
 * clean marker reads); for a pulled spot, its edges and the upper part's
 * two passes from there (4 radius + 4). A frame made on demand
 * (tracking_feed_pixels) is made that far around a marker before it is
 * refined, the pulled reach only for a pulled spot: a change to the
 * refinement's reach goes here. */
#define TRK_REFINE_REACH(radius_px) (3 * (radius_px) + 4)
#define TRK_PULLED_REACH(radius_px) (4 * (radius_px) + 4)


/* The image bilinearly interpolated at (x, y) px (pixel centres at
 * integers), DN; -1 outside. */
static inline double trk_image_sample(const trk_image *im, double x, double y)
{
    int x0 = (int)floor(x), y0 = (int)floor(y);
    if (x0 < 0 || y0 < 0 || x0 + 1 >= im->width || y0 + 1 >= im->height)
        return -1;
    double fx = x - x0, fy = y - y0;
    const uint8_t *r0 = im->pix + (size_t)y0 * im->stride, *r1 = r0 + im->stride;
    return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
           fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

/* 1 when pixel (px, py) lies nearer to one of the n_others centres
 * (x, y pairs) than to (cx, cy): a close neighbour's pixel. */
static inline int trk_nearer_to_other(double px, double py, double cx, double cy,
                                      const double *others, size_t n_others)
{
    double d0 = (px - cx) * (px - cx) + (py - cy) * (py - cy);
    for (size_t k = 0; k < n_others; k++) {
        double dx = px - others[2 * k], dy = py - others[2 * k + 1];
        if (dx * dx + dy * dy < d0)
            return 1;
    }
    return 0;
}

/* The pulled marker's centre from its edges (edge_fit.c): the crossings
 * of the half level along rays from (x, y), a circle fitted through them;
 * 0 with the centre and its 1-sigma, px, or -1 when no clean edge runs all
 * the way round. */
int trk_edge_fit(const trk_image *im, double x, double y, double radius_px, const double *others,
                 size_t n_others, double *out_x, double *out_y, double *sigma);

/* Of every 4th row of the image: the median (background), the pixel
 * noise sigma (from neighbour differences, insensitive to lighting
 * gradients) and the 99.9th percentile (the bright things), DN.
 * Returns 0, or -1 when out of memory. */
int trk_image_background(const trk_image *im, double *median, double *sigma, double *bright);

/* AprilTag: searches `im` for the tag; on success fills corners (smalab
 * pixel convention) and the map image px -> plane mm, returns 1; 0 when
 * not found; -1 (err set) for an unknown family. `*perspective` is 0 when
 * the tag is seen square-on (the map is then a plain scale from its four
 * edges) and 1 when the map is the tag's full homography. */
int trk_find_apriltag(const trk_image *im, const char *family, int id, double size_mm,
                      double corners_px[4][2], double H_img_to_mm[9], int *perspective,
                      core_error *err);
/* 1 when `family` names a family this build can detect. */
int trk_apriltag_family_known(const char *family);

/* 3×3 homography helpers (row-major). */
void trk_homography_apply(const double H[9], double x, double y, double *u, double *v);
int trk_homography_invert(const double H[9], double Hinv[9]);

/* beam_frame.c: reverses every frame's marker order in place. */
void trk_reverse_markers(core_marker_table *t);
/* 1 when the last marker is the clamp end: it moves clearly less than the
 * first; or, when neither end moves, it is nearer the image border. */
int trk_should_reverse(const core_marker_table *t, int width, int height);
/* Fits the rest shape through the rest positions `rest` (2 x n px), fills
 * cal's origin/axis/y_sign/mm_per_px and self-check (cal->homography must
 * be set) and the table's x_mm, y_mm. */
int trk_beam_frame(core_marker_table *t, const double *markers_mm, int stretching_wire,
                   const double *rest, tracking_calibration *cal, core_error *err);

/* rest.c: which frames are at rest. */
#define TRK_STILL_PX 0.5 /* a still frame: every marker within this of the rest window */
typedef struct trk_rest_request {
    long first, last; /* frames named by the recording; first = -1: search */
    long before;      /* search frames before this one (the LED onset); <= 0: no sync */
    size_t window;    /* frames of the stillest window */
} trk_rest_request;
/* Fills `rest` (2 x n px, each marker's median over the frames at rest) and
 * cal's rest_* fields; -1 with err (status 1) when no still window exists.
 * `crowded` (n_frames x n_markers, NULL: none) marks detections with a bright
 * non-marker region beside them: they are left out of a marker's median when
 * it has enough clean frames at rest (TRK_REST_MIN_CLEAN), and out of the
 * stillness test. */
#define TRK_REST_MIN_CLEAN 1 /* one clean frame beats crowded ones: in a short window a
                                 glint lit two frames of three leaves few clean (with 3 the
                                 stillest 5 frames' clamp marker took the glint's pull,
                                 0.4 px, and the unpulled frames looked in motion) */
int trk_rest_select(const core_marker_table *t, const unsigned char *crowded,
                    const trk_rest_request *q, double *rest, tracking_calibration *cal,
                    core_error *err);

#endif
