/* track_internal.h — the tracking session's state, shared by its files:
 * track.c (session, calibration, feed, finish), track_detect.c (full-frame
 * detection, centroid refinement, the per-frame record), track_chain.c
 * (initialisation: choosing the marker chain) and track_follow.c
 * (frame-to-frame identity, windows, gaps and re-acquisition). */
#ifndef SMALAB_TRACK_INTERNAL_H
#define SMALAB_TRACK_INTERNAL_H

#include "internal.h"

#define MAX_BLOBS 512
#define MAX_CHAIN_CANDIDATES 160
#define MAX_WINDOW_GAP 3 /* frames a window keeps following an unseen marker */
#define TRK_MAX_HIDDEN 2 /* markers that may be hidden when the chain is first found */
#define TRK_MERGED_RADIUS 1.25 /* a window radius this many times the chain's median: merged */

struct tracking_session {
    tracking_config cfg;
    double *markers_mm;
    char tag_family[32];
    int width, height;
    long n_fed;
    trk_work work;
    trk_tiles tiles;  /* the frame buffer of tracking_feed_pixels */
    trk_blob *blobs;  /* full-frame or window detections of the current frame */
    int n_blobs;
    double *cut_xy;   /* centres of regions cut by a window's edge this frame (2 each) */
    int n_cut;
    /* threshold */
    int have_threshold;
    double bg, noise, bright;
    int threshold;
    /* calibration */
    int scale_known, tag_found, tag_search_done, tag_perspective;
    long tag_frame;
    double corners[4][2];
    double H[9];      /* image px -> plane mm */
    double px_per_mm; /* expected image px per mm in the beam plane */
    /* chain state */
    int initialised;
    long first_init_try, last_init_try;
    long init_failures; /* consecutive frames the chain search failed */
    int most_blobs;
    /* the longest partial chain the whole-chain search found (for the error
     * when none is complete): its markers, the first spacing that failed
     * (between markers fail_j and fail_j + 1, 0-based), its expected length
     * and the candidate distance nearest to it, px */
    size_t partial_len, fail_j;
    double fail_expected_px, fail_nearest_px;
    double *pos, *vel;   /* N x 2: last position, velocity px/frame */
    long *last_seen;     /* frame index, -1 never */
    double *radius;      /* centroid window radius per marker, px */
    double *seg_px;      /* N-1 chord lengths at initialisation, px */
    long pending_end;    /* end (0 or N-1) whose markers were hidden at initialisation
                            and may turn up beyond the other end (symmetric spacing);
                            -1: none */
    size_t pending_count; /* how many hidden there, from that end (1..TRK_MAX_HIDDEN) */
    long init_row;       /* table row of the last initialisation */
    long chain_frame;    /* frame of the first initialisation, -1 before */
    size_t chain_candidates; /* tracking_calibration.chain_candidates, found then */
    /* per-frame scratch */
    int *assigned;       /* N: blob index or -1 */
    double *others;      /* coordinates of other centres for the centroid */
    size_t complete_frames;
    trk_rest_request rest_request; /* where the rest shape comes from */
    core_marker_table *table;
    unsigned char *crowded; /* table-shaped (row x marker): trk_centroid.crowded of each
                               detection, for the rest shape */
    size_t crowded_rows;    /* rows allocated in `crowded` */
};

/* track.c */
int trk_inside_tag(const tracking_session *s, double x, double y);

/* track_detect.c */
/* Blob threshold at `level` of the way from the background to the bright
 * things (or the configured threshold_dn). */
void trk_set_threshold(tracking_session *s, double level);
double trk_min_area(const tracking_session *s);
double trk_max_area(const tracking_session *s);
/* The area from which a region at marker j is the marker merged with
 * something bright beside it (a glint, a lit edge), px². */
double trk_merged_area(const tracking_session *s, size_t j);
/* Full-frame detection at the current threshold into s->blobs (the tag's
 * cells and streaks dropped). */
int trk_detect_full(tracking_session *s, const trk_image *im, core_error *err);
double trk_blob_window_radius(const tracking_session *s, const trk_blob *b);
trk_centroid trk_refine_marker(tracking_session *s, const trk_image *im, size_t j, double x,
                               double y, const double *pts);
double trk_dist2(double ax, double ay, double bx, double by);
/* Stores marker j's refined position in table row `row`. */
void trk_record(tracking_session *s, size_t row, size_t j, const trk_centroid *c);
/* Grows `crowded` to the table's rows (new rows clean); -1 when out of memory. */
int trk_crowded_grow(tracking_session *s);

/* track_chain.c */
double trk_turn_angle(double ax, double ay, double bx, double by);
int trk_spacing_symmetric(const tracking_session *s);
/* Searches the frame for the chain; on success sets the markers of `row`
 * and the tracking state. Returns 0 (found or not), -1 on error. */
int trk_try_initialise(tracking_session *s, const trk_image *im, size_t row, core_error *err);

/* track_follow.c */
/* Cuts region `b` at the lowest of a few thresholds up to its peak that
 * separates it into two or more parts (at most 8, into `parts`); where none
 * does but a bright core stands out (a saturated glint on a dimmer marker),
 * into that core and the rest of the region. Returns their count (< 2: it
 * did not separate), -1 when out of memory. */
int trk_split_region(tracking_session *s, const trk_image *im, const trk_blob *b,
                     trk_blob parts[8]);
/* Tracks every marker from the previous frames into `row`. */
int trk_track_frame(tracking_session *s, const trk_image *im, size_t row, core_error *err);

#endif
