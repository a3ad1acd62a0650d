/* track_detect.c — detection helpers of the session: thresholds, the
 * full-frame blob search, the sub-pixel refinement of one marker and the
 * per-frame record. */
#include "track_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* Detection helpers                                                        */
/* ------------------------------------------------------------------------ */

void trk_set_threshold(tracking_session *s, double level)
{
    double t;
    if (s->cfg.threshold_dn > 0)
        t = s->cfg.threshold_dn;
    else
        t = fmax(level * (s->bright - s->bg), fmax(6 * s->noise, 15.0));
    s->threshold = (int)fmin(s->bg + t, 250);
}

double trk_min_area(const tracking_session *s)
{
    return fmax(3.0, 0.5 * M_PI * s->cfg.min_radius_px * s->cfg.min_radius_px);
}

double trk_max_area(const tracking_session *s)
{
    return 1.5 * M_PI * s->cfg.max_radius_px * s->cfg.max_radius_px;
}

double trk_merged_area(const tracking_session *s, size_t j)
{
    double r = s->radius[j] - 1;
    return 2.2 * M_PI * r * r;
}

int trk_detect_full(tracking_session *s, const trk_image *im, core_error *err)
{
    int n = trk_detect_blobs(im, 0, 0, im->width - 1, im->height - 1, s->threshold,
                             trk_min_area(s), trk_max_area(s), 0, s->blobs, MAX_BLOBS, &s->work);
    if (n < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "tracking: out of memory");
    /* Drop the tag's cells and elongated streaks (edges, cables). */
    int m = 0;
    for (int i = 0; i < n; i++) {
        const trk_blob *b = &s->blobs[i];
        if (trk_inside_tag(s, b->x, b->y) || b->elongation > 3.0)
            continue;
        s->blobs[m++] = *b;
    }
    s->n_blobs = m;
    s->n_cut = 0;
    return 0;
}

double trk_blob_window_radius(const tracking_session *s, const trk_blob *b)
{
    /* Just past the thresholded region: most of the signal, little noise
     * (a wider window only adds noise; being re-centred it adds no bias). */
    double r = sqrt(b->area / M_PI) + 1.0;
    return fmin(fmax(r, 3.0), 1.5 * s->cfg.max_radius_px + 2.0);
}

/* 1 when (x, y) lies on a marker other than j (a neighbour's region cut by
 * j's window is that neighbour, already an excluded centre). */
static int near_other_marker(const tracking_session *s, size_t j, double x, double y,
                             const double *pts)
{
    for (size_t k = 0; k < s->cfg.n_markers; k++) {
        double r = s->radius[k] + 1;
        if (k != j && !isnan(pts[2 * k]) && trk_dist2(x, y, pts[2 * k], pts[2 * k + 1]) < r * r)
            return 1;
    }
    return 0;
}

/* Refines the position of marker j from coarse position (x, y). The other
 * markers' positions in `pts` (2 x n, NaN when unknown) are excluded
 * centres, so that a close neighbour does not pull the centroid; other
 * bright things touching it are handled in trk_refine_centroid. */
trk_centroid trk_refine_marker(tracking_session *s, const trk_image *im, size_t j, double x,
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
    size_t n_markers_near = n_others;
    /* Bright things detected beside the marker (a glint split off it) are
     * excluded centres too; its own region is the one at (x, y). */
    double own = 0.8 * s->radius[j];
    for (int i = 0; i < s->n_blobs && n_others < MAX_BLOBS; i++) {
        const trk_blob *b = &s->blobs[i];
        double d2 = trk_dist2(b->x, b->y, x, y);
        if (d2 <= own * own || fabs(b->x - x) > reach || fabs(b->y - y) > reach ||
            b->area > trk_merged_area(s, j) ||
            near_other_marker(s, j, b->x, b->y, pts))
            continue;
        s->others[2 * n_others] = b->x;
        s->others[2 * n_others + 1] = b->y;
        n_others++;
    }
    for (int i = 0; i < s->n_cut && n_others < MAX_BLOBS; i++) {
        double cx = s->cut_xy[2 * i], cy = s->cut_xy[2 * i + 1];
        if (trk_dist2(cx, cy, x, y) <= own * own || fabs(cx - x) > reach || fabs(cy - y) > reach ||
            near_other_marker(s, j, cx, cy, pts))
            continue;
        s->others[2 * n_others] = cx;
        s->others[2 * n_others + 1] = cy;
        n_others++;
    }
    trk_tiles_need_around(s->work.tiles, x, y, TRK_REFINE_REACH(s->radius[j]));
    trk_centroid c = trk_refine_centroid(im, x, y, s->radius[j], s->others, n_others, &s->work);
    c.crowded = n_others > n_markers_near;
    return c;
}

double trk_dist2(double ax, double ay, double bx, double by)
{
    return (ax - bx) * (ax - bx) + (ay - by) * (ay - by);
}

void trk_record(tracking_session *s, size_t row, size_t j, const trk_centroid *c)
{
    core_marker_table *t = s->table;
    size_t i = row * t->n_markers + j;
    t->x_px[i] = c->x;
    t->y_px[i] = c->y;
    t->quality[i] = c->sigma_px;
    if (row < s->crowded_rows)
        s->crowded[i] = (unsigned char)c->crowded;
}

int trk_crowded_grow(tracking_session *s)
{
    size_t rows = s->table->n_frames, n = s->cfg.n_markers;
    if (rows <= s->crowded_rows)
        return 0;
    size_t cap = s->crowded_rows ? 2 * s->crowded_rows : 256;
    while (cap < rows)
        cap *= 2;
    unsigned char *p = realloc(s->crowded, cap * n);
    if (!p)
        return -1;
    memset(p + s->crowded_rows * n, 0, (cap - s->crowded_rows) * n);
    s->crowded = p;
    s->crowded_rows = cap;
    return 0;
}
