/* track.c — the tracking session: calibration on the first frames, chain
 * initialisation, windowed tracking with identity, and the finish. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_BLOBS 512
#define MAX_CHAIN_CANDIDATES 160
#define MAX_WINDOW_GAP 3 /* frames a window keeps following an unseen marker */

struct tracking_session {
    tracking_config cfg;
    double *markers_mm;
    char tag_family[32];
    int width, height;
    long n_fed;
    trk_work work;
    trk_blob *blobs;  /* full-frame or window detections of the current frame */
    int n_blobs;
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
    double *pos, *vel;   /* N x 2: last position, velocity px/frame */
    long *last_seen;     /* frame index, -1 never */
    double *radius;      /* centroid window radius per marker, px */
    double *seg_px;      /* N-1 chord lengths at initialisation, px */
    /* per-frame scratch */
    int *assigned;       /* N: blob index or -1 */
    double *others;      /* coordinates of other centres for the centroid */
    size_t complete_frames;
    core_marker_table *table;
};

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
    free(s->pos);
    free(s->vel);
    free(s->last_seen);
    free(s->radius);
    free(s->seg_px);
    free(s->assigned);
    free(s->others);
    trk_work_free(&s->work);
    core_marker_table_destroy(s->table);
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
    s->pos = calloc(2 * n, sizeof(double));
    s->vel = calloc(2 * n, sizeof(double));
    s->last_seen = malloc(n * sizeof(long));
    s->radius = calloc(n, sizeof(double));
    s->seg_px = calloc(n, sizeof(double));
    s->assigned = malloc(n * sizeof(int));
    s->others = malloc(2 * (MAX_BLOBS + n) * sizeof(double));
    s->table = core_marker_table_create(n);
    if (!s->markers_mm || !s->blobs || !s->pos || !s->vel || !s->last_seen || !s->radius ||
        !s->seg_px || !s->assigned || !s->others || !s->table)
        goto oom;
    memcpy(s->markers_mm, cfg->markers_mm, n * sizeof(double));
    s->cfg.markers_mm = s->markers_mm;
    for (size_t j = 0; j < n; j++)
        s->last_seen[j] = -1;
    s->first_init_try = s->last_init_try = -1;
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
static int inside_tag(const tracking_session *s, double x, double y)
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

/* ------------------------------------------------------------------------ */
/* Detection helpers                                                        */
/* ------------------------------------------------------------------------ */

static void set_threshold(tracking_session *s, double level)
{
    double t;
    if (s->cfg.threshold_dn > 0)
        t = s->cfg.threshold_dn;
    else
        t = fmax(level * (s->bright - s->bg), fmax(6 * s->noise, 15.0));
    s->threshold = (int)fmin(s->bg + t, 250);
}

static double min_area(const tracking_session *s)
{
    return fmax(3.0, 0.5 * M_PI * s->cfg.min_radius_px * s->cfg.min_radius_px);
}

static double max_area(const tracking_session *s)
{
    return 1.5 * M_PI * s->cfg.max_radius_px * s->cfg.max_radius_px;
}

