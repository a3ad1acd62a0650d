/* track.c — the tracking session: creation, calibration on the first
 * frames, feeding frames and the finish. */
#include "track_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void use_fallback_scale(tracking_session *s);

void tracking_config_defaults(tracking_config *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->tag_search_frames = 5;
    cfg->rest_frames = 5;
    cfg->min_radius_px = 1.5;
    cfg->max_radius_px = 15.0;
    cfg->search_margin_px = 8.0;
    cfg->lost_frames_max = 30;
}

void tracking_destroy(tracking_session *s)
{
    if (!s)
        return;
    free(s->markers_mm);
    free(s->blobs);
    free(s->cut_xy);
    free(s->pos);
    free(s->vel);
    free(s->last_seen);
    free(s->radius);
    free(s->seg_px);
    free(s->assigned);
    free(s->others);
    trk_work_free(&s->work);
    trk_tiles_free(&s->tiles);
    core_marker_table_destroy(s->table);
    free(s->crowded);
    free(s);
}

tracking_session *tracking_create(const tracking_config *cfg, core_error *err)
{
    if (cfg->n_markers < 2 || cfg->n_markers > 256 || !cfg->markers_mm) {
        core_error_set(err, CORE_EXIT_USAGE,
                       "tracking needs 2 to 256 markers (markers_mm in the actuator), got %zu",
                       cfg->n_markers);
        return NULL;
    }
    for (size_t j = 1; j < cfg->n_markers; j++)
        if (!(cfg->markers_mm[j] > cfg->markers_mm[j - 1])) {
            core_error_set(err, CORE_EXIT_USAGE,
                           "markers_mm must be strictly increasing (entry %zu: %g after %g)", j,
                           cfg->markers_mm[j], cfg->markers_mm[j - 1]);
            return NULL;
        }
    int has_tag = cfg->tag_family && cfg->tag_family[0];
    if (has_tag && !trk_apriltag_family_known(cfg->tag_family)) {
        core_error_set(err, CORE_EXIT_USAGE,
                       "unknown AprilTag family '%s' (expected tag36h11, tag25h9, tag16h5 or "
                       "tagStandard41h12)", cfg->tag_family);
        return NULL;
    }
    if (has_tag && !(cfg->tag_size_mm > 0)) {
        core_error_set(err, CORE_EXIT_USAGE, "AprilTag size_mm must be > 0, got %g",
                       cfg->tag_size_mm);
        return NULL;
    }
    if (!has_tag && !(cfg->mm_per_px > 0)) {
        core_error_set(err, CORE_EXIT_USAGE,
                       "no calibration: give calibration.apriltag {family, id, size_mm} or "
                       "calibration.mm_per_px in the manifest");
        return NULL;
    }
    tracking_session *s = calloc(1, sizeof *s);
    size_t n = cfg->n_markers;
    if (!s)
        goto oom;
    s->cfg = *cfg;
    if (s->cfg.tag_search_frames < 1) s->cfg.tag_search_frames = 1;
    if (s->cfg.rest_frames < 1) s->cfg.rest_frames = 1;
    if (s->cfg.lost_frames_max < 1) s->cfg.lost_frames_max = 1;
    if (has_tag)
        snprintf(s->tag_family, sizeof s->tag_family, "%s", cfg->tag_family);
    s->cfg.tag_family = s->tag_family;
    s->markers_mm = malloc(n * sizeof(double));
    s->blobs = malloc(MAX_BLOBS * sizeof(trk_blob));
    s->cut_xy = malloc(2 * MAX_BLOBS * sizeof(double));
    s->pos = calloc(2 * n, sizeof(double));
    s->vel = calloc(2 * n, sizeof(double));
    s->last_seen = malloc(n * sizeof(long));
    s->radius = calloc(n, sizeof(double));
    s->seg_px = calloc(n, sizeof(double));
    s->assigned = malloc(n * sizeof(int));
    s->others = malloc(2 * (MAX_BLOBS + n) * sizeof(double));
    s->table = core_marker_table_create(n);
    if (!s->markers_mm || !s->blobs || !s->cut_xy || !s->pos || !s->vel || !s->last_seen || !s->radius ||
        !s->seg_px || !s->assigned || !s->others || !s->table)
        goto oom;
    memcpy(s->markers_mm, cfg->markers_mm, n * sizeof(double));
    s->cfg.markers_mm = s->markers_mm;
    for (size_t j = 0; j < n; j++)
        s->last_seen[j] = -1;
    s->first_init_try = s->last_init_try = -1;
    s->pending_end = -1;
    s->chain_frame = -1;
    s->rest_request = (trk_rest_request){-1, -1, 0, (size_t)s->cfg.rest_frames};
    if (!has_tag) {
        s->tag_search_done = 1;
        use_fallback_scale(s);
    }
    return s;
oom:
    tracking_destroy(s);
    core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    return NULL;
}

