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

int trk_split_region(tracking_session *s, const trk_image *im, const trk_blob *b,
                     trk_blob parts[8])
{
    int k = 0;
    trk_blob core = {0};
    for (double f = 0.15; f < 0.95 && k < 2; f += 0.15) {
        int high = (int)(s->threshold + f * (b->peak - s->threshold));
        k = trk_detect_blobs(im, b->x0, b->y0, b->x1, b->y1, high, trk_min_area(s),
                             trk_max_area(s), 0, parts, 8, &s->work);
        if (k == 1 && parts[0].area < 0.5 * b->area)
            core = parts[0];
    }
    if (k >= 2 || k < 0 || core.area <= 0)
        return k;
    /* A saturated glint stays joined to a dimmer marker until the marker
     * is gone too: the region is its brightest core and the rest (coarse;
     * the centroid then leaves the core's pixels out). */
    double rest = b->area - core.area;
    parts[0] = core;
    parts[1] = *b;
    parts[1].x = (b->area * b->x - core.area * core.x) / rest;
    parts[1].y = (b->area * b->y - core.area * core.y) / rest;
    parts[1].area = rest;
    /* its box: a disc of its area (the region's box holds the core too) */
    double h = sqrt(rest / M_PI) + 1;
    parts[1].x0 = (int)floor(parts[1].x - h), parts[1].x1 = (int)ceil(parts[1].x + h);
    parts[1].y0 = (int)floor(parts[1].y - h), parts[1].y1 = (int)ceil(parts[1].y + h);
    return 2;
}

/* A region much larger than marker j is the marker merged with something
 * bright beside it (a glint, a lit edge): it is cut apart (trk_split_region,
 * which needs the region's peak: its window's labelling makes it for such
 * regions) and its parts replace it. Returns the new count of `dst` (at
 * most `room`). */
static int split_merged(tracking_session *s, const trk_image *im, size_t j, trk_blob *dst,
                        int got, int room)
{
    int n = got;
    for (int i = 0; i < got; i++) {
        const trk_blob b = dst[i];
        if (b.area < trk_merged_area(s, j))
            continue;
        trk_blob parts[8];
        int k = trk_split_region(s, im, &b, parts);
        if (k < 2)
            continue;
        dst[i] = parts[0];
        for (int q = 1; q < k && n < room; q++)
            dst[n++] = parts[q];
    }
    return n;
}