static int detect_full(tracking_session *s, const trk_image *im, core_error *err)
{
    int n = trk_detect_blobs(im, 0, 0, im->width - 1, im->height - 1, s->threshold,
                             min_area(s), max_area(s), s->blobs, MAX_BLOBS, &s->work);
    if (n < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    /* Drop the tag's cells and elongated streaks (edges, cables). */
    int m = 0;
    for (int i = 0; i < n; i++) {
        const trk_blob *b = &s->blobs[i];
        if (inside_tag(s, b->x, b->y) || b->elongation > 3.0)
            continue;
        s->blobs[m++] = *b;
    }
    s->n_blobs = m;
    return 0;
}

static double blob_window_radius(const tracking_session *s, const trk_blob *b)
{
    /* Just past the thresholded region: most of the signal, little noise
     * (a wider window only adds noise; being re-centred it adds no bias). */
    double r = sqrt(b->area / M_PI) + 1.0;
    return fmin(fmax(r, 3.0), 1.5 * s->cfg.max_radius_px + 2.0);
}

/* Refines the position of marker j from coarse position (x, y). The other
 * markers' positions in `pts` (2 x n, NaN when unknown) are excluded
 * centres, so that a close neighbour does not pull the centroid; other
 * bright things touching it are handled in trk_refine_centroid. */
static trk_centroid refine_marker(tracking_session *s, const trk_image *im, size_t j, double x,
                                  double y, const double *pts)
{
    size_t n_others = 0;
    double reach = 3 * s->radius[j] + 3;
    for (size_t k = 0; k < s->cfg.n_markers; k++) {
        if (k == j || isnan(pts[2 * k]))
            continue;
        if (fabs(pts[2 * k] - x) > reach || fabs(pts[2 * k + 1] - y) > reach)
            continue;
        s->others[2 * n_others] = pts[2 * k];
        s->others[2 * n_others + 1] = pts[2 * k + 1];
        n_others++;
    }
    return trk_refine_centroid(im, x, y, s->radius[j], s->others, n_others, &s->work);
}

static double dist2(double ax, double ay, double bx, double by)
{
    return (ax - bx) * (ax - bx) + (ay - by) * (ay - by);
}

/* ------------------------------------------------------------------------ */
/* Initialisation: the chain of markers                                     */
/* ------------------------------------------------------------------------ */

/* Signed turning angle from direction (ax, ay) to (bx, by). */
static double turn_angle(double ax, double ay, double bx, double by)
{
    return atan2(ax * by - ay * bx, ax * bx + ay * by);
}

/* Greedy extension of the chain starting with blobs a, b; `gap_px` are
 * the expected chord lengths. Returns the cost, or INFINITY. */
static double extend_chain(const tracking_session *s, const int *cand, int n_cand,
                           const double *gap_px, int *chain)
{
    size_t n = s->cfg.n_markers;
    double cost = 0, prev_turn = NAN;
    for (size_t k = 1; k + 1 < n; k++) {
        const trk_blob *a = &s->blobs[chain[k - 1]], *b = &s->blobs[chain[k]];
        double dx = b->x - a->x, dy = b->y - a->y;
        int best = -1;
        double best_cost = INFINITY, best_turn = 0;
        for (int i = 0; i < n_cand; i++) {
            int ci = cand[i];
            int used = 0;
            for (size_t q = 0; q <= k && !used; q++)
                used = chain[q] == ci;
            if (used)
                continue;
            const trk_blob *c = &s->blobs[ci];
            double ex = c->x - b->x, ey = c->y - b->y;
            double ratio = sqrt(ex * ex + ey * ey) / gap_px[k];
            if (ratio < 0.7 || ratio > 1.15)
                continue;
            double turn = turn_angle(dx, dy, ex, ey);
            if (fabs(turn) > 0.6)
                continue;
            double dturn = isnan(prev_turn) ? turn : turn - prev_turn;
            double cst = (ratio - 1) * (ratio - 1) + 0.5 * dturn * dturn;
            if (cst < best_cost) {
                best_cost = cst;
                best = ci;
                best_turn = turn;
            }
        }
        if (best < 0)
            return INFINITY;
        chain[k + 1] = best;
        cost += best_cost;
        prev_turn = best_turn;
    }
    /* Markers are alike: penalise a chain mixing sizes (a glint, the LED). */
    double mean_la = 0, var_la = 0;
    for (size_t k = 0; k < n; k++)
        mean_la += log(s->blobs[chain[k]].area) / n;
    for (size_t k = 0; k < n; k++) {
        double d = log(s->blobs[chain[k]].area) - mean_la;
        var_la += d * d / n;
    }
    /* ... and a round marker beats a streak or a glint on an edge. */
    double elong = 0;
    for (size_t k = 0; k < n; k++) {
        double e = s->blobs[chain[k]].elongation - 1;
        elong += e * e / n;
    }
    return cost + 0.2 * var_la + 0.2 * elong;
}

static int spacing_symmetric(const tracking_session *s)
{
    size_t n = s->cfg.n_markers;
    const double *m = s->markers_mm;
    for (size_t k = 0; k + 1 < n; k++) {
        double a = m[k + 1] - m[k], b = m[n - 1 - k] - m[n - 2 - k];
        if (fabs(a - b) > 0.05 * fmax(a, b))
            return 0;
    }
    return 1;
}

/* Finds the best chain of n_markers blobs among s->blobs; chain[] gets the
 * blob indices from the clamp end (under the spacing hypothesis). Returns
 * its cost, INFINITY when there is none. */
static double find_chain(tracking_session *s, int *chain)
{
    size_t n = s->cfg.n_markers;
    int cand[MAX_CHAIN_CANDIDATES];
    int n_cand = 0;
    for (int i = 0; i < s->n_blobs && n_cand < MAX_CHAIN_CANDIDATES; i++)
        cand[n_cand++] = i;
    if ((size_t)n_cand < n)
        return INFINITY;
    int *work = malloc(n * sizeof(int));
    double *gaps = malloc(2 * n * sizeof(double));
    if (!work || !gaps) {
        free(work);
        free(gaps);
        return INFINITY;
    }
    for (size_t k = 0; k + 1 < n; k++) {
        gaps[k] = (s->markers_mm[k + 1] - s->markers_mm[k]) * s->px_per_mm;
        gaps[n + k] = (s->markers_mm[n - 1 - k] - s->markers_mm[n - 2 - k]) * s->px_per_mm;
    }
    int n_orient = spacing_symmetric(s) ? 1 : 2;
    double best = INFINITY;
    for (int o = 0; o < n_orient; o++) {
        const double *g = gaps + o * n;
        for (int ia = 0; ia < n_cand; ia++)
            for (int ib = 0; ib < n_cand; ib++) {
                if (ia == ib)
                    continue;
                const trk_blob *a = &s->blobs[cand[ia]], *b = &s->blobs[cand[ib]];
                double ratio = sqrt(dist2(a->x, a->y, b->x, b->y)) / g[0];
                if (ratio < 0.7 || ratio > 1.15)
                    continue;
                work[0] = cand[ia];
                work[1] = cand[ib];
                double c = extend_chain(s, cand, n_cand, g, work) + (ratio - 1) * (ratio - 1);
                if (c < best) {
                    best = c;
                    for (size_t k = 0; k < n; k++)
                        chain[k] = o == 0 ? work[k] : work[n - 1 - k];
                }
            }
    }
    free(work);
    free(gaps);
    return best;
}

static void record(tracking_session *s, size_t row, size_t j, const trk_centroid *c)
{
    core_marker_table *t = s->table;
    size_t i = row * t->n_markers + j;
    t->x_px[i] = c->x;
    t->y_px[i] = c->y;
    t->quality[i] = c->sigma_px;
}

/* Searches the frame for the chain at a few thresholds between the
 * background and the brightest things: a low one misses nothing but lets a
 * marker merge with a lit clamp edge or the strip; a high one separates
 * them. The level giving the best chain is kept (and its blobs). */
static int find_chain_any_level(tracking_session *s, const trk_image *im, int *chain,
                                core_error *err)
{
    static const double LEVELS[] = {0.5, 0.65, 0.35, 0.8, 0.25};
    int n_levels = s->cfg.threshold_dn > 0 ? 1 : (int)(sizeof LEVELS / sizeof LEVELS[0]);
    double best = INFINITY;
    int best_level = -1;
    for (int k = 0; k < n_levels; k++) {
        set_threshold(s, LEVELS[k]);
        if (detect_full(s, im, err))
            return -1;
        if (s->n_blobs > s->most_blobs)
            s->most_blobs = s->n_blobs;
        double c = find_chain(s, chain);
        if (c < best) {
            best = c;
            best_level = k;
        }
    }
    if (best_level < 0)
        return 0;
    if (best_level != n_levels - 1) { /* detect again at the chosen level */
        set_threshold(s, LEVELS[best_level]);
        if (detect_full(s, im, err))
            return -1;
        find_chain(s, chain);
    }
    return 1;
}

static int try_initialise(tracking_session *s, const trk_image *im, size_t row, core_error *err)
{
    if (s->first_init_try < 0)
        s->first_init_try = s->n_fed;
    s->last_init_try = s->n_fed;
    size_t n = s->cfg.n_markers;
    int *chain = s->assigned;
    int found = find_chain_any_level(s, im, chain, err);
    if (found <= 0) {
        s->init_failures++;
        return found;
    }
    s->init_failures = 0;
    /* When re-initialising, keep each marker's identity: the chain end
     * nearer to the last position of the stiller end marker (the clamp,
     * which does not move while the rest of the beam may have) takes that
     * marker's number. */
    if (s->last_seen[0] >= 0 && s->last_seen[n - 1] >= 0) {
        double v0 = hypot(s->vel[0], s->vel[1]);
        double v1 = hypot(s->vel[2 * (n - 1)], s->vel[2 * (n - 1) + 1]);
        size_t anchor = v0 <= v1 ? 0 : n - 1;
        const trk_blob *first = &s->blobs[chain[0]], *last = &s->blobs[chain[n - 1]];
        double ax = s->pos[2 * anchor], ay = s->pos[2 * anchor + 1];
        int first_is_anchor = dist2(first->x, first->y, ax, ay) <= dist2(last->x, last->y, ax, ay);
        if (first_is_anchor != (anchor == 0))
            for (size_t j = 0; j < n / 2; j++) {
                int t = chain[j];
                chain[j] = chain[n - 1 - j];
                chain[n - 1 - j] = t;
            }
    }
    double *coarse = s->others + 2 * MAX_BLOBS; /* n x 2 after the exclusion list */
    for (size_t j = 0; j < n; j++) {
        coarse[2 * j] = s->blobs[chain[j]].x;
        coarse[2 * j + 1] = s->blobs[chain[j]].y;
    }
    for (size_t j = 0; j < n; j++) {
        const trk_blob *b = &s->blobs[chain[j]];
        s->radius[j] = blob_window_radius(s, b);
        trk_centroid c = refine_marker(s, im, j, b->x, b->y, coarse);
        if (!c.ok) {
            c.x = b->x;
            c.y = b->y;
            c.sigma_px = NAN;
        }
        record(s, row, j, &c);
        s->pos[2 * j] = c.x;
        s->pos[2 * j + 1] = c.y;
        s->vel[2 * j] = s->vel[2 * j + 1] = 0;
        s->last_seen[j] = s->n_fed;
    }
    for (size_t j = 0; j + 1 < n; j++)
        s->seg_px[j] = sqrt(dist2(s->pos[2 * j], s->pos[2 * j + 1], s->pos[2 * j + 2],
                                  s->pos[2 * j + 3]));
    s->initialised = 1;
    return 0;
}

/* ------------------------------------------------------------------------ */
/* Steady state                                                             */
/* ------------------------------------------------------------------------ */

typedef struct pair_cost {
    double cost;
    int marker, blob;
} pair_cost;

static int cmp_pair(const void *a, const void *b)
{
    const pair_cost *p = a, *q = b;
    if (p->cost != q->cost)
        return (p->cost > q->cost) - (p->cost < q->cost);
    if (p->marker != q->marker)
        return p->marker - q->marker;
    return p->blob - q->blob;
}

static void predict(const tracking_session *s, size_t j, double *px, double *py, double *half)
{
    double gap = (double)(s->n_fed - s->last_seen[j]);
    double vx = s->vel[2 * j], vy = s->vel[2 * j + 1];
    *px = s->pos[2 * j] + vx * gap;
    *py = s->pos[2 * j + 1] + vy * gap;
    double speed = sqrt(vx * vx + vy * vy);
    double h = s->cfg.search_margin_px + s->radius[j] + speed * (0.5 + 0.25 * gap) + 2 * (gap - 1);
    /* A marker unseen for more than a few frames has no trustworthy
     * prediction: it comes back through the chain (reacquire) or a new
     * chain search, never through a window grown onto a glint. */
    *half = gap > MAX_WINDOW_GAP ? 0 : fmin(h, 150);
}

/* Windows around the predictions; blobs seen by several windows kept once. */
static int detect_windows(tracking_session *s, const trk_image *im, double *pred, core_error *err)
{
    size_t n = s->cfg.n_markers;
    s->n_blobs = 0;
    for (size_t j = 0; j < n; j++) {
        double px, py, h;
        predict(s, j, &px, &py, &h);
        pred[3 * j] = px;
        pred[3 * j + 1] = py;
        pred[3 * j + 2] = h;
        int room = MAX_BLOBS - s->n_blobs;
        if (room <= 0)
            break;
        if (h <= 0)
            continue;
        trk_blob *dst = s->blobs + s->n_blobs;
        int wx0 = (int)floor(px - h), wy0 = (int)floor(py - h);
        int wx1 = (int)ceil(px + h), wy1 = (int)ceil(py + h);
        int got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, s->threshold, min_area(s),
                                   max_area(s), dst, room, &s->work);
        if (got == 0 && s->cfg.threshold_dn <= 0) {
            /* Nothing at the chain's threshold: a marker dimmed by motion
             * blur may still stand out at half of it. */
            int low = (int)(s->bg + 0.5 * (s->threshold - s->bg));
            got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, low, min_area(s), max_area(s), dst,
                                   room, &s->work);
        }
        if (got < 0)
            return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
        int kept = 0;
        for (int i = 0; i < got; i++) {
            trk_blob b = dst[i];
            /* A region cut by the window's edge is a neighbour seen whole in
             * its own window; the same region seen by two windows is kept once. */
            if ((b.x0 <= wx0 && wx0 > 0) || (b.y0 <= wy0 && wy0 > 0) ||
                (b.x1 >= wx1 && wx1 < im->width - 1) || (b.y1 >= wy1 && wy1 < im->height - 1))
                continue;
            int dup = 0;
            for (int k = 0; k < s->n_blobs && !dup; k++) {
                const trk_blob *o = &s->blobs[k];
                dup = o->x0 == b.x0 && o->y0 == b.y0 && o->x1 == b.x1 && o->y1 == b.y1;
            }
            if (!dup)
                s->blobs[s->n_blobs + kept++] = b;
        }
        s->n_blobs += kept;
    }
    return 0;
}