/* ------------------------------------------------------------------------ */
/* Calibration on the first frames                                          */
/* ------------------------------------------------------------------------ */

static void use_fallback_scale(tracking_session *s)
{
    double m = s->cfg.mm_per_px;
    double H[9] = {m, 0, 0, 0, m, 0, 0, 0, 1};
    memcpy(s->H, H, sizeof H);
    s->px_per_mm = 1.0 / m;
    s->scale_known = 1;
}

/* Local scale (px per mm) of the inverse homography at image point (x, y). */
static double local_px_per_mm(const double H[9], double x, double y)
{
    double u0, v0, ux, vx, uy, vy;
    trk_homography_apply(H, x, y, &u0, &v0);
    trk_homography_apply(H, x + 1, y, &ux, &vx);
    trk_homography_apply(H, x, y + 1, &uy, &vy);
    double det = (ux - u0) * (vy - v0) - (uy - u0) * (vx - v0); /* mm^2 per px^2 */
    return 1.0 / sqrt(fabs(det));
}

static int calibrate_step(tracking_session *s, const trk_image *im, core_error *err)
{
    if (s->tag_search_done)
        return 0;
    int r = trk_find_apriltag(im, s->tag_family, s->cfg.tag_id, s->cfg.tag_size_mm, s->corners,
                              s->H, &s->tag_perspective, err);
    if (r < 0)
        return -1;
    if (r == 1) {
        double cx = 0, cy = 0;
        for (int c = 0; c < 4; c++) {
            cx += 0.25 * s->corners[c][0];
            cy += 0.25 * s->corners[c][1];
        }
        s->tag_found = 1;
        s->tag_frame = s->n_fed;
        s->tag_search_done = 1;
        s->scale_known = 1;
        s->px_per_mm = local_px_per_mm(s->H, cx, cy);
        return 0;
    }
    if (s->n_fed + 1 >= s->cfg.tag_search_frames) {
        s->tag_search_done = 1;
        if (s->cfg.mm_per_px > 0) {
            use_fallback_scale(s);
            return 0;
        }
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "AprilTag %s id %d not found in frames 0-%ld and no "
                              "calibration.mm_per_px fallback in the manifest (is the tag in "
                              "view, flat, lit evenly and at least ~40 px wide?)",
                              s->tag_family, s->cfg.tag_id, s->n_fed);
    }
    return 0;
}

/* Blobs inside the tag (its white cells) are never markers. */
int trk_inside_tag(const tracking_session *s, double x, double y)
{
    if (!s->tag_found)
        return 0;
    double cx = 0, cy = 0;
    for (int c = 0; c < 4; c++) {
        cx += 0.25 * s->corners[c][0];
        cy += 0.25 * s->corners[c][1];
    }
    /* Point in the quad grown by 40% about its centre (covers the white
     * border around the black square). */
    int sign = 0;
    for (int c = 0; c < 4; c++) {
        double ax = cx + 1.4 * (s->corners[c][0] - cx), ay = cy + 1.4 * (s->corners[c][1] - cy);
        int d = (c + 1) % 4;
        double bx = cx + 1.4 * (s->corners[d][0] - cx), by = cy + 1.4 * (s->corners[d][1] - cy);
        double cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax);
        int sg = cross > 0 ? 1 : -1;
        if (sign && sg != sign)
            return 0;
        sign = sg;
    }
    return 1;
}