/* Windows around the predictions; blobs seen by several windows kept once. */
static int detect_windows(tracking_session *s, const trk_image *im, double *pred, core_error *err)
{
    size_t n = s->cfg.n_markers;
    s->n_blobs = 0;
    s->n_cut = 0;
    for (size_t j = 0; j < n; j++) {
        double px, py, h;
        predict(s, j, &px, &py, &h);
        pred[3 * j] = px;
        pred[3 * j + 1] = py;
        pred[3 * j + 2] = h;
        int room = MAX_BLOBS - s->n_blobs;
        if (room <= 0)
            break;
        /* A marker not yet seen (hidden when the chain was found) has no
         * prediction: it joins through the chain's re-acquisition. */
        if (!(h > 0) || !isfinite(px) || !isfinite(py))
            continue;
        trk_blob *dst = s->blobs + s->n_blobs;
        int wx0 = (int)floor(px - h), wy0 = (int)floor(py - h);
        int wx1 = (int)ceil(px + h), wy1 = (int)ceil(py + h);
        /* A followed marker needs no shape; a merged region its peak. */
        int got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, s->threshold, trk_min_area(s),
                                   trk_max_area(s), trk_merged_area(s, j), dst, room, &s->work);
        if (got == 0 && s->cfg.threshold_dn <= 0) {
            /* Nothing at the chain's threshold: a marker dimmed by motion
             * blur may still stand out at half of it. */
            int low = (int)(s->bg + 0.5 * (s->threshold - s->bg));
            got = trk_detect_blobs(im, wx0, wy0, wx1, wy1, low, trk_min_area(s), trk_max_area(s),
                                   trk_merged_area(s, j), dst, room, &s->work);
        }
        if (got < 0)
            return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
        got = split_merged(s, im, j, dst, got, room);
        int kept = 0;
        for (int i = 0; i < got; i++) {
            trk_blob b = dst[i];
            /* A region cut by the window's edge is a neighbour seen whole in
             * its own window; the same region seen by two windows is kept once. */
            if ((b.x0 <= wx0 && wx0 > 0) || (b.y0 <= wy0 && wy0 > 0) ||
                (b.x1 >= wx1 && wx1 < im->width - 1) || (b.y1 >= wy1 && wy1 < im->height - 1)) {
                /* ... but still a bright thing no centroid may lean on. */
                if (s->n_cut < MAX_BLOBS) {
                    s->cut_xy[2 * s->n_cut] = b.x;
                    s->cut_xy[2 * s->n_cut + 1] = b.y;
                    s->n_cut++;
                }
                continue;
            }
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
    /* A region cut by one window and seen whole in another is that whole
     * region, not a bright thing of its own. */
    int m = 0;
    for (int i = 0; i < s->n_cut; i++) {
        double x = s->cut_xy[2 * i], y = s->cut_xy[2 * i + 1];
        int whole = 0;
        for (int k = 0; k < s->n_blobs && !whole; k++) {
            const trk_blob *b = &s->blobs[k];
            whole = x >= b->x0 - 1 && x <= b->x1 + 1 && y >= b->y0 - 1 && y <= b->y1 + 1;
        }
        if (!whole) {
            s->cut_xy[2 * m] = x;
            s->cut_xy[2 * m + 1] = y;
            m++;
        }
    }
    s->n_cut = m;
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

/* Moves every marker's number one place (up = +1: k -> k + 1, the last
 * number wraps to the first) in the state, in `now` and in the table rows
 * since the chain's initialisation: the end marker hidden at initialisation
 * turned up beyond the other end. */
static void shift_numbers(tracking_session *s, size_t row, int up, double *now)
{
    size_t n = s->cfg.n_markers;
    core_marker_table *t = s->table;
    double *rows[3] = {t->x_px, t->y_px, t->quality};
    for (size_t r = (size_t)s->init_row; r <= row; r++)
        for (int a = 0; a < 3; a++) {
            double *v = rows[a] + r * n;
            if (up)
                memmove(v + 1, v, (n - 1) * sizeof *v), v[0] = NAN;
            else
                memmove(v, v + 1, (n - 1) * sizeof *v), v[n - 1] = NAN;
        }
    for (size_t r = (size_t)s->init_row; r <= row; r++) {
        unsigned char *v = s->crowded + r * n;
        if (up)
            memmove(v + 1, v, n - 1), v[0] = 0;
        else
            memmove(v, v + 1, n - 1), v[n - 1] = 0;
    }
    double *pairs[3] = {s->pos, s->vel, now};
    for (int a = 0; a < 3; a++) {
        double *v = pairs[a], x = up ? v[2 * (n - 1)] : v[0], y = up ? v[2 * n - 1] : v[1];
        if (up)
            memmove(v + 2, v, 2 * (n - 1) * sizeof *v), v[0] = x, v[1] = y;
        else
            memmove(v, v + 2, 2 * (n - 1) * sizeof *v), v[2 * n - 2] = x, v[2 * n - 1] = y;
    }
    long ls = up ? s->last_seen[n - 1] : s->last_seen[0];
    double rad = up ? s->radius[n - 1] : s->radius[0];
    double seg = up ? s->seg_px[n - 2] : s->seg_px[0];
    if (up) {
        memmove(s->last_seen + 1, s->last_seen, (n - 1) * sizeof *s->last_seen);
        memmove(s->radius + 1, s->radius, (n - 1) * sizeof *s->radius);
        memmove(s->seg_px + 1, s->seg_px, (n - 2) * sizeof *s->seg_px);
        s->last_seen[0] = ls, s->radius[0] = rad, s->seg_px[0] = seg;
    } else {
        memmove(s->last_seen, s->last_seen + 1, (n - 1) * sizeof *s->last_seen);
        memmove(s->radius, s->radius + 1, (n - 1) * sizeof *s->radius);
        memmove(s->seg_px, s->seg_px + 1, (n - 2) * sizeof *s->seg_px);
        s->last_seen[n - 1] = ls, s->radius[n - 1] = rad, s->seg_px[n - 2] = seg;
    }
}

/* The free blob nearest to (ex, ey) within `tol` px (-1: none); a blob on a
 * marker placed this frame is taken. */
static int nearest_free_blob(const tracking_session *s, double ex, double ey, double tol,
                             const double *now)
{
    size_t n = s->cfg.n_markers;
    int best = -1;
    double best_d = tol * tol;
    for (int i = 0; i < s->n_blobs; i++) {
        const trk_blob *b = &s->blobs[i];
        int taken = 0;
        for (size_t q = 0; q < n && !taken; q++)
            taken = !isnan(now[2 * q]) &&
                    trk_dist2(b->x, b->y, now[2 * q], now[2 * q + 1]) < s->radius[q] * s->radius[q];
        double d = trk_dist2(b->x, b->y, ex, ey);
        if (!taken && d < best_d) {
            best_d = d;
            best = i;
        }
    }
    return best;
}

/* 1 when marker j is one of the markers hidden at the pending end. */
static int is_pending(const tracking_session *s, size_t j)
{
    size_t n = s->cfg.n_markers;
    return s->pending_end == 0 ? j < s->pending_count
                               : s->pending_end > 0 && j + s->pending_count >= n;
}

/* The markers hidden at one end (s->pending_end) looked for beyond the
 * other end: one found there is that end's neighbour, and every number
 * moves by one (once per marker that turns up there). */
static void opposite_end(tracking_session *s, const trk_image *im, size_t row, double *now)
{
    size_t n = s->cfg.n_markers, m = (size_t)s->pending_end;
    size_t e = m == 0 ? n - 1 : 0, e2 = m == 0 ? n - 2 : 1, e3 = m == 0 ? n - 3 : 2;
    size_t inner = m == 0 ? s->pending_count - 1 : n - s->pending_count; /* next to the chain */
    if (isnan(now[2 * inner]) == 0 || isnan(now[2 * e]) || isnan(now[2 * e2]))
        return;
    double dx = now[2 * e] - now[2 * e2], dy = now[2 * e + 1] - now[2 * e2 + 1];
    double L = hypot(dx, dy), turn = 0;
    if (!(L > 0))
        return;
    if (n > 3 && !isnan(now[2 * e3]))
        turn = trk_turn_angle(now[2 * e2] - now[2 * e3], now[2 * e2 + 1] - now[2 * e3 + 1], dx, dy);
    double seg = s->seg_px[m == 0 ? 0 : n - 2], ct = cos(turn), st = sin(turn);
    double ex = now[2 * e] + seg * (ct * dx - st * dy) / L;
    double ey = now[2 * e + 1] + seg * (st * dx + ct * dy) / L;
    int best = nearest_free_blob(s, ex, ey, 0.35 * seg, now);
    if (best < 0)
        return;
    shift_numbers(s, row, m != 0, now);
    if (--s->pending_count == 0)
        s->pending_end = -1;
    size_t j = m == 0 ? n - 1 : 0;
    trk_centroid c = trk_refine_marker(s, im, j, s->blobs[best].x, s->blobs[best].y, now);
    if (!c.ok)
        return;
    now[2 * j] = c.x;
    now[2 * j + 1] = c.y;
    trk_record(s, row, j, &c);
}

/* A marker that was still (the clamp's), matched in its window or
 * re-acquired over the full frame, stays within its radius (plus a pixel a
 * frame unseen) of where it was, plus what its placed neighbours moved this
 * frame: it cannot jump onto a glint lit beside it while the beam next to
 * it stays (the curl's clamp glint is 9.7 px off, 1.7 radii); it is rather
 * not reported in that frame. A moving marker, or one unseen for more than
 * a few frames, is not held. */
static int plausible_step(const tracking_session *s, size_t j, const trk_centroid *c,
                          const double *now)
{
    size_t n = s->cfg.n_markers;
    double gap = (double)(s->n_fed - s->last_seen[j]);
    if (s->last_seen[j] < 0 || gap > MAX_WINDOW_GAP ||
        hypot(s->vel[2 * j], s->vel[2 * j + 1]) > 1.0)
        return 1;
    double gate = s->radius[j] + gap;
    for (long k = (long)j - 1; k <= (long)j + 1; k += 2) {
        if (k < 0 || k >= (long)n || isnan(now[2 * k]) || s->last_seen[k] < 0)
            continue;
        gate += sqrt(trk_dist2(now[2 * k], now[2 * k + 1], s->pos[2 * k], s->pos[2 * k + 1]));
    }
    return trk_dist2(c->x, c->y, s->pos[2 * j], s->pos[2 * j + 1]) <= gate * gate;
}

/* The full frame's region `i` cut apart when it is marker j merged with
 * something bright beside it: its parts replace it (the others then stay
 * out of the marker's centroid). 1 when it was. */
static int unmerge_blob(tracking_session *s, const trk_image *im, size_t j, int i)
{
    trk_blob parts[8];
    if (s->blobs[i].area < trk_merged_area(s, j))
        return 0;
    int k = trk_split_region(s, im, &s->blobs[i], parts);
    if (k < 2)
        return 0;
    s->blobs[i] = parts[0];
    for (int q = 1; q < k && s->n_blobs < MAX_BLOBS; q++)
        s->blobs[s->n_blobs++] = parts[q];
    return 1;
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
            int best = nearest_free_blob(s, ex, ey, tol, now);
            if (best >= 0 && unmerge_blob(s, im, j, best))
                best = nearest_free_blob(s, ex, ey, tol, now);
            if (best < 0 || !chain_consistent(s, j, s->blobs[best].x, s->blobs[best].y, now))
                continue;
            trk_centroid c = trk_refine_marker(s, im, j, s->blobs[best].x, s->blobs[best].y, now);
            if (!c.ok || !plausible_step(s, j, &c, now))
                continue;
            now[2 * j] = c.x;
            now[2 * j + 1] = c.y;
            trk_record(s, row, j, &c);
            if (is_pending(s, j)) /* it came back beside the chain: the numbers hold */
                s->pending_end = -1;
            progress = 1;
        }
    }
    if (s->pending_end >= 0)
        opposite_end(s, im, row, now);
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
        int first_sight = s->last_seen[j] < 0; /* hidden since the initialisation */
        s->vel[2 * j] = first_sight ? 0 : (now[2 * j] - s->pos[2 * j]) / gap;
        s->vel[2 * j + 1] = first_sight ? 0 : (now[2 * j + 1] - s->pos[2 * j + 1]) / gap;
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
        if (s->assigned[j] < 0 || !refined[j].ok || !plausible_step(s, j, &refined[j], now)) {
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
