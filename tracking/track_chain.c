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

/* How far distance d is from gap_px, as a ratio >= 1 (NaN for NaN). */
static double miss_ratio(double d, double gap_px)
{
    return fmax(d / gap_px, gap_px / d);
}

/* Keeps the longest partial chain for the error when no chain is complete:
 * `len` markers found, the spacing `seg` (0-based, in the search's
 * orientation `o`) failed, `nearest_px` the candidate distance nearest to
 * the expected `gap_px` (NaN: no candidate left). */
static void note_partial(tracking_session *s, size_t n, int o, size_t len, size_t seg,
                         double gap_px, double nearest_px)
{
    double miss = miss_ratio(nearest_px, gap_px),
           old_miss = miss_ratio(s->fail_nearest_px, s->fail_expected_px);
    if (len < s->partial_len || (len == s->partial_len && !(miss < old_miss)))
        return;
    s->partial_len = len;
    s->fail_j = o == 0 ? seg : n - 2 - seg;
    s->fail_expected_px = gap_px;
    s->fail_nearest_px = nearest_px;
}

/* Of distances a (NaN: none yet) and d, the one nearer (as a ratio) to gap_px. */
static double nearer(double a, double d, double gap_px)
{
    return isnan(a) || miss_ratio(d, gap_px) < miss_ratio(a, gap_px) ? d : a;
}

/* Greedy extension of the chain starting with blobs a, b; `gap_px` are
 * the expected chord lengths. Returns the cost, or INFINITY; with `o` >= 0
 * (the whole chain searched in orientation o) a failure is noted. */