/* Is blob position (x, y) consistent with the chain for marker j, given the
 * markers already placed this frame? */
static int chain_consistent(const tracking_session *s, size_t j, double x, double y,
                            const double *now)
{
    size_t n = s->cfg.n_markers;
    if (j > 0 && !isnan(now[2 * (j - 1)])) {
        double r = sqrt(dist2(x, y, now[2 * (j - 1)], now[2 * (j - 1) + 1])) / s->seg_px[j - 1];
        if (r < 0.4 || r > 1.3)
            return 0;
    }
    if (j + 1 < n && !isnan(now[2 * (j + 1)])) {
        double r = sqrt(dist2(x, y, now[2 * (j + 1)], now[2 * (j + 1) + 1])) / s->seg_px[j];
        if (r < 0.4 || r > 1.3)
            return 0;
    }
    return 1;
}

/* Where the chain puts a missing marker j from its found neighbours: the
 * direction of the last found segment turned by the last turn; with a
 * single found neighbour, the marker's last direction from it. */
static int chain_prediction(const tracking_session *s, size_t j, const double *now, double *ex,
                            double *ey)
{
    size_t n = s->cfg.n_markers;
    for (int side = -1; side <= 1; side += 2) {
        long a = (long)j + side, b = (long)j + 2 * side, c = (long)j + 3 * side;
        if (a < 0 || b < 0 || a >= (long)n || b >= (long)n)
            continue;
        if (isnan(now[2 * a]) || isnan(now[2 * b]))
            continue;
        double dx = now[2 * a] - now[2 * b], dy = now[2 * a + 1] - now[2 * b + 1];
        double turn = 0;
        if (c >= 0 && c < (long)n && !isnan(now[2 * c]))
            turn = turn_angle(now[2 * b] - now[2 * c], now[2 * b + 1] - now[2 * c + 1], dx, dy);
        double L = sqrt(dx * dx + dy * dy);
        if (L <= 0)
            continue;
        double seg = s->seg_px[side < 0 ? j - 1 : j];
        double ct = cos(turn), st = sin(turn);
        *ex = now[2 * a] + seg * (ct * dx - st * dy) / L;
        *ey = now[2 * a + 1] + seg * (st * dx + ct * dy) / L;
        return 1;
    }
    /* One found neighbour only (a two-marker actuator): the direction the
     * marker last had from it. */
    for (int side = -1; side <= 1; side += 2) {
        long a = (long)j + side;
        if (a < 0 || a >= (long)n || isnan(now[2 * a]))
            continue;
        double dx = s->pos[2 * j] - s->pos[2 * a], dy = s->pos[2 * j + 1] - s->pos[2 * a + 1];
        double L = sqrt(dx * dx + dy * dy);
        if (L <= 0)
            continue;
        double seg = s->seg_px[side < 0 ? j - 1 : j];
        *ex = now[2 * a] + seg * dx / L;
        *ey = now[2 * a + 1] + seg * dy / L;
        return 1;
    }
    return 0;
}

