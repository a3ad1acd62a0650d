/* tracking.h — reflective markers on a bending beam, from gray frames to
 * sub-pixel tracks in the image and in the beam frame (interfaces.md §3).
 *
 * The tracker never decodes video: the caller (the `run` pipeline or
 * `smalab track`) decodes each frame once and hands the same 8-bit gray
 * buffer to tracking_feed and to any other per-frame consumer (the LED
 * detector of sync/). Frames are processed as they come and never stored;
 * only the per-frame marker table grows (n_markers × 6 doubles per frame).
 *
 * Typical use:
 *
 *     tracking_config cfg;
 *     tracking_config_defaults(&cfg);
 *     cfg.n_markers = actuator.n_markers;  cfg.markers_mm = actuator.markers_mm;
 *     cfg.tag_family = rec.tag_family; ...  (or cfg.mm_per_px = rec.mm_per_px)
 *     tracking_session *s = tracking_create(&cfg, &err);
 *     for each decoded frame k = 0, 1, 2, ...:
 *         tracking_feed(s, gray, width, height, stride, k, &err);
 *     core_marker_table *markers;  tracking_calibration cal;
 *     tracking_finish(s, &markers, &cal, &err);
 *     (fill markers->time_s from the frame clock / sync)
 *     tracking_write_markers_csv("out/markers.csv", markers, &err); ...
 *     core_marker_table_destroy(markers);  tracking_destroy(s);
 *
 * What the tracker does, frame by frame:
 *   1. Calibration, first frames only: the AprilTag named by the config is
 *      searched on frames 0 .. tag_search_frames-1 (stopped once found);
 *      its corners are refined on the image's edges (a line fitted to each
 *      edge of the black square); seen square-on, the scale comes from the
 *      whole cell grid (every edge between cells of different colour in the
 *      decoded code, one similarity fitted through them, outliers beyond 3
 *      sigma left out: H.264 blocks that shift one outer edge average out);
 *      seen at an angle, its corners give the homography px -> plane mm.
 *   2. Initialisation (once the scale is known; earlier frames are NaN):
 *      full-frame bright-blob searches at a few thresholds between the
 *      background and the brightest things, each looking for the chain of
 *      n_markers blobs whose consecutive distances match markers_mm at the
 *      calibrated scale (-30 %/+15 %), that turns smoothly and whose blobs
 *      are alike and round; the best chain over the thresholds wins. Blobs
 *      inside the tag, the LED and stationary glints do not form such a
 *      chain and are ignored. When no whole chain is in view, a chain with
 *      one marker missing (behind a probe, out of the frame) is taken, then
 *      one with two missing (every chord within 10 % of markers_mm), so
 *      that the markers in view are reported from the first frame; the
 *      missing ones join through the chain when they appear (with symmetric
 *      spacing, markers hidden at one end may turn up beyond the other end:
 *      the numbers since the initialisation are then moved by one for each).
 *      The candidates continuing the chain beyond its ends are counted then
 *      (the marker-count self-check, tracking_calibration.chain_candidates).
 *   3. Steady state: each marker's position is predicted from its previous
 *      frames (constant velocity), blobs are searched only in a window
 *      around the prediction, and predictions and blobs are matched one to
 *      one. A marker not found is NaN for that frame; a lost marker is
 *      searched for over the full frame and re-acquired only where the
 *      chain geometry (distance to its tracked neighbours) says it belongs,
 *      so it comes back with its own identity. A window region much larger
 *      than the marker (the marker merged with a glint beside it) is cut
 *      at the lowest of a few higher thresholds that separates it; bright
 *      regions beside a marker are excluded centres of its centroid.
 *   4. Sub-pixel centroid of every detection: local background (median of
 *      a ring around the blob) subtracted, intensity-weighted centroid in a
 *      soft-edged circular window re-centred until it moves < 0.005 px
 *      (Crocker & Grier 1996; trackpy's refinement). When growing the window
 *      by a pixel moves the centroid (a lit clamp face, the beam's end or a
 *      motion tail touching the marker), the marker is located by its own
 *      edges instead: along 24 rays the radius where the profile crosses
 *      half-way between the spot's inside and what lies just outside it on
 *      that ray, a circle fitted through them (a marker covers what lies
 *      behind it, so light beside it only moves its own rays' half level);
 *      where no clean edge runs all round, only the spot's upper 70 % is
 *      weighed.
 *      `quality` is the 1σ per-axis uncertainty: the ring's noise (MAD)
 *      propagated, plus that window-growth shift.
 *      The blobs themselves (threshold, 8-connected regions, their moments
 *      and the frame's background histograms) are OpenCV's core/imgproc;
 *      this refinement is ours because it is more accurate: on rendered
 *      markers (tests/tracking/test_tracking_centroid) 0.016 px RMS against
 *      0.030 px for cv::moments of the thresholded region and 0.11 px for
 *      its plain centroid (noise 3 DN).
 *   5. tracking_finish: marker 0 is the chain end that moves least (the
 *      clamp end; in a video without motion, the end nearer the image
 *      border; with uneven spacing, the spacing decides); the rest shape
 *      (each marker's median over the frames at rest: tracking_set_rest_window,
 *      tracking/rest.c; detections with a glint or other bright non-marker
 *      region beside them are left out when the marker has clean ones) is fitted by x(s), y(s) quadratic in
 *      the arc length s of markers_mm (a constant-curvature arc to second
 *      order); the origin is that fit at s = 0 and the x axis its tangent at
 *      s = 0 (not the chord); y points to the side the tip moves to.
 */
