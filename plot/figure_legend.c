/* figure_legend.c — a panel's legend (matplotlib's): its size from the
 * labels, its place (the requested corner, or the candidate place that
 * hides the least data, "best"), its box and handles, its labels. */
#include "plot_internal.h"

#include <math.h>

static const plot_rgb black = {0, 0, 0}, white = {255, 255, 255};
static const plot_rgb legend_edge = {0xCC, 0xCC, 0xCC};

static size_t legend_entries(const plot_panel *p)
{
    size_t n = 0;
    for (size_t i = 0; i < p->n_series; i++)
        n += p->series[i].label != NULL;
    return n;
}

static void legend_size(const plot_panel *p, font *f, const figure_metrics *m, double *w, double *h)
{
    double em = PLOT_PT(10), label_w = 0;
    font_size(f, 10);
    for (size_t i = 0; i < p->n_series; i++)
        if (p->series[i].label)
            label_w = fmax(label_w, font_width(f, p->series[i].label));
    size_t n = legend_entries(p);
    /* borderpad 0.4 em, handle 2 em, handletextpad 0.8 em, labelspacing 0.5 em */
    *w = 0.8 * em + 2.0 * em + 0.8 * em + label_w;
    *h = 0.8 * em + (double)n * m->line10 + (double)(n - 1) * 0.5 * em;
}

/* Does segment (x0,y0)-(x1,y1) meet the rectangle? (Liang–Barsky) */
static int segment_hits(double x0, double y0, double x1, double y1, double rx0, double ry0,
                        double rx1, double ry1)
{
    double t0 = 0, t1 = 1, dx = x1 - x0, dy = y1 - y0;
    double pq[4][2] = {{-dx, x0 - rx0}, {dx, rx1 - x0}, {-dy, y0 - ry0}, {dy, ry1 - y0}};
    for (int i = 0; i < 4; i++) {
        double pp = pq[i][0], q = pq[i][1];
        if (pp == 0) {
            if (q < 0)
                return 0;
            continue;
        }
        double t = q / pp;
        if (pp < 0 && t > t0)
            t0 = t;
        if (pp > 0 && t < t1)
            t1 = t;
        if (t0 > t1)
            return 0;
    }
    return 1;
}

/* How much data a legend box at this place would hide. */
static size_t legend_badness(const plot_panel *p, double bx0, double by0, double bx1, double by1)
{
    size_t bad = 0;
    for (size_t i = 0; i < p->n_series; i++) {
        const figure_series *s = &p->series[i];
        double r = s->style.marker != PLOT_MARKER_NONE ? figure_marker_size(&s->style) / 2 : 0;
        double px = NAN, py = NAN;
        for (size_t k = 0; k < s->n; k++) {
            double qx = figure_px_x(p, s->x[k]), qy = figure_px_y(p, s->y[k]);
            if (!isfinite(qx) || !isfinite(qy)) {
                px = py = NAN;
                continue;
            }
            if (s->style.marker != PLOT_MARKER_NONE && qx >= bx0 - r && qx <= bx1 + r &&
                qy >= by0 - r && qy <= by1 + r)
                bad++;
            if (s->style.line != PLOT_LINE_NONE && isfinite(px) &&
                segment_hits(px, py, qx, qy, bx0, by0, bx1, by1))
                bad++;
            px = qx;
            py = qy;
        }
    }
    return bad;
}

size_t figure_legend_place(plot_panel *p, font *f, const figure_metrics *m)
{
    p->has_legend = p->legend != PLOT_LEGEND_NONE && legend_entries(p) > 0;
    if (!p->has_legend)
        return 0;
    double w, h, gap = PLOT_PT(5.0); /* borderaxespad 0.5 em */
    legend_size(p, f, m, &w, &h);
    double left = p->ax0 + gap, right = p->ax1 - gap - w, top = p->ay0 + gap,
           bottom = p->ay1 - gap - h;
    double midx = (p->ax0 + p->ax1 - w) / 2, midy = (p->ay0 + p->ay1 - h) / 2;
    /* upper right, upper left, lower left, lower right, center right, center left,
       upper center, lower center */
    double cand[8][2] = {{right, top},   {left, top},    {left, bottom}, {right, bottom},
                         {right, midy},  {left, midy},   {midx, top},    {midx, bottom}};
    int fixed = p->legend == PLOT_LEGEND_UPPER_RIGHT  ? 0
                : p->legend == PLOT_LEGEND_UPPER_LEFT ? 1
                : p->legend == PLOT_LEGEND_LOWER_LEFT ? 2
                : p->legend == PLOT_LEGEND_LOWER_RIGHT ? 3
                                                      : -1;
    int best = fixed >= 0 ? fixed : 0;
    size_t best_bad = (size_t)-1;
    for (int i = 0; i < 8; i++) {
        if (fixed >= 0 && i != fixed)
            continue;
        size_t bad = legend_badness(p, cand[i][0], cand[i][1], cand[i][0] + w, cand[i][1] + h);
        if (bad < best_bad) {
            best_bad = bad;
            best = i;
        }
    }
    p->lg0 = cand[best][0];
    p->lgy0 = cand[best][1];
    p->lg1 = p->lg0 + w;
    p->lgy1 = p->lgy0 + h;
    return best_bad;
}

void figure_legend_draw(canvas *c, const plot_panel *p, const figure_metrics *m)
{
    double em = PLOT_PT(10);
    canvas_color(c, white, 0.8);
    canvas_fill_rect(c, p->lg0, p->lgy0, p->lg1, p->lgy1);
    canvas_color(c, legend_edge, 1.0);
    canvas_stroke_rect(c, p->lg0, p->lgy0, p->lg1, p->lgy1, PLOT_PT(0.8));
    double y = p->lgy0 + 0.4 * em + m->line10 / 2;
    for (size_t i = 0; i < p->n_series; i++) {
        const figure_series *s = &p->series[i];
        if (!s->label)
            continue;
        double hx0 = p->lg0 + 0.4 * em, hx1 = hx0 + 2.0 * em;
        canvas_color(c, plot_palette(s->style.color), 1.0);
        if (s->style.line != PLOT_LINE_NONE) {
            double xy[4] = {hx0, y, hx1, y};
            canvas_polyline(c, 2, xy, figure_line_width(&s->style), s->style.line);
        }
        if (s->style.marker != PLOT_MARKER_NONE)
            canvas_marker(c, (hx0 + hx1) / 2, y, s->style.marker, figure_marker_size(&s->style),
                          PLOT_PT(1.0));
        y += m->line10 + 0.5 * em;
    }
}

void figure_legend_draw_labels(const plot_panel *p, font *f, const figure_metrics *m,
                               unsigned char *rgb, int W, int H)
{
    double em = PLOT_PT(10);
    double y = p->lgy0 + 0.4 * em;
    for (size_t i = 0; i < p->n_series; i++) {
        if (!p->series[i].label)
            continue;
        font_draw(f, rgb, W, H, p->series[i].label, p->lg0 + 3.2 * em, y + m->asc10, black, 0);
        y += m->line10 + 0.5 * em;
    }
}
