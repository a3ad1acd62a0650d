/* track_chain.c — initialisation: the chain of n_markers blobs with the
 * markers_mm spacing at the calibrated scale. */
#include "track_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* Initialisation: the chain of markers                                     */
/* ------------------------------------------------------------------------ */

/* Signed turning angle from direction (ax, ay) to (bx, by). */
double trk_turn_angle(double ax, double ay, double bx, double by)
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
            double turn = trk_turn_angle(dx, dy, ex, ey);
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

int trk_spacing_symmetric(const tracking_session *s)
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
    int n_orient = trk_spacing_symmetric(s) ? 1 : 2;
    double best = INFINITY;
    for (int o = 0; o < n_orient; o++) {
        const double *g = gaps + o * n;
        for (int ia = 0; ia < n_cand; ia++)
            for (int ib = 0; ib < n_cand; ib++) {
                if (ia == ib)
                    continue;
                const trk_blob *a = &s->blobs[cand[ia]], *b = &s->blobs[cand[ib]];
                double ratio = sqrt(trk_dist2(a->x, a->y, b->x, b->y)) / g[0];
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
        trk_set_threshold(s, LEVELS[k]);
        if (trk_detect_full(s, im, err))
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
        trk_set_threshold(s, LEVELS[best_level]);
        if (trk_detect_full(s, im, err))
            return -1;
        find_chain(s, chain);
    }
    return 1;
}

int trk_try_initialise(tracking_session *s, const trk_image *im, size_t row, core_error *err)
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
        int first_is_anchor = trk_dist2(first->x, first->y, ax, ay) <= trk_dist2(last->x, last->y, ax, ay);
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
        s->radius[j] = trk_blob_window_radius(s, b);
        trk_centroid c = trk_refine_marker(s, im, j, b->x, b->y, coarse);
        if (!c.ok) {
            c.x = b->x;
            c.y = b->y;
            c.sigma_px = NAN;
        }
        trk_record(s, row, j, &c);
        s->pos[2 * j] = c.x;
        s->pos[2 * j + 1] = c.y;
        s->vel[2 * j] = s->vel[2 * j + 1] = 0;
        s->last_seen[j] = s->n_fed;
    }
    for (size_t j = 0; j + 1 < n; j++)
        s->seg_px[j] = sqrt(trk_dist2(s->pos[2 * j], s->pos[2 * j + 1], s->pos[2 * j + 2],
                                  s->pos[2 * j + 3]));
    s->initialised = 1;
    return 0;
}