/* Full-frame fallback for the markers still missing in this frame. */
static int reacquire(tracking_session *s, const trk_image *im, size_t row, double *now,
                     core_error *err)
{
    size_t n = s->cfg.n_markers;
    if (detect_full(s, im, err))
        return -1;
    int progress = 1;
    while (progress) {
        progress = 0;
        for (size_t j = 0; j < n; j++) {
            if (!isnan(now[2 * j]))
                continue;
            double ex, ey;
            if (!chain_prediction(s, j, now, &ex, &ey))
                continue;
            double tol = 0.35 * s->seg_px[j > 0 ? j - 1 : 0];
            int best = -1;
            double best_d = tol * tol;
            for (int i = 0; i < s->n_blobs; i++) {
                const trk_blob *b = &s->blobs[i];
                int taken = 0;
                for (size_t q = 0; q < n && !taken; q++)
                    taken = !isnan(now[2 * q]) && dist2(b->x, b->y, now[2 * q], now[2 * q + 1]) <
                                                      s->radius[q] * s->radius[q];
                if (taken || !chain_consistent(s, j, b->x, b->y, now))
                    continue;
                double d = dist2(b->x, b->y, ex, ey);
                if (d < best_d) {
                    best_d = d;
                    best = i;
                }
            }
            if (best < 0)
                continue;
            trk_centroid c = refine_marker(s, im, j, s->blobs[best].x, s->blobs[best].y, now);
            if (!c.ok)
                continue;
            now[2 * j] = c.x;
            now[2 * j + 1] = c.y;
            record(s, row, j, &c);
            progress = 1;
        }
    }
    return 0;
}