#ifndef SMALAB_TRACKING_H
#define SMALAB_TRACKING_H

#include <stddef.h>
#include <stdint.h>

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the tracker needs to know. Pointers are borrowed: they must stay
 * valid until tracking_create returns (the session copies them). */
typedef struct tracking_config {
    size_t n_markers;          /* markers on the beam (actuator markers_mm); 2 to 256 */
    const double *markers_mm;  /* arc-length position of each marker from the clamp, mm,
                                  strictly increasing */
    int stretching_wire;       /* 1: the markers sit on a wire that stretches under its
                                  load (a linear actuator): its rest span is not the
                                  markers_mm spacing, so the chord self-check is skipped */
    /* Calibration: an AprilTag in the beam plane, else the fallback scale. */
    const char *tag_family;    /* "tag36h11", "tag25h9", "tag16h5", "tagStandard41h12"...;
                                  NULL or "" for no tag */
    int tag_id;                /* the tag's id in its family */
    double tag_size_mm;        /* edge length of the tag's black square, mm */
    double mm_per_px;          /* fallback scale when there is no tag (or it is not
                                  found); 0 = none. No tag and no fallback: an error. */
    int tag_search_frames;     /* frames searched for the tag (default 5) */
    int rest_frames;           /* frames of the stillest window searched for the rest
                                   shape (default 5) */
    /* Detection. */
    double threshold_dn;       /* blob threshold above the background, DN; 0 = automatic
                                  (from the first frame's background and noise) */
    double min_radius_px;      /* smallest marker radius considered (default 1.5) */
    double max_radius_px;      /* largest marker radius considered (default 15) */
    double search_margin_px;   /* extra search-window half-size around the predicted
                                  position beyond the recent motion (default 8) */
    int lost_frames_max;       /* frames a marker may stay lost before the whole
                                  chain is re-initialised from a full frame (default 30) */
} tracking_config;

/* Fills `cfg` with the defaults above (no markers, no calibration). */
void tracking_config_defaults(tracking_config *cfg);

