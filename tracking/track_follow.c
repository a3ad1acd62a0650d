/* track_follow.c — frame-to-frame identity: windows around predictions,
 * one-to-one matching consistent with the chain, gaps and re-acquisition. */
#include "track_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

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
        int got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, s->threshold, trk_min_area(s),
                                   trk_max_area(s), dst, room, &s->work);
        if (got == 0 && s->cfg.threshold_dn <= 0) {
            /* Nothing at the chain's threshold: a marker dimmed by motion
             * blur may still stand out at half of it. */
            int low = (int)(s->bg + 0.5 * (s->threshold - s->bg));
            got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, low, trk_min_area(s), trk_max_area(s), dst,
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
        double r = sqrt(trk_dist2(x, y, now[2 * (j - 1)], now[2 * (j - 1) + 1])) / s->seg_px[j - 1];
        if (r < 0.4 || r > 1.3)
            return 0;
    }
    if (j + 1 < n && !isnan(now[2 * (j + 1)])) {
        double r = sqrt(trk_dist2(x, y, now[2 * (j + 1)], now[2 * (j + 1) + 1])) / s->seg_px[j];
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
            turn = trk_turn_angle(now[2 * b] - now[2 * c], now[2 * b + 1] - now[2 * c + 1], dx, dy);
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
    if (trk_detect_full(s, im, err))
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
                    taken = !isnan(now[2 * q]) && trk_dist2(b->x, b->y, now[2 * q], now[2 * q + 1]) <
                                                      s->radius[q] * s->radius[q];
                if (taken || !chain_consistent(s, j, b->x, b->y, now))
                    continue;
                double d = trk_dist2(b->x, b->y, ex, ey);
                if (d < best_d) {
                    best_d = d;
                    best = i;
                }
            }
            if (best < 0)
                continue;
            trk_centroid c = trk_refine_marker(s, im, j, s->blobs[best].x, s->blobs[best].y, now);
            if (!c.ok)
                continue;
            now[2 * j] = c.x;
            now[2 * j + 1] = c.y;
            trk_record(s, row, j, &c);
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
    return trk_dist2(b->x, b->y, pred[3 * j], pred[3 * j + 1]) <= r * r;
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

int trk_track_frame(tracking_session *s, const trk_image *im, size_t row, core_error *err)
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
            refined[j] = trk_refine_marker(s, im, j, now[2 * j], now[2 * j + 1], now);
    int missing = 0;
    for (size_t j = 0; j < n; j++) {
        if (s->assigned[j] < 0 || !refined[j].ok) {
            now[2 * j] = now[2 * j + 1] = NAN;
            missing++;
            continue;
        }
        now[2 * j] = refined[j].x;
        now[2 * j + 1] = refined[j].y;
        trk_record(s, row, j, &refined[j]);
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