static int has_placed_neighbour(const tracking_session *s, size_t j, const double *now)
{
    return (j > 0 && !isnan(now[2 * (j - 1)])) ||
           (j + 1 < s->cfg.n_markers && !isnan(now[2 * (j + 1)]));
}

/* Within the marker's radius plus its recent motion of the prediction: what
 * a match needs when no neighbour vouches for it (a glint next to the
 * clamp marker is inside the window, but not this close). */
static int near_prediction(const tracking_session *s, size_t j, const trk_blob *b,
                           const double *pred)
{
    double gap = (double)(s->n_fed - s->last_seen[j]);
    double speed = hypot(s->vel[2 * j], s->vel[2 * j + 1]);
    double r = s->radius[j] + 2 + speed * gap;
    return dist2(b->x, b->y, pred[3 * j], pred[3 * j + 1]) <= r * r;
}

/* Matches window blobs to predictions one to one, nearest first (relative
 * to each window's size), keeping only matches consistent with the chain.
 * Sets s->assigned[] and the coarse positions in now[] (NaN: none). */
static int assign_blobs(tracking_session *s, const double *pred, double *now, core_error *err)
{
    size_t n = s->cfg.n_markers;
    pair_cost *pairs = malloc((size_t)(s->n_blobs + 1) * n * sizeof(pair_cost));
    int *blob_used = calloc((size_t)s->n_blobs + 1, sizeof(int));
    if (!pairs || !blob_used) {
        free(pairs);
        free(blob_used);
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    }
    size_t np = 0;
    for (size_t j = 0; j < n; j++)
        for (int i = 0; i < s->n_blobs; i++) {
            const trk_blob *b = &s->blobs[i];
            double dx = b->x - pred[3 * j], dy = b->y - pred[3 * j + 1], h = pred[3 * j + 2];
            if (h <= 0 || fabs(dx) > h || fabs(dy) > h)
                continue;
            pairs[np++] = (pair_cost){(dx * dx + dy * dy) / (h * h), (int)j, i};
        }
    qsort(pairs, np, sizeof *pairs, cmp_pair);
    for (size_t j = 0; j < n; j++) {
        s->assigned[j] = -1;
        now[2 * j] = now[2 * j + 1] = NAN;
    }
    for (size_t p = 0; p < np; p++) {
        const pair_cost *pc = &pairs[p];
        if (s->assigned[pc->marker] >= 0 || blob_used[pc->blob])
            continue;
        const trk_blob *b = &s->blobs[pc->blob];
        if (!chain_consistent(s, (size_t)pc->marker, b->x, b->y, now))
            continue;
        if (!has_placed_neighbour(s, (size_t)pc->marker, now) &&
            !near_prediction(s, (size_t)pc->marker, b, pred))
            continue;
        s->assigned[pc->marker] = pc->blob;
        blob_used[pc->blob] = 1;
        now[2 * pc->marker] = b->x;
        now[2 * pc->marker + 1] = b->y;
    }
    free(pairs);
    free(blob_used);
    return 0;
}

