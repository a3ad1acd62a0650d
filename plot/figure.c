/* figure.c — figures, panels, series: layout, axes, legend, rendering.
 *
 * Sizes follow matplotlib's defaults at 100 dpi: 10 pt tick and axis
 * labels, 12 pt titles, 1.5 pt lines, 6 pt markers, 0.8 pt spines, 3.5 pt
 * ticks and pads; automatic limits add 5 % (y) / 2 % (x) margins.
 */
#include "plot_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_TICKS 24
#define SUPERSAMPLE 3

typedef struct series {
    size_t n;
    double *x, *y;
    char *label;
    plot_style style;
} series;

struct plot_panel {
    char *title, *xlabel, *ylabel;
    int fixed_x, fixed_y;
    double xlim[2], ylim[2];
    int equal, grid;
    plot_legend_loc legend;
    size_t n_series, cap_series;
    series *series;

    /* layout, output px and data units */
    double ax0, ay0, ax1, ay1;    /* axes rectangle */
    double x0, x1, y0, y1;        /* view limits */
    int nxt, nyt;
    double xt[MAX_TICKS], yt[MAX_TICKS];
    double xstep, ystep;
    double ytick_w;               /* widest y tick label */
    int has_legend;
    double lg0, lgy0, lg1, lgy1;  /* legend box */
};

struct plot_figure {
    int width, height, rows, cols;
    char *title;
    plot_panel *panels;
    unsigned char *rgb;
    int rendered;
};

static const plot_rgb palette[PLOT_PALETTE_SIZE] = {
    {0x00, 0x72, 0xB2}, {0xD5, 0x5E, 0x00}, {0x00, 0x9E, 0x73}, {0xE6, 0x9F, 0x00},
    {0xCC, 0x79, 0xA7}, {0x56, 0xB4, 0xE9}, {0x00, 0x00, 0x00}, {0xF0, 0xE4, 0x42},
};
static const plot_rgb black = {0, 0, 0}, white = {255, 255, 255};
static const plot_rgb grid_gray = {0xE0, 0xE0, 0xE0}, legend_edge = {0xCC, 0xCC, 0xCC};

plot_rgb plot_palette(int index)
{
    int i = index % PLOT_PALETTE_SIZE;
    return palette[i < 0 ? i + PLOT_PALETTE_SIZE : i];
}

plot_style plot_style_line(int color)
{
    plot_style s = {color, PLOT_LINE_SOLID, 0, PLOT_MARKER_NONE, 0};
    return s;
}

plot_style plot_style_markers(int color, plot_marker marker)
{
    plot_style s = {color, PLOT_LINE_NONE, 0, marker, 0};
    return s;
}

static double line_width(const plot_style *s)
{
    return s->line_width_px > 0 ? s->line_width_px : PLOT_PT(1.5);
}

static double marker_size(const plot_style *s)
{
    return s->marker_size_px > 0 ? s->marker_size_px : PLOT_PT(6.0);
}

/* ------------------------------------------------------------------------ */
/* Building                                                                 */
/* ------------------------------------------------------------------------ */

plot_figure *plot_figure_create(int width_px, int height_px, int rows, int cols, core_error *err)
{
    if (width_px < 64 || height_px < 64 || width_px > 8192 || height_px > 8192 || rows < 1 ||
        cols < 1 || rows > 16 || cols > 16) {
        core_error_set(err, CORE_EXIT_FAILURE,
                       "plot: bad figure %dx%d px with %dx%d panels (64..8192 px, 1..16 panels)",
                       width_px, height_px, rows, cols);
        return NULL;
    }
    plot_figure *fig = calloc(1, sizeof *fig);
    if (fig)
        fig->panels = calloc((size_t)rows * cols, sizeof *fig->panels);
    if (!fig || !fig->panels) {
        free(fig);
        core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        return NULL;
    }
    fig->width = width_px;
    fig->height = height_px;
    fig->rows = rows;
    fig->cols = cols;
    for (int i = 0; i < rows * cols; i++)
        fig->panels[i].grid = 1;
    return fig;
}