/* The image -> beam-frame transform found by the tracker. */
typedef struct tracking_calibration {
    char method[32];            /* "apriltag" or "mm_per_px" */
    double mm_per_px;           /* scale in the beam plane near the beam (mean over the
                                   rest markers when a homography is used) */
    double origin_px[2];        /* beam-frame origin (the clamp, arc 0) in the image, px */
    double axis_angle_rad;      /* image angle of the beam-frame x axis (atan2 of its
                                   direction in px; image y points down) */
    int y_sign;                 /* +1: beam y = x axis turned by +90° in the image
                                   (i.e. clockwise on screen), -1: the other way */
    int has_tag;                /* 1 when an AprilTag was detected */
    char tag_family[32];
    int tag_id;
    double tag_size_mm;
    long tag_frame;             /* frame where the tag was detected */
    double tag_corners_px[4][2];/* AprilTag corner order: (-1,1),(1,1),(1,-1),(-1,-1)
                                   in tag coordinates, px */
    int perspective;            /* 1: the tag was seen at an angle and `homography` is
                                   its full perspective map; 0: a plain scale */
    double homography[9];       /* row-major 3×3, image px -> beam plane mm (identity ×
                                   mm_per_px when seen square-on or without a tag) */
    /* Internal to the beam frame: origin and axis in the tag plane, mm. */
    double origin_plane_mm[2];
    double axis_plane_rad;
    int plane_y_sign;           /* beam y = +-(x axis turned +90°) in the tag plane */
    double rest_curvature_per_mm; /* curvature of the fitted rest shape, 1/mm (signed
                                     in the beam frame) */
    /* The rest shape's frames and its self-check (docs/outputs.md). */
    char rest_method[32];       /* "manifest" (calibration.rest_frames), "still_before_onset"
                                   (sync), "stillest_early_window" (no sync) */
    long rest_first_frame, rest_last_frame; /* first and last frame used */
    size_t rest_frames_used;    /* frames combined (median per marker) */
    double rest_spread_px;      /* largest distance of a marker from its rest position
                                   over those frames, px */
    double rest_fit_residual_mm;/* RMS distance of the rest markers from the fitted shape
                                   (x(s), y(s) quadratic), mm */
    double rest_chord_error_mm; /* largest |chord between neighbouring rest markers -
                                   markers_mm spacing| (chords shorten by the rest bend,
                                   well under this tolerance); NaN for a stretching wire */
    double axis_sigma_rad;      /* 1-sigma uncertainty of the clamp axis from the fit
                                   residual (least-squares tangent error at s = 0; NaN
                                   with 3 markers or fewer) */
    /* The marker count self-check: a markers_mm that declares fewer markers
     * than the video shows matches a sub-chain, one that declares one too
     * many a chain with a marker "hidden"; both would track silently. */
    size_t markers_declared;    /* n_markers (markers_mm) */
    long chain_frame;           /* frame where the chain was first found */
    size_t chain_candidates;    /* marker-like bright candidates on the chain line then: the
                                   chain's markers in view plus those continuing it beyond
                                   either end, a chord further each (at most n_markers;
                                   fewer when some were hidden then) */
    size_t markers_never_seen;  /* declared markers detected in no frame (should be 0) */
    int self_check_ok;          /* 0: chord error > TRACKING_CHORD_TOL_MM, residual >
                                   TRACKING_RESIDUAL_TOL_MM, chain_candidates > n_markers
                                   or a marker never seen: the beam frame is suspect */
} tracking_calibration;

/* Self-check tolerances (mm) beyond which the run warns. */
#define TRACKING_CHORD_TOL_MM 0.5
#define TRACKING_RESIDUAL_TOL_MM 0.1

typedef struct tracking_session tracking_session;

/* Creates a session. Errors (status 2): fewer than 2 markers, markers_mm not
 * increasing, no tag and no mm_per_px, an unknown tag family. */
tracking_session *tracking_create(const tracking_config *cfg, core_error *err);
void tracking_destroy(tracking_session *s);

/* Feeds frame `frame_index` (0, 1, 2, ... consecutively): `gray` is
 * width × height 8-bit pixels, row r starting at gray + r * stride; borrowed
 * for the call only. Returns 0, or -1 with `err` set (status 1) when the
 * frames are not consecutive, the size changes, or the tag was not found by
 * the end of the tag search and there is no fallback scale. */