/* New positions become the state; velocity from the last sighting. */
static void update_state(tracking_session *s, const double *now)
{
    size_t n = s->cfg.n_markers;
    for (size_t j = 0; j < n; j++) {
        if (isnan(now[2 * j]))
            continue;
        double gap = (double)(s->n_fed - s->last_seen[j]);
        s->vel[2 * j] = (now[2 * j] - s->pos[2 * j]) / gap;
        s->vel[2 * j + 1] = (now[2 * j + 1] - s->pos[2 * j + 1]) / gap;
        s->pos[2 * j] = now[2 * j];
        s->pos[2 * j + 1] = now[2 * j + 1];
        s->last_seen[j] = s->n_fed;
    }
    /* Most of the chain gone for long: search for it afresh. */
    size_t long_lost = 0;
    for (size_t j = 0; j < n; j++)
        long_lost += s->n_fed - s->last_seen[j] >= s->cfg.lost_frames_max;
    if (2 * long_lost > n)
        s->initialised = 0;
}

static int track_frame(tracking_session *s, const trk_image *im, size_t row, core_error *err)
{
    size_t n = s->cfg.n_markers;
    double *pred = malloc(3 * n * sizeof(double));
    double *now = malloc(2 * n * sizeof(double));
    trk_centroid *refined = malloc(n * sizeof(trk_centroid));
    int rc = -1;
    if (!pred || !now || !refined) {
        core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
        goto done;
    }
    if (detect_windows(s, im, pred, err) || assign_blobs(s, pred, now, err))
        goto done;
    /* Refine every match against the others' coarse positions, then keep. */
    for (size_t j = 0; j < n; j++)
        if (s->assigned[j] >= 0)
            refined[j] = refine_marker(s, im, j, now[2 * j], now[2 * j + 1], now);
    int missing = 0;
    for (size_t j = 0; j < n; j++) {
        if (s->assigned[j] < 0 || !refined[j].ok) {
            now[2 * j] = now[2 * j + 1] = NAN;
            missing++;
            continue;
        }
        now[2 * j] = refined[j].x;
        now[2 * j + 1] = refined[j].y;
        record(s, row, j, &refined[j]);
    }
    if (missing && missing < (int)n && reacquire(s, im, row, now, err))
        goto done;
    update_state(s, now);
    rc = 0;
done:
    free(pred);
    free(now);
    free(refined);
    return rc;
}