static double extend_chain(tracking_session *s, size_t n, const int *cand, int n_cand,
                           const double *gap_px, int *chain, int o)
{
    double cost = 0, prev_turn = NAN;
    for (size_t k = 1; k + 1 < n; k++) {
        const trk_blob *a = &s->blobs[chain[k - 1]], *b = &s->blobs[chain[k]];
        double dx = b->x - a->x, dy = b->y - a->y;
        int best = -1;
        double best_cost = INFINITY, best_turn = 0, nearest = NAN;
        for (int i = 0; i < n_cand; i++) {
            int ci = cand[i];
            int used = 0;
            for (size_t q = 0; q <= k && !used; q++)
                used = chain[q] == ci;
            if (used)
                continue;
            const trk_blob *c = &s->blobs[ci];
            double ex = c->x - b->x, ey = c->y - b->y;
            double d = sqrt(ex * ex + ey * ey), ratio = d / gap_px[k];
            nearest = nearer(nearest, d, gap_px[k]);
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
        if (best < 0) {
            if (o >= 0)
                note_partial(s, n, o, k + 1, k, gap_px[k], nearest);
            return INFINITY;
        }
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

static int symmetric(const double *m, size_t n)
{
    for (size_t k = 0; k + 1 < n; k++) {
        double a = m[k + 1] - m[k], b = m[n - 1 - k] - m[n - 2 - k];
        if (fabs(a - b) > 0.05 * fmax(a, b))
            return 0;
    }
    return 1;
}

int trk_spacing_symmetric(const tracking_session *s)
{
    return symmetric(s->markers_mm, s->cfg.n_markers);
}

/* Finds the best chain of n blobs among s->blobs with the spacing of `mm`
 * (n positions); chain[] gets the blob indices from the clamp end (under
 * the spacing hypothesis). Returns its cost, INFINITY when there is none. */
static double find_chain(tracking_session *s, size_t n, const double *mm, int *chain)
{
    int cand[MAX_CHAIN_CANDIDATES];
    int n_cand = 0;
    for (int i = 0; i < s->n_blobs && n_cand < MAX_CHAIN_CANDIDATES; i++)
        cand[n_cand++] = i;
    int whole = n == s->cfg.n_markers; /* failures of the whole chain are noted */
    if ((size_t)n_cand < n && !whole)
        return INFINITY;
    int *work = malloc(n * sizeof(int));
    double *gaps = malloc(2 * n * sizeof(double));
    if (!work || !gaps) {
        free(work);
        free(gaps);
        return INFINITY;
    }
    for (size_t k = 0; k + 1 < n; k++) {
        gaps[k] = (mm[k + 1] - mm[k]) * s->px_per_mm;
        gaps[n + k] = (mm[n - 1 - k] - mm[n - 2 - k]) * s->px_per_mm;
    }
    int n_orient = symmetric(mm, n) ? 1 : 2;
    double best = INFINITY;
    for (int o = 0; o < n_orient; o++) {
        const double *g = gaps + o * n;
        double nearest = NAN; /* of all pairs, to the first spacing */
        for (int ia = 0; ia < n_cand; ia++)
            for (int ib = 0; ib < n_cand; ib++) {
                if (ia == ib)
                    continue;
                const trk_blob *a = &s->blobs[cand[ia]], *b = &s->blobs[cand[ib]];
                double d = sqrt(trk_dist2(a->x, a->y, b->x, b->y)), ratio = d / g[0];
                nearest = nearer(nearest, d, g[0]);
                if (ratio < 0.7 || ratio > 1.15)
                    continue;
                work[0] = cand[ia];
                work[1] = cand[ib];
                double c = extend_chain(s, n, cand, n_cand, g, work, whole ? o : -1) +
                           (ratio - 1) * (ratio - 1);
                if (c < best) {
                    best = c;
                    for (size_t k = 0; k < n; k++)
                        chain[k] = o == 0 ? work[k] : work[n - 1 - k];
                }
            }
        if (whole)
            note_partial(s, n, o, n_cand > 0, 0, g[0], nearest);
    }
    free(work);
    free(gaps);
    return best;
}


/* A hypothesis of which markers are hidden: `n_hidden` (0..TRK_MAX_HIDDEN)
 * marker numbers, increasing. */
typedef struct hidden_set {
    size_t n_hidden;
    size_t j[TRK_MAX_HIDDEN];
} hidden_set;

static int is_hidden(const hidden_set *h, size_t j)
{
    for (size_t q = 0; q < h->n_hidden; q++)
        if (h->j[q] == j)
            return 1;
    return 0;
}

/* markers_mm without the hidden markers. */
static size_t hypothesis_mm(const tracking_session *s, const hidden_set *h, double *mm)
{
    size_t n = s->cfg.n_markers, k = 0;
    for (size_t j = 0; j < n; j++)
        if (!is_hidden(h, j))
            mm[k++] = s->markers_mm[j];
    return k;
}

/* The hypotheses with exactly `k` hidden markers, in order; with symmetric
 * spacing a set and its mirror (j -> n-1-j) are one hypothesis, the one
 * listed first kept. Returns the count written to `out` (room `cap`). */
static size_t hidden_sets(size_t n, size_t k, int symmetric_spacing, hidden_set *out, size_t cap)
{
    size_t m = 0;
    if (k == 0) {
        out[0].n_hidden = 0;
        return 1;
    }
    for (size_t a = 0; a < n; a++)
        for (size_t b = k == 2 ? a + 1 : a; b < n; b++) {
            hidden_set h = {k, {a, b}};
            if (symmetric_spacing) { /* the mirror (n-1-b, n-1-a) comes first? */
                size_t ma = n - 1 - b, mb = n - 1 - a;
                if (k == 1 ? n - 1 - a < a : (ma < a || (ma == a && mb < b)))
                    continue;
            }
            if (m < cap)
                out[m++] = h;
            if (k == 1)
                break; /* b = a only */
        }
    return m;
}

/* Cost added per hidden marker: a chain with fewer hidden markers of
 * about the same quality wins. */
#define MISSING_COST 0.05
/* With markers hidden, a wrong markers_mm, or a glint standing in for a
 * hidden marker, finds a chain too easily within the chain search's
 * -30 %/+15 % (which allows for a curl's shorter chords): every chord must
 * then match markers_mm within this, with two hidden always, with one when
 * the chain is first found (the beam at rest). */
#define HIDDEN_CHORD_TOL 0.1

static int strict_chords(const tracking_session *s, size_t n_hidden)
{
    return n_hidden >= 2 || (n_hidden == 1 && s->chain_frame < 0);
}

/* Largest |chord / markers_mm spacing - 1| of `chain` (n blobs, spacing mm). */
static double chord_misfit(const tracking_session *s, const int *chain, size_t n, const double *mm)
{
    double worst = 0;
    for (size_t k = 0; k + 1 < n; k++) {
        const trk_blob *a = &s->blobs[chain[k]], *b = &s->blobs[chain[k + 1]];
        double gap = (mm[k + 1] - mm[k]) * s->px_per_mm;
        worst = fmax(worst, fabs(sqrt(trk_dist2(a->x, a->y, b->x, b->y)) / gap - 1));
    }
    return worst;
}

/* Searches the frame for the chain at a few thresholds between the
 * background and the brightest things: a low one misses nothing but lets a
 * marker merge with a lit clamp edge or the strip; a high one separates
 * them. Chains with `n_hidden` markers missing (hidden by a probe, out of
 * view; 0 = the whole chain) compete; `*hidden` gets which. The level giving
 * the best chain is kept (and its blobs). */
static int find_chain_any_level(tracking_session *s, const trk_image *im, size_t n_hidden,
                                int *chain, hidden_set *hidden, core_error *err)
{
    static const double LEVELS[] = {0.5, 0.65, 0.35, 0.8, 0.25};
    int n_levels = s->cfg.threshold_dn > 0 ? 1 : (int)(sizeof LEVELS / sizeof LEVELS[0]);
    size_t n = s->cfg.n_markers;
    size_t cap = n * n + 1, n_sets = 0;
    double *mm = malloc(n * sizeof *mm);
    int *work = malloc(n * sizeof *work);
    hidden_set *sets = malloc(cap * sizeof *sets);
    if (!mm || !work || !sets) {
        free(mm);
        free(work);
        free(sets);
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    }
    n_sets = hidden_sets(n, n_hidden, trk_spacing_symmetric(s), sets, cap);
    double best = INFINITY;
    int best_level = -1;
    size_t best_h = 0;
    for (int k = 0; k < n_levels; k++) {
        trk_set_threshold(s, LEVELS[k]);
        if (trk_detect_full(s, im, err)) {
            free(mm);
            free(work);
            free(sets);
            return -1;
        }
        if (s->n_blobs > s->most_blobs)
            s->most_blobs = s->n_blobs;
        for (size_t q = 0; q < n_sets; q++) {
            size_t nh = hypothesis_mm(s, &sets[q], mm);
            double c = find_chain(s, nh, mm, work) + MISSING_COST * (double)n_hidden;
            if (strict_chords(s, n_hidden) && isfinite(c) &&
                chord_misfit(s, work, nh, mm) > HIDDEN_CHORD_TOL)
                continue;
            if (c < best) {
                best = c;
                best_level = k;
                best_h = q;
                memcpy(chain, work, nh * sizeof *chain);
            }
        }
    }
    if (best_level >= 0 && best_level != n_levels - 1) { /* detect again at the chosen level */
        trk_set_threshold(s, LEVELS[best_level]);
        if (trk_detect_full(s, im, err)) {
            free(mm);
            free(work);
            free(sets);
            return -1;
        }
        find_chain(s, hypothesis_mm(s, &sets[best_h], mm), mm, chain);
    }
    *hidden = sets[best_h];
    free(mm);
    free(work);
    free(sets);
    return best_level >= 0;
}

/* When re-initialising, keep each marker's identity: the chain end nearer
 * to the last position of the stiller end marker (the clamp, which does not
 * move while the rest of the beam may have) takes that marker's number. */
static void keep_identity(const tracking_session *s, int *blob_of)
{
    size_t n = s->cfg.n_markers;
    if (s->last_seen[0] < 0 || s->last_seen[n - 1] < 0 || blob_of[0] < 0 || blob_of[n - 1] < 0)
        return;
    double v0 = hypot(s->vel[0], s->vel[1]);
    double v1 = hypot(s->vel[2 * (n - 1)], s->vel[2 * (n - 1) + 1]);
    size_t anchor = v0 <= v1 ? 0 : n - 1;
    const trk_blob *first = &s->blobs[blob_of[0]], *last = &s->blobs[blob_of[n - 1]];
    double ax = s->pos[2 * anchor], ay = s->pos[2 * anchor + 1];
    int first_is_anchor =
        trk_dist2(first->x, first->y, ax, ay) <= trk_dist2(last->x, last->y, ax, ay);
    if (first_is_anchor != (anchor == 0))
        for (size_t j = 0; j < n / 2; j++) {
            int t = blob_of[j];
            blob_of[j] = blob_of[n - 1 - j];
            blob_of[n - 1 - j] = t;
        }
}

/* Chord lengths at initialisation; a segment touching a hidden marker
 * gets its markers_mm length at the scale the found chords show. */
static void set_segments(tracking_session *s, const hidden_set *hidden)
{
    size_t n = s->cfg.n_markers;
    double ratio = 0;
    size_t k = 0;
    for (size_t j = 0; j + 1 < n; j++) {
        if (is_hidden(hidden, j) || is_hidden(hidden, j + 1))
            continue;
        s->seg_px[j] = sqrt(trk_dist2(s->pos[2 * j], s->pos[2 * j + 1], s->pos[2 * j + 2],
                                      s->pos[2 * j + 3]));
        ratio += s->seg_px[j] / (s->markers_mm[j + 1] - s->markers_mm[j]);
        k++;
    }
    ratio = k ? ratio / (double)k : s->px_per_mm;
    for (size_t j = 0; j + 1 < n; j++)
        if (is_hidden(hidden, j) || is_hidden(hidden, j + 1))
            s->seg_px[j] = ratio * (s->markers_mm[j + 1] - s->markers_mm[j]);
}

/* Marker-like candidates continuing the chain beyond its end marker e
 * (blob index, its neighbour nb): one chord further each, turned as the last
 * chord turned, within 35 % of a chord, of a marker's area (0.4..2.5 x the
 * chain's mean). More markers in view than markers_mm declares show here. */
static size_t count_beyond(const tracking_session *s, const int *blob_of, int e, int nb,
                           double mean_area)
{
    size_t n = s->cfg.n_markers, count = 0;
    double px = s->blobs[nb].x, py = s->blobs[nb].y, x = s->blobs[e].x, y = s->blobs[e].y;
    for (int step = 0; step < 256; step++) {
        double dx = x - px, dy = y - py, L = hypot(dx, dy);
        double ex = x + dx, ey = y + dy;
        int best = -1;
        double best_d = 0.35 * L;
        for (int i = 0; i < s->n_blobs; i++) {
            const trk_blob *b = &s->blobs[i];
            int in_chain = 0;
            for (size_t j = 0; j < n && !in_chain; j++)
                in_chain = blob_of[j] == i;
            double d = hypot(b->x - ex, b->y - ey);
            if (in_chain || d >= best_d || b->area < 0.4 * mean_area || b->area > 2.5 * mean_area)
                continue;
            best = i;
            best_d = d;
        }
        if (best < 0)
            return count;
        count++;
        px = x, py = y;
        x = s->blobs[best].x, y = s->blobs[best].y;
    }
    return count;
}

/* The chain's markers in view plus the candidates continuing it beyond
 * either end (tracking_calibration.chain_candidates). */
static size_t chain_candidates(const tracking_session *s, const int *blob_of)
{
    size_t n = s->cfg.n_markers, in_view = 0;
    double mean_area = 0;
    for (size_t j = 0; j < n; j++)
        if (blob_of[j] >= 0) {
            mean_area += s->blobs[blob_of[j]].area;
            in_view++;
        }
    mean_area /= (double)in_view;
    size_t count = in_view;
    if (blob_of[0] >= 0 && blob_of[1] >= 0)
        count += count_beyond(s, blob_of, blob_of[0], blob_of[1], mean_area);
    if (blob_of[n - 1] >= 0 && blob_of[n - 2] >= 0)
        count += count_beyond(s, blob_of, blob_of[n - 1], blob_of[n - 2], mean_area);
    return count;
}

/* A hidden marker comes back through the chain (reacquire). With
 * symmetric spacing nothing tells which end the markers hidden at one end
 * are at: they may turn up beyond the other end (track_follow.c relabels
 * then, one place per marker that turns up). */
static void set_pending_end(tracking_session *s, const hidden_set *h)
{
    size_t n = s->cfg.n_markers, at0 = 0, at1 = 0;
    s->pending_end = -1;
    s->pending_count = 0;
    while (at0 < n && is_hidden(h, at0))
        at0++;
    while (at1 < n && is_hidden(h, n - 1 - at1))
        at1++;
    if (!trk_spacing_symmetric(s) || (at0 > 0) == (at1 > 0))
        return; /* no end hidden, or both: no shift to fear */
    s->pending_end = at0 ? 0 : (long)n - 1;
    s->pending_count = at0 ? at0 : at1;
}

static int cmp_double(const void *a, const void *b)
{
    double p = *(const double *)a, q = *(const double *)b;
    return (p > q) - (p < q);
}

/* The median window radius of the chain's found markers, px. */
static double typical_radius(const tracking_session *s, const int *blob_of)
{
    double r[MAX_CHAIN_CANDIDATES];
    size_t m = 0;
    for (size_t j = 0; j < s->cfg.n_markers && m < MAX_CHAIN_CANDIDATES; j++)
        if (blob_of[j] >= 0)
            r[m++] = trk_blob_window_radius(s, &s->blobs[blob_of[j]]);
    qsort(r, m, sizeof *r, cmp_double);
    return m % 2 ? r[m / 2] : 0.5 * (r[m / 2 - 1] + r[m / 2]);
}

/* Where the straight line through the two found markers on one side of
 * marker j puts it, at the spacing of markers_mm (the beam at rest is near
 * straight over two segments). 0 when neither side has two. */
static int chain_extrapolate(const tracking_session *s, size_t j, const double *coarse,
                             double *ex, double *ey)
{
    long n = (long)s->cfg.n_markers;
    const double *mm = s->markers_mm;
    for (long side = -1; side <= 1; side += 2) {
        long a = (long)j + side, b = (long)j + 2 * side;
        if (a < 0 || b < 0 || a >= n || b >= n || isnan(coarse[2 * a]) || isnan(coarse[2 * b]))
            continue;
        double f = (mm[j] - mm[a]) / (mm[a] - mm[b]);
        *ex = coarse[2 * a] + f * (coarse[2 * a] - coarse[2 * b]);
        *ey = coarse[2 * a + 1] + f * (coarse[2 * a + 1] - coarse[2 * b + 1]);
        return 1;
    }
    return 0;
}

/* Sets marker j's window radius from its region b. The markers are one
 * size: a region much larger than the chain's typical one is the marker
 * merged with a glint lit beside it (the curl's clamp glint at 0.3 mm/px:
 * window 8.4 px for 5.6). A window sized to the merge would never split
 * the two again and would centre between them (137 of 600 frames on the
 * glint): it gets the typical radius, and its coarse position is the part
 * of the region cut apart nearest to where its neighbours put it. */
static void unmerge(tracking_session *s, const trk_image *im, size_t j, const trk_blob *b,
                    double typical, double *coarse)
{
    s->radius[j] = trk_blob_window_radius(s, b);
    if (s->radius[j] <= TRK_MERGED_RADIUS * typical)
        return;
    s->radius[j] = typical;
    trk_blob parts[8];
    int k = trk_split_region(s, im, b, parts), best = -1;
    double ex, ey, best_d = INFINITY;
    if (k < 2 || !chain_extrapolate(s, j, coarse, &ex, &ey))
        return;
    for (int q = 0; q < k; q++) {
        double d = trk_dist2(parts[q].x, parts[q].y, ex, ey);
        if (d < best_d)
            best_d = d, best = q;
    }
    coarse[2 * j] = parts[best].x;
    coarse[2 * j + 1] = parts[best].y;
}

int trk_try_initialise(tracking_session *s, const trk_image *im, size_t row, core_error *err)
{
    if (s->first_init_try < 0)
        s->first_init_try = s->n_fed;
    s->last_init_try = s->n_fed;
    size_t n = s->cfg.n_markers;
    hidden_set hidden = {0, {0, 0}};
    int *chain = s->assigned, *blob_of = calloc(n, sizeof *blob_of);
    if (!blob_of)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    /* The whole chain; failing that, the chain with one marker hidden, then
     * with two (a probe over two markers, one hidden and one out of view),
     * so that the markers in view are reported from the first frame. Two
     * hidden need 5 left to make a chain. */
    int found = 0;
    for (size_t k = 0; k <= TRK_MAX_HIDDEN && found == 0; k++)
        if (k == 0 || n >= (k == 1 ? 3 : k + 5))
            found = find_chain_any_level(s, im, k, chain, &hidden, err);
    if (found <= 0) {
        s->init_failures++;
        free(blob_of);
        return found;
    }
    s->init_failures = 0;
    for (size_t j = 0, k = 0; j < n; j++)
        blob_of[j] = is_hidden(&hidden, j) ? -1 : chain[k++];
    keep_identity(s, blob_of);
    if (s->chain_frame < 0) { /* the first initialisation: the beam is in view at rest */
        s->chain_frame = s->n_fed;
        s->chain_candidates = chain_candidates(s, blob_of);
    }
    double *coarse = s->others + 2 * MAX_BLOBS; /* n x 2 after the exclusion list */
    for (size_t j = 0; j < n; j++) {
        coarse[2 * j] = blob_of[j] < 0 ? NAN : s->blobs[blob_of[j]].x;
        coarse[2 * j + 1] = blob_of[j] < 0 ? NAN : s->blobs[blob_of[j]].y;
    }
    double typical = typical_radius(s, blob_of);
    for (size_t j = 0; j < n; j++)
        if (blob_of[j] >= 0)
            unmerge(s, im, j, &s->blobs[blob_of[j]], typical, coarse);
    double mean_radius = 0;
    for (size_t j = 0; j < n; j++) {
        if (blob_of[j] < 0)
            continue;
        const trk_blob *b = &s->blobs[blob_of[j]];
        mean_radius += s->radius[j] / (double)(n - hidden.n_hidden);
        trk_centroid c = trk_refine_marker(s, im, j, coarse[2 * j], coarse[2 * j + 1], coarse);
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
    s->init_row = (long)row;
    for (size_t q = 0; q < hidden.n_hidden; q++) {
        size_t m = hidden.j[q];
        s->radius[m] = mean_radius;
        s->pos[2 * m] = s->pos[2 * m + 1] = NAN;
        s->vel[2 * m] = s->vel[2 * m + 1] = 0;
        s->last_seen[m] = -1;
    }
    set_pending_end(s, &hidden);
    set_segments(s, &hidden);
    free(blob_of);
    s->initialised = 1;
    return 0;
}