void tracking_set_rest_window(tracking_session *s, long first, long last, long before)
{
    s->rest_request.first = first;
    s->rest_request.last = last;
    s->rest_request.before = before;
}

size_t tracking_complete_frames(const tracking_session *s)
{
    return s->complete_frames;
}

static int feed(tracking_session *s, const trk_image *im, long frame_index, core_error *err)
{
    int width = im->width, height = im->height;
    if (frame_index != s->n_fed)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "tracking: frame %ld fed, expected frame %ld (frames must be "
                              "consecutive from 0)", frame_index, s->n_fed);
    if (s->n_fed == 0) {
        s->width = width;
        s->height = height;
    } else if (width != s->width || height != s->height) {
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "frame %ld: size %dx%d differs from the first frame's %dx%d",
                              frame_index, width, height, s->width, s->height);
    }
    /* The tag search and the background estimate read the whole frame. */
    if (!s->tag_search_done || (s->scale_known && !s->have_threshold))
        trk_tiles_need(s->work.tiles, 0, 0, width - 1, height - 1);
    if (calibrate_step(s, im, err))
        return -1;
    size_t row = core_marker_table_append(s->table, NAN);
    if (row == (size_t)-1 || trk_crowded_grow(s))
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    int rc = 0;
    if (s->scale_known) {
        if (!s->have_threshold) {
            trk_tiles_need(s->work.tiles, 0, 0, width - 1, height - 1);
            if (trk_image_background(im, &s->bg, &s->noise, &s->bright))
                return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
            s->have_threshold = 1;
        }
        /* The chain search is costly; once it has failed for a while,
         * it is retried on every 10th frame only. */
        int retry = s->init_failures < 50 || s->n_fed % 10 == 0;
        if (s->initialised)
            rc = trk_track_frame(s, im, row, err);
        else if (retry)
            rc = trk_try_initialise(s, im, row, err);
    }
    s->n_fed++;
    return rc;
}

int tracking_feed(tracking_session *s, const uint8_t *gray, int width, int height,
                  size_t stride, long frame_index, core_error *err)
{
    trk_image im = {gray, width, height, stride};
    s->work.tiles = NULL;
    return feed(s, &im, frame_index, err);
}

int tracking_feed_pixels(tracking_session *s, int width, int height, tracking_pixels_fn pixels,
                         void *user, long frame_index, core_error *err)
{
    if (width < 1 || height < 1 || trk_tiles_begin(&s->tiles, width, height, pixels, user))
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory for a %dx%d frame",
                              width, height);
    trk_image im = {s->tiles.pix, width, height, s->tiles.stride};
    s->work.tiles = &s->tiles;
    return feed(s, &im, frame_index, err);
}

/* The error when no chain was ever found: the candidates seen and the best
 * partial chain, with the first spacing that failed. */
static int chain_not_found(const tracking_session *s, core_error *err)
{
    size_t n = s->cfg.n_markers, j = s->fail_j;
    char best[256] = "", nearest[64] = "no candidate left";
    if (!isnan(s->fail_nearest_px))
        snprintf(nearest, sizeof nearest, "nearest candidate at %.1f px", s->fail_nearest_px);
    if (s->partial_len > 0)
        snprintf(best, sizeof best,
                 "; the best chain has %zu of %zu, spacing of markers %zu-%zu expected %.1f px "
                 "(%.4g mm at %.4g mm/px), %s",
                 s->partial_len, n, j, j + 1, s->fail_expected_px,
                 s->markers_mm[j + 1] - s->markers_mm[j], 1 / s->px_per_mm, nearest);
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "no chain of %zu markers (markers_mm) in frames %ld-%ld (every 10th "
                          "after the first 50): at most %d candidates (bright blobs) per "
                          "frame%s (check markers_mm, the tag size, the threshold, the lighting)",
                          n, s->first_init_try, s->last_init_try, s->most_blobs, best);
}