static void panel_free(plot_panel *p)
{
    for (size_t i = 0; i < p->n_series; i++) {
        free(p->series[i].x);
        free(p->series[i].y);
        free(p->series[i].label);
    }
    free(p->series);
    free(p->title);
    free(p->xlabel);
    free(p->ylabel);
}

void plot_figure_destroy(plot_figure *fig)
{
    if (!fig)
        return;
    for (int i = 0; i < fig->rows * fig->cols; i++)
        panel_free(&fig->panels[i]);
    free(fig->panels);
    free(fig->title);
    free(fig->rgb);
    free(fig);
}

static int set_text(char **dst, const char *src)
{
    free(*dst);
    *dst = NULL;
    if (!src)
        return 0;
    *dst = strdup(src);
    return *dst ? 0 : -1;
}

int plot_figure_set_title(plot_figure *fig, const char *title)
{
    fig->rendered = 0;
    return set_text(&fig->title, title);
}

plot_panel *plot_figure_panel(plot_figure *fig, int row, int col)
{
    if (row < 0 || col < 0 || row >= fig->rows || col >= fig->cols)
        return NULL;
    fig->rendered = 0;
    return &fig->panels[row * fig->cols + col];
}

int plot_panel_set_title(plot_panel *p, const char *title) { return set_text(&p->title, title); }
int plot_panel_set_xlabel(plot_panel *p, const char *l) { return set_text(&p->xlabel, l); }
int plot_panel_set_ylabel(plot_panel *p, const char *l) { return set_text(&p->ylabel, l); }

void plot_panel_set_xlim(plot_panel *p, double lo, double hi)
{
    p->fixed_x = lo < hi;
    p->xlim[0] = lo;
    p->xlim[1] = hi;
}

void plot_panel_set_ylim(plot_panel *p, double lo, double hi)
{
    p->fixed_y = lo < hi;
    p->ylim[0] = lo;
    p->ylim[1] = hi;
}

void plot_panel_set_equal_aspect(plot_panel *p, int on) { p->equal = on != 0; }
void plot_panel_set_legend(plot_panel *p, plot_legend_loc loc) { p->legend = loc; }
void plot_panel_set_grid(plot_panel *p, int on) { p->grid = on != 0; }

int plot_panel_add_series(plot_panel *p, size_t n, const double *x, const double *y,
                          const char *label, const plot_style *style, core_error *err)
{
    if (p->n_series == p->cap_series) {
        size_t cap = p->cap_series ? 2 * p->cap_series : 4;
        series *s = realloc(p->series, cap * sizeof *s);
        if (!s)
            return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        p->series = s;
        p->cap_series = cap;
    }
    series *s = &p->series[p->n_series];
    memset(s, 0, sizeof *s);
    s->n = n;
    s->x = malloc((n ? n : 1) * sizeof(double));
    s->y = malloc((n ? n : 1) * sizeof(double));
    if (!s->x || !s->y || (label && !(s->label = strdup(label)))) {
        free(s->x);
        free(s->y);
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
    }
    if (n) {
        memcpy(s->x, x, n * sizeof(double));
        memcpy(s->y, y, n * sizeof(double));
    }
    s->style = style ? *style : plot_style_line((int)p->n_series);
    p->n_series++;
    return 0;
}

/* ------------------------------------------------------------------------ */
/* Layout                                                                   */
/* ------------------------------------------------------------------------ */

static double px_x(const plot_panel *p, double x)
{
    return p->ax0 + (x - p->x0) / (p->x1 - p->x0) * (p->ax1 - p->ax0);
}

static double px_y(const plot_panel *p, double y)
{
    return p->ay1 - (y - p->y0) / (p->y1 - p->y0) * (p->ay1 - p->ay0);
}

/* Finite data range of one coordinate over all series; 0 when there is none. */
static int data_range(const plot_panel *p, int axis_y, double *lo, double *hi)
{
    int any = 0;
    for (size_t i = 0; i < p->n_series; i++) {
        const series *s = &p->series[i];
        for (size_t k = 0; k < s->n; k++) {
            double v = axis_y ? s->y[k] : s->x[k];
            if (!isfinite(v) || !isfinite(axis_y ? s->x[k] : s->y[k]))
                continue;
            if (!any || v < *lo)
                *lo = v;
            if (!any || v > *hi)
                *hi = v;
            any = 1;
        }
    }
    return any;
}

