/* figure.c — figures, panels, series: layout, axes, rendering (the legend:
 * figure_legend.c).
 *
 * Sizes follow matplotlib's defaults at 100 dpi: 10 pt tick and axis
 * labels, 12 pt titles, 1.5 pt lines, 6 pt markers, 0.8 pt spines, 3.5 pt
 * ticks and pads; automatic limits add 5 % (y) / 2 % (x) margins.
 */
#include "plot_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SUPERSAMPLE 3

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
static const plot_rgb grid_gray = {0xE0, 0xE0, 0xE0};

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
        figure_series *s = realloc(p->series, cap * sizeof *s);
        if (!s)
            return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        p->series = s;
        p->cap_series = cap;
    }
    figure_series *s = &p->series[p->n_series];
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

/* Finite data range of one coordinate over all series; 0 when there is none. */
static int data_range(const plot_panel *p, int axis_y, double *lo, double *hi)
{
    int any = 0;
    for (size_t i = 0; i < p->n_series; i++) {
        const figure_series *s = &p->series[i];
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

static figure_metrics measure(font *f)
{
    figure_metrics m;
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
        p->nxt = plot_nice_ticks(p->x0, p->x1, max_int, 0, p->xt, FIGURE_MAX_TICKS, &p->xstep);
        double w = widest_label(f, p->xt, p->nxt, p->xstep);
        if (p->nxt * (w + PLOT_PT(15)) <= aw)
            break;
    }
}

static void layout_yticks(plot_panel *p, font *f)
{
    double ah = p->ay1 - p->ay0;
    p->nyt = plot_nice_ticks(p->y0, p->y1, clamp_int((int)(ah / 45), 2, 9), 0, p->yt,
                             FIGURE_MAX_TICKS, &p->ystep);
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
static void layout_axes(plot_panel *p, font *f, const figure_metrics *m, double cx0, double cy0,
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
            double last_x = figure_px_x(p, p->xt[p->nxt - 1]);
            right_overhang = fmax(0, half - (p->ax1 - last_x) - m->outer / 2);
        }
    }
}

static void layout_panel(plot_panel *p, font *f, const figure_metrics *m, double cx0, double cy0,
                         double cx1, double cy1)
{
    /* When every place would hide data, make head room (automatic y only),
     * up to 1.3 x the data span for tall legends. */
    static const double grow[] = {0, 0.15, 0.35, 0.6, 0.9, 1.3};
    for (size_t i = 0; i < sizeof grow / sizeof grow[0]; i++) {
        layout_axes(p, f, m, cx0, cy0, cx1, cy1, grow[i]);
        if (figure_legend_place(p, f, m) == 0 || p->fixed_y)
            return;
    }
}

/* ------------------------------------------------------------------------ */
/* Drawing                                                                  */
/* ------------------------------------------------------------------------ */

static void draw_series(canvas *c, const plot_panel *p, const figure_series *s)
{
    plot_rgb color = plot_palette(s->style.color);
    canvas_color(c, color, 1.0);
    if (s->style.line != PLOT_LINE_NONE) {
        double *xy = malloc((s->n ? s->n : 1) * 2 * sizeof *xy);
        if (!xy)
            return;
        for (size_t k = 0; k < s->n; k++) {
            xy[2 * k] = figure_px_x(p, s->x[k]);
            xy[2 * k + 1] = figure_px_y(p, s->y[k]);
        }
        canvas_polyline(c, s->n, xy, figure_line_width(&s->style), s->style.line);
        free(xy);
    }
    if (s->style.marker != PLOT_MARKER_NONE) {
        for (size_t k = 0; k < s->n; k++) {
            double x = figure_px_x(p, s->x[k]), y = figure_px_y(p, s->y[k]);
            if (isfinite(x) && isfinite(y))
                canvas_marker(c, x, y, s->style.marker, figure_marker_size(&s->style),
                              PLOT_PT(1.0));
        }
    }
}

static void draw_panel_geometry(canvas *c, const plot_panel *p, const figure_metrics *m)
{
    if (p->grid) {
        canvas_color(c, grid_gray, 1.0);
        for (int i = 0; i < p->nxt; i++) {
            double x = figure_px_x(p, p->xt[i]);
            canvas_segment(c, x, p->ay0, x, p->ay1, PLOT_PT(0.8));
        }
        for (int i = 0; i < p->nyt; i++) {
            double y = figure_px_y(p, p->yt[i]);
            canvas_segment(c, p->ax0, y, p->ax1, y, PLOT_PT(0.8));
        }
    }
    canvas_clip(c, p->ax0, p->ay0, p->ax1, p->ay1);
    for (size_t i = 0; i < p->n_series; i++)
        draw_series(c, p, &p->series[i]);
    canvas_noclip(c);
    canvas_color(c, black, 1.0);
    canvas_stroke_rect(c, p->ax0, p->ay0, p->ax1, p->ay1, PLOT_PT(0.8));
    for (int i = 0; i < p->nxt; i++) {
        double x = figure_px_x(p, p->xt[i]);
        canvas_segment(c, x, p->ay1, x, p->ay1 + m->tick_len, PLOT_PT(0.8));
    }
    for (int i = 0; i < p->nyt; i++) {
        double y = figure_px_y(p, p->yt[i]);
        canvas_segment(c, p->ax0 - m->tick_len, y, p->ax0, y, PLOT_PT(0.8));
    }
    if (p->has_legend)
        figure_legend_draw(c, p, m);
}

static void draw_panel_text(plot_figure *fig, const plot_panel *p, font *f, const figure_metrics *m)
{
    char buf[48];
    unsigned char *rgb = fig->rgb;
    int W = fig->width, H = fig->height;
    font_size(f, 10);
    double xlab_top = p->ay1 + m->tick_len + m->pad;
    for (int i = 0; i < p->nxt; i++) {
        plot_format_tick(buf, p->xt[i], p->xstep);
        double w = font_width(f, buf);
        double x = figure_px_x(p, p->xt[i]) - w / 2;
        font_draw(f, rgb, W, H, buf, x, xlab_top + m->asc10, black, 0);
    }
    for (int i = 0; i < p->nyt; i++) {
        plot_format_tick(buf, p->yt[i], p->ystep);
        double w = font_width(f, buf);
        double y = figure_px_y(p, p->yt[i]) + (m->asc10 - m->desc10) / 2;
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
    if (p->has_legend)
        figure_legend_draw_labels(p, f, m, rgb, W, H);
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
    figure_metrics m = measure(&f);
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