int tracking_finish(tracking_session *s, core_marker_table **markers_out,
                    tracking_calibration *cal_out, core_error *err)
{
    *markers_out = NULL;
    if (s->n_fed == 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: no frame was fed");
    if (!s->scale_known)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "AprilTag %s id %d not found in frames 0-%ld and no "
                              "calibration.mm_per_px fallback in the manifest",
                              s->tag_family, s->cfg.tag_id, s->n_fed - 1);
    size_t n = s->cfg.n_markers;
    if (s->first_init_try >= 0 && !s->initialised && s->last_seen[0] < 0)
        return chain_not_found(s, err);
    core_marker_table *t = s->table;
    /* Marker 0 is the clamp end: the end that moves least (or, in a video
     * without motion, the end nearer the image border). With uneven spacing
     * the chain search already fixed the direction. */
    if (trk_spacing_symmetric(s) && trk_should_reverse(t, s->width, s->height)) {
        trk_reverse_markers(t);
        for (size_t f = 0; f < t->n_frames; f++)
            for (size_t j = 0; j < n / 2; j++) {
                unsigned char *a = s->crowded + f * n + j, *b = s->crowded + f * n + n - 1 - j;
                unsigned char c = *a;
                *a = *b, *b = c;
            }
    }
    tracking_calibration cal;
    memset(&cal, 0, sizeof cal);
    if (s->tag_found) {
        snprintf(cal.method, sizeof cal.method, "apriltag");
        cal.has_tag = 1;
        snprintf(cal.tag_family, sizeof cal.tag_family, "%s", s->tag_family);
        cal.tag_id = s->cfg.tag_id;
        cal.tag_size_mm = s->cfg.tag_size_mm;
        cal.tag_frame = s->tag_frame;
        memcpy(cal.tag_corners_px, s->corners, sizeof s->corners);
        cal.perspective = s->tag_perspective;
    } else {
        snprintf(cal.method, sizeof cal.method, "mm_per_px");
        cal.tag_frame = -1;
    }
    memcpy(cal.homography, s->H, sizeof s->H);
    double *rest = malloc(2 * n * sizeof(double));
    if (!rest)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    int rc = trk_rest_select(t, s->crowded, &s->rest_request, rest, &cal, err) ||
             trk_beam_frame(t, s->markers_mm, s->cfg.stretching_wire, rest, &cal, err);
    free(rest);
    if (rc)
        return -1;
    s->complete_frames = 0;
    for (size_t f = 0; f < t->n_frames; f++) {
        int complete = 1;
        for (size_t j = 0; j < n && complete; j++)
            complete = !isnan(t->x_px[f * n + j]);
        s->complete_frames += complete;
    }
    /* The marker count self-check: markers_mm declaring fewer markers than
     * continue the chain, or markers never seen (declaring too many). */
    cal.markers_declared = n;
    cal.chain_frame = s->chain_frame;
    cal.chain_candidates = s->chain_candidates;
    cal.markers_never_seen = 0;
    for (size_t j = 0; j < n; j++) {
        size_t f = 0;
        while (f < t->n_frames && isnan(t->x_px[f * n + j]))
            f++;
        cal.markers_never_seen += f == t->n_frames;
    }
    if (cal.chain_candidates > n || cal.markers_never_seen > 0) /* fewer: some hidden then */
        cal.self_check_ok = 0;
    *cal_out = cal;
    *markers_out = t;
    s->table = core_marker_table_create(n); /* the session keeps an empty one */
    if (s->crowded)
        memset(s->crowded, 0, s->crowded_rows * n);
    return 0;
}