size_t tracking_complete_frames(const tracking_session *s)
{
    return s->complete_frames;
}

int tracking_feed(tracking_session *s, const uint8_t *gray, int width, int height,
                  size_t stride, long frame_index, core_error *err)
{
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
    trk_image im = {gray, width, height, stride};
    if (calibrate_step(s, &im, err))
        return -1;
    size_t row = core_marker_table_append(s->table, NAN);
    if (row == (size_t)-1)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    int rc = 0;
    if (s->scale_known) {
        if (!s->have_threshold) {
            if (trk_image_background(&im, &s->bg, &s->noise, &s->bright))
                return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
            s->have_threshold = 1;
        }
        /* The chain search is costly; once it has failed for a while,
         * it is retried on every 10th frame only. */
        int retry = s->init_failures < 50 || s->n_fed % 10 == 0;
        if (s->initialised)
            rc = track_frame(s, &im, row, err);
        else if (retry)
            rc = try_initialise(s, &im, row, err);
    }
    s->n_fed++;
    return rc;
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
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "the chain of %zu markers (markers_mm) was never found in frames "
                              "%ld-%ld (every 10th after the first 50): at most %d bright blob(s) per frame, none %zu forming a "
                              "chain with the expected spacing at %.4g px/mm (check markers_mm, "
                              "the calibration, the lighting)",
                              n, s->first_init_try, s->last_init_try, s->most_blobs, n,
                              s->px_per_mm);
    core_marker_table *t = s->table;
    /* Marker 0 is the clamp end: the end that moves least (or, in a video
     * without motion, the end nearer the image border). With uneven spacing
     * the chain search already fixed the direction. */
    if (spacing_symmetric(s) && trk_should_reverse(t, s->width, s->height))
        trk_reverse_markers(t);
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
    if (trk_beam_frame(t, s->markers_mm, (size_t)s->cfg.rest_frames, &cal, err))
        return -1;
    s->complete_frames = 0;
    for (size_t f = 0; f < t->n_frames; f++) {
        int complete = 1;
        for (size_t j = 0; j < n && complete; j++)
            complete = !isnan(t->x_px[f * n + j]);
        s->complete_frames += complete;
    }
    *cal_out = cal;
    *markers_out = t;
    s->table = core_marker_table_create(n); /* the session keeps an empty one */
    return 0;
}