static void auto_limits(const plot_panel *p, int axis_y, double margin, double *lo, double *hi)
{
    double a = 0, b = 1;
    if (data_range(p, axis_y, &a, &b)) {
        if (b - a <= 1e-12 * fmax(fabs(a), fabs(b))) {
            double d = a != 0 ? fabs(a) * 0.05 : 0.5;
            a -= d;
            b += d;
        } else {
            double span = b - a;
            a -= margin * span;
            b += margin * span;
        }
    }
    *lo = a;
    *hi = b;
}

typedef struct metrics {
    double tick_len, pad, label_pad, title_pad, outer;
    double asc10, desc10, line10, asc12, desc12, line12;
} metrics;

static metrics measure(font *f)
{
    metrics m;
    m.tick_len = PLOT_PT(3.5);
    m.pad = PLOT_PT(3.5);
    m.label_pad = PLOT_PT(4.0);
    m.title_pad = PLOT_PT(6.0);
    m.outer = PLOT_PT(6.0);
    font_size(f, 12);
    m.asc12 = font_ascent(f);
    m.desc12 = font_descent(f);
    m.line12 = m.asc12 + m.desc12;
    font_size(f, 10);
    m.asc10 = font_ascent(f);
    m.desc10 = font_descent(f);
    m.line10 = m.asc10 + m.desc10;
    return m;
}