int tracking_feed(tracking_session *s, const uint8_t *gray, int width, int height,
                  size_t stride, long frame_index, core_error *err);

/* Writes the 8-bit gray of the frame's rectangle x .. x+w-1, y .. y+h-1
 * (inside the frame) to `dst`: h rows of w bytes, `dst_stride` apart. */
typedef void (*tracking_pixels_fn)(void *user, int x, int y, int w, int h, uint8_t *dst,
                                   size_t dst_stride);

/* tracking_feed for a frame whose gray is made on demand (a decoder's
 * limited-range luma, stretched only where it is read): the session asks
 * `pixels` (with `user`) for the parts it reads, in tiles of
 * TRACKING_TILE_PX² px — the windows around the followed markers (a few
 * percent of a 1280×1024 frame), the whole frame while it calibrates or
 * searches for the chain — into a frame buffer of its own (one frame,
 * allocated on first use). The tracks are those tracking_feed gives for
 * the whole frame, bit for bit. */
#define TRACKING_TILE_PX 16
int tracking_feed_pixels(tracking_session *s, int width, int height, tracking_pixels_fn pixels,
                         void *user, long frame_index, core_error *err);

/* Ends tracking: orders markers from the clamp, fits the rest shape and
 * fills the beam-frame columns. `*markers_out` (owned by the caller, free
 * with core_marker_table_destroy) has one row per fed frame; time_s is NaN
 * (the caller fills it from sync or the frame clock). Errors (status 1): no
 * frame fed, the marker chain never found (the message names the frames
 * searched and how many blobs were seen), no frame with every marker to fit
 * the rest shape. */
int tracking_finish(tracking_session *s, core_marker_table **markers_out,
                    tracking_calibration *cal_out, core_error *err);

/* Where tracking_finish takes the rest shape from (call before it):
 * frames [first, last] when first >= 0 (calibration.rest_frames); else
 * the still frames before frame `before` (the LED onset; <= 0: no sync, the
 * stillest window of the first quarter from the first complete frame).
 * Default: no sync. tracking_finish fails (status 1) when no still window
 * exists. */
void tracking_set_rest_window(tracking_session *s, long first, long last, long before);

/* Frames in which every marker was found, after tracking_finish. */
size_t tracking_complete_frames(const tracking_session *s);

/* Image px -> beam frame mm with `cal`. */
void tracking_px_to_beam(const tracking_calibration *cal, double x_px, double y_px,
                         double *x_mm, double *y_mm);
/* Beam frame mm -> image px, the inverse of tracking_px_to_beam (for
 * drawing model shapes over the video). Returns -1 when the calibration's
 * homography is singular. */
int tracking_beam_to_px(const tracking_calibration *cal, double x_mm, double y_mm,
                        double *x_px, double *y_px);

/* Writers (atomic: nothing is left behind on failure). */

/* markers.csv: frame,time_s,marker,x_px,y_px,x_mm,y_mm,quality. */
int tracking_write_markers_csv(const char *path, const core_marker_table *t, core_error *err);

/* xypts.csv for DLTdv: pt1_cam1_X,pt1_cam1_Y,pt2_cam1_X,... one row per
 * frame, NaN when missing, in DLTdv's convention: MATLAB pixel centres
 * (x = x_px + 1) and y up from the bottom of the image
 * (y = image_height - y_px). */
int tracking_write_xypts_csv(const char *path, const core_marker_table *t, int image_height,
                             core_error *err);

/* calibration.json: method, mm_per_px, origin_px [x, y], axis_angle_rad,
 * y_sign, rest_curvature_per_mm, perspective, homography_px_to_mm, and when a
 * tag was used tag_corners_px and
 * tag {family, id, size_mm, frame, corners_px [[x,y] x4]}. */
int tracking_write_calibration_json(const char *path, const tracking_calibration *cal,
                                    core_error *err);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_TRACKING_H */