static int clamp_int(int v, int lo, int hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static double widest_label(font *f, const double *t, int n, double step)
{
    double w = 0;
    char buf[48];
    for (int i = 0; i < n; i++)
        w = fmax(w, font_width(f, plot_format_tick(buf, t[i], step)));
    return w;
}

/* X ticks: as many as fit with at least 1.5 em between labels. */
static void layout_xticks(plot_panel *p, font *f)
{
    double aw = p->ax1 - p->ax0;
    for (int max_int = clamp_int((int)(aw / 70), 2, 9); max_int >= 1; max_int--) {
        p->nxt = plot_nice_ticks(p->x0, p->x1, max_int, 0, p->xt, MAX_TICKS, &p->xstep);
        double w = widest_label(f, p->xt, p->nxt, p->xstep);
        if (p->nxt * (w + PLOT_PT(15)) <= aw)
            break;
    }
}

static void layout_yticks(plot_panel *p, font *f)
{
    double ah = p->ay1 - p->ay0;
    p->nyt = plot_nice_ticks(p->y0, p->y1, clamp_int((int)(ah / 45), 2, 9), 0, p->yt, MAX_TICKS,
                             &p->ystep);
    p->ytick_w = widest_label(f, p->yt, p->nyt, p->ystep);
}

/* Widens the limits of one axis so that one data unit spans the same
 * number of pixels on x and y. */
static void apply_equal_aspect(plot_panel *p)
{
    double aw = p->ax1 - p->ax0, ah = p->ay1 - p->ay0;
    double scale = fmax((p->x1 - p->x0) / aw, (p->y1 - p->y0) / ah);
    double cx = (p->x0 + p->x1) / 2, cy = (p->y0 + p->y1) / 2;
    p->x0 = cx - scale * aw / 2;
    p->x1 = cx + scale * aw / 2;
    p->y0 = cy - scale * ah / 2;
    p->y1 = cy + scale * ah / 2;
}

/* Places the axes rectangle inside a cell and chooses ticks; two passes
 * because the tick labels' size depends on the ticks, which depend on the
 * axes' size. */
static void layout_axes(plot_panel *p, font *f, const metrics *m, double cx0, double cy0,
                        double cx1, double cy1, double grow_top)
{
    double xlo, xhi, ylo, yhi;
    if (p->fixed_x) {
        xlo = p->xlim[0];
        xhi = p->xlim[1];
    } else {
        auto_limits(p, 0, 0.02, &xlo, &xhi);
    }
    if (p->fixed_y) {
        ylo = p->ylim[0];
        yhi = p->ylim[1];
    } else {
        auto_limits(p, 1, 0.05, &ylo, &yhi);
        yhi += grow_top * (yhi - ylo);
    }
    font_size(f, 10);
    p->ytick_w = font_width(f, "0.00");
    double right_overhang = 0;
    for (int pass = 0; pass < 2; pass++) {
        p->x0 = xlo;
        p->x1 = xhi;
        p->y0 = ylo;
        p->y1 = yhi;
        p->ax0 = cx0 + m->outer + (p->ylabel ? m->line10 + m->label_pad : 0) + p->ytick_w +
                 m->pad + m->tick_len;
        p->ax1 = cx1 - m->outer - right_overhang;
        p->ay0 = cy0 + m->outer + (p->title ? m->line12 + m->title_pad : m->line10 / 2);
        p->ay1 = cy1 - m->outer - (p->xlabel ? m->line10 + m->label_pad : 0) - m->line10 -
                 m->pad - m->tick_len;
        /* spines on pixel centres stay crisp */
        p->ax0 = floor(p->ax0) + 0.5;
        p->ay0 = floor(p->ay0) + 0.5;
        p->ax1 = floor(p->ax1) + 0.5;
        p->ay1 = floor(p->ay1) + 0.5;
        if (p->equal)
            apply_equal_aspect(p);
        layout_yticks(p, f);
        layout_xticks(p, f);
        right_overhang = 0;
        if (p->nxt > 0) {
            char buf[48];
            double half = font_width(f, plot_format_tick(buf, p->xt[p->nxt - 1], p->xstep)) / 2;
            right_overhang = fmax(0, half - (p->ax1 - px_x(p, p->xt[p->nxt - 1])) - m->outer / 2);
        }
    }
}

/* ------------------------------------------------------------------------ */
/* Legend                                                                   */
/* ------------------------------------------------------------------------ */

static size_t legend_entries(const plot_panel *p)
{
    size_t n = 0;
    for (size_t i = 0; i < p->n_series; i++)
        n += p->series[i].label != NULL;
    return n;
}

static void legend_size(const plot_panel *p, font *f, const metrics *m, double *w, double *h)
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
        const series *s = &p->series[i];
        double r = s->style.marker != PLOT_MARKER_NONE ? marker_size(&s->style) / 2 : 0;
        double px = NAN, py = NAN;
        for (size_t k = 0; k < s->n; k++) {
            double qx = px_x(p, s->x[k]), qy = px_y(p, s->y[k]);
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

/* Puts the legend at the requested place, or at the least covered of
 * matplotlib's candidate places; returns how much data it covers. */
static size_t place_legend(plot_panel *p, font *f, const metrics *m)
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

static void layout_panel(plot_panel *p, font *f, const metrics *m, double cx0, double cy0,
                         double cx1, double cy1)
{
    /* When every place would hide data, make head room (automatic y only),
     * up to 1.3 x the data span for tall legends. */
    static const double grow[] = {0, 0.15, 0.35, 0.6, 0.9, 1.3};
    for (size_t i = 0; i < sizeof grow / sizeof grow[0]; i++) {
        layout_axes(p, f, m, cx0, cy0, cx1, cy1, grow[i]);
        if (place_legend(p, f, m) == 0 || p->fixed_y)
            return;
    }
}

/* ------------------------------------------------------------------------ */
/* Drawing                                                                  */
/* ------------------------------------------------------------------------ */

static void draw_series(canvas *c, const plot_panel *p, const series *s)
{
    plot_rgb color = plot_palette(s->style.color);
    canvas_color(c, color, 1.0);
    if (s->style.line != PLOT_LINE_NONE) {
        double *xy = malloc((s->n ? s->n : 1) * 2 * sizeof *xy);
        if (!xy)
            return;
        for (size_t k = 0; k < s->n; k++) {
            xy[2 * k] = px_x(p, s->x[k]);
            xy[2 * k + 1] = px_y(p, s->y[k]);
        }
        canvas_polyline(c, s->n, xy, line_width(&s->style), s->style.line);
        free(xy);
    }
    if (s->style.marker != PLOT_MARKER_NONE) {
        for (size_t k = 0; k < s->n; k++) {
            double x = px_x(p, s->x[k]), y = px_y(p, s->y[k]);
            if (isfinite(x) && isfinite(y))
                canvas_marker(c, x, y, s->style.marker, marker_size(&s->style), PLOT_PT(1.0));
        }
    }
}

static void draw_legend_geometry(canvas *c, const plot_panel *p, const metrics *m)
{
    double em = PLOT_PT(10);
    canvas_color(c, white, 0.8);
    canvas_fill_rect(c, p->lg0, p->lgy0, p->lg1, p->lgy1);
    canvas_color(c, legend_edge, 1.0);
    canvas_stroke_rect(c, p->lg0, p->lgy0, p->lg1, p->lgy1, PLOT_PT(0.8));
    double y = p->lgy0 + 0.4 * em + m->line10 / 2;
    for (size_t i = 0; i < p->n_series; i++) {
        const series *s = &p->series[i];
        if (!s->label)
            continue;
        double hx0 = p->lg0 + 0.4 * em, hx1 = hx0 + 2.0 * em;
        canvas_color(c, plot_palette(s->style.color), 1.0);
        if (s->style.line != PLOT_LINE_NONE) {
            double xy[4] = {hx0, y, hx1, y};
            canvas_polyline(c, 2, xy, line_width(&s->style), s->style.line);
        }
        if (s->style.marker != PLOT_MARKER_NONE)
            canvas_marker(c, (hx0 + hx1) / 2, y, s->style.marker, marker_size(&s->style),
                          PLOT_PT(1.0));
        y += m->line10 + 0.5 * em;
    }
}

static void draw_panel_geometry(canvas *c, const plot_panel *p, const metrics *m)
{
    if (p->grid) {
        canvas_color(c, grid_gray, 1.0);
        for (int i = 0; i < p->nxt; i++)
            canvas_segment(c, px_x(p, p->xt[i]), p->ay0, px_x(p, p->xt[i]), p->ay1, PLOT_PT(0.8));
        for (int i = 0; i < p->nyt; i++)
            canvas_segment(c, p->ax0, px_y(p, p->yt[i]), p->ax1, px_y(p, p->yt[i]), PLOT_PT(0.8));
    }
    canvas_clip(c, p->ax0, p->ay0, p->ax1, p->ay1);
    for (size_t i = 0; i < p->n_series; i++)
        draw_series(c, p, &p->series[i]);
    canvas_noclip(c);
    canvas_color(c, black, 1.0);
    canvas_stroke_rect(c, p->ax0, p->ay0, p->ax1, p->ay1, PLOT_PT(0.8));
    for (int i = 0; i < p->nxt; i++) {
        double x = px_x(p, p->xt[i]);
        canvas_segment(c, x, p->ay1, x, p->ay1 + m->tick_len, PLOT_PT(0.8));
    }
    for (int i = 0; i < p->nyt; i++) {
        double y = px_y(p, p->yt[i]);
        canvas_segment(c, p->ax0 - m->tick_len, y, p->ax0, y, PLOT_PT(0.8));
    }
    if (p->has_legend)
        draw_legend_geometry(c, p, m);
}

static void draw_panel_text(plot_figure *fig, const plot_panel *p, font *f, const metrics *m)
{
    char buf[48];
    unsigned char *rgb = fig->rgb;
    int W = fig->width, H = fig->height;
    font_size(f, 10);
    double xlab_top = p->ay1 + m->tick_len + m->pad;
    for (int i = 0; i < p->nxt; i++) {
        plot_format_tick(buf, p->xt[i], p->xstep);
        double w = font_width(f, buf);
        font_draw(f, rgb, W, H, buf, px_x(p, p->xt[i]) - w / 2, xlab_top + m->asc10, black, 0);
    }
    for (int i = 0; i < p->nyt; i++) {
        plot_format_tick(buf, p->yt[i], p->ystep);
        double w = font_width(f, buf);
        double y = px_y(p, p->yt[i]) + (m->asc10 - m->desc10) / 2;
        font_draw(f, rgb, W, H, buf, p->ax0 - m->tick_len - m->pad - w, y, black, 0);
    }
    if (p->xlabel) {
        double w = font_width(f, p->xlabel);
        double base = xlab_top + m->line10 + m->label_pad + m->asc10;
        font_draw(f, rgb, W, H, p->xlabel, (p->ax0 + p->ax1 - w) / 2, base, black, 0);
    }
    if (p->ylabel) {
        double w = font_width(f, p->ylabel);
        double base = p->ax0 - m->tick_len - m->pad - p->ytick_w - m->label_pad - m->desc10;
        font_draw(f, rgb, W, H, p->ylabel, base, (p->ay0 + p->ay1 + w) / 2, black, 1);
    }
    if (p->has_legend) {
        double em = PLOT_PT(10);
        double y = p->lgy0 + 0.4 * em;
        for (size_t i = 0; i < p->n_series; i++) {
            if (!p->series[i].label)
                continue;
            font_draw(f, rgb, W, H, p->series[i].label, p->lg0 + 3.2 * em, y + m->asc10, black,
                      0);
            y += m->line10 + 0.5 * em;
        }
    }
    if (p->title) {
        font_size(f, 12);
        double w = font_width(f, p->title);
        font_draw(f, rgb, W, H, p->title, (p->ax0 + p->ax1 - w) / 2,
                  p->ay0 - m->title_pad - m->desc12, black, 0);
    }
}

int plot_figure_render(plot_figure *fig, core_error *err)
{
    font f;
    canvas c;
    if (font_open(&f, err))
        return -1;
    if (canvas_init(&c, fig->width, fig->height, SUPERSAMPLE, err)) {
        font_close(&f);
        return -1;
    }
    if (!fig->rgb)
        fig->rgb = malloc((size_t)fig->width * fig->height * 3);
    if (!fig->rgb || canvas_begin(&c, white, err)) {
        canvas_free(&c);
        font_close(&f);
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
    }
    metrics m = measure(&f);
    double top = fig->title ? m.outer + m.line12 : 0;
    double cw = (double)fig->width / fig->cols, ch = (fig->height - top) / fig->rows;
    for (int r = 0; r < fig->rows; r++)
        for (int col = 0; col < fig->cols; col++)
            layout_panel(&fig->panels[r * fig->cols + col], &f, &m, col * cw, top + r * ch,
                         (col + 1) * cw, top + (r + 1) * ch);
    for (int i = 0; i < fig->rows * fig->cols; i++) {
        const plot_panel *p = &fig->panels[i];
        if (!(p->ax1 - p->ax0 >= 16 && p->ay1 - p->ay0 >= 16)) {
            canvas_free(&c);
            font_close(&f);
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "plot: a %dx%d px figure is too small for %dx%d panels "
                                  "with their labels",
                                  fig->width, fig->height, fig->rows, fig->cols);
        }
    }
    for (int i = 0; i < fig->rows * fig->cols; i++)
        draw_panel_geometry(&c, &fig->panels[i], &m);
    canvas_finish(&c, fig->rgb);
    canvas_free(&c);
    for (int i = 0; i < fig->rows * fig->cols; i++)
        draw_panel_text(fig, &fig->panels[i], &f, &m);
    if (fig->title) {
        font_size(&f, 12);
        double w = font_width(&f, fig->title);
        font_draw(&f, fig->rgb, fig->width, fig->height, fig->title, (fig->width - w) / 2,
                  m.outer + m.asc12, black, 0);
    }
    font_close(&f);
    fig->rendered = 1;
    return 0;
}

const unsigned char *plot_figure_pixels(const plot_figure *fig, int *width_px, int *height_px)
{
    if (width_px)
        *width_px = fig->width;
    if (height_px)
        *height_px = fig->height;
    return fig->rendered ? fig->rgb : NULL;
}

int plot_figure_write_png(plot_figure *fig, const char *path, core_error *err)
{
    if (plot_figure_render(fig, err))
        return -1;
    return plot_png_write_rgb(path, fig->rgb, fig->width, fig->height, err);
}
