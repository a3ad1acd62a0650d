/* plot_internal.h — the drawing layers under plot.h (not for other stages).
 *
 *   canvas: an OSMesa context drawing into a supersampled RGBA buffer in
 *           output-pixel coordinates (x right, y down, pixel i spans
 *           [i, i+1)); canvas_finish box-filters it down to RGB.
 *   font:   DejaVu Sans through fontconfig + FreeType; text is drawn onto
 *           the final RGB image (after the downscale, so glyphs keep
 *           FreeType's own anti-aliasing and hinting).
 */
#ifndef SMALAB_PLOT_INTERNAL_H
#define SMALAB_PLOT_INTERNAL_H

#include "plot.h"

#include <GL/osmesa.h>
#include <ft2build.h>
#include FT_FREETYPE_H

#define PLOT_DPI 100.0
#define PLOT_PT(pt) ((pt) * PLOT_DPI / 72.0) /* points -> output px */

#define CANVAS_BATCH_VERTICES (3 * 8192)

typedef struct canvas {
    int width, height; /* output size, px */
    int ss;            /* supersampling factor per axis */
    OSMesaContext ctx;
    unsigned char *rgba; /* (width*ss) x (height*ss) RGBA, GL row order (bottom first) */
    float *tri;          /* CANVAS_BATCH_VERTICES batched vertices (x, y), output px */
    size_t n_tri;        /* vertices held */
} canvas;

int canvas_init(canvas *c, int width, int height, int ss, core_error *err);
void canvas_free(canvas *c);
/* Makes the context current and clears to `bg`. */
int canvas_begin(canvas *c, plot_rgb bg, core_error *err);
/* Restricts drawing to the output-px rectangle [x0,x1] x [y0,y1]; canvas_noclip lifts it. */
void canvas_clip(canvas *c, double x0, double y0, double x1, double y1);
void canvas_noclip(canvas *c);
void canvas_color(canvas *c, plot_rgb rgb, double alpha);
void canvas_fill_rect(canvas *c, double x0, double y0, double x1, double y1);
void canvas_stroke_rect(canvas *c, double x0, double y0, double x1, double y1, double width);
void canvas_segment(canvas *c, double x0, double y0, double x1, double y1, double width);
void canvas_disk(canvas *c, double x, double y, double r);
/* A polyline of n points (xy interleaved, output px); NaN points break it.
 * Round joins; round caps for solid lines, butt caps for dash pieces. */
void canvas_polyline(canvas *c, size_t n, const double *xy, double width, plot_line style);
void canvas_marker(canvas *c, double x, double y, plot_marker m, double size, double width);
/* Waits for GL and box-filters into `rgb` (width*height*3, top row first). */
void canvas_finish(canvas *c, unsigned char *rgb);

typedef struct font {
    FT_Library lib;
    FT_Face face;
    double size_pt; /* current size */
} font;

int font_open(font *f, core_error *err);
void font_close(font *f);
void font_size(font *f, double size_pt);
/* Ascent/descent (positive) and advance width of `text` at the current size, px. */
double font_ascent(const font *f);
double font_descent(const font *f);
double font_width(font *f, const char *text);
/* Draws `text` with its baseline origin at (x, y) output px onto `rgb`
 * (width x height RGB). rotate90: reads bottom to top, (x, y) is then the
 * left end of the baseline turned upward, i.e. the text runs toward -y. */
void font_draw(font *f, unsigned char *rgb, int width, int height, const char *text, double x,
               double y, plot_rgb color, int rotate90);

/* ---- figures' internals (figure.c, figure_legend.c) --------------------- */

#define FIGURE_MAX_TICKS 24

/* One series, its points copied. */
typedef struct figure_series {
    size_t n;
    double *x, *y;
    char *label;
    plot_style style;
} figure_series;

struct plot_panel {
    char *title, *xlabel, *ylabel;
    int fixed_x, fixed_y;
    double xlim[2], ylim[2];
    int equal, grid;
    plot_legend_loc legend;
    size_t n_series, cap_series;
    figure_series *series;

    /* layout, output px and data units */
    double ax0, ay0, ax1, ay1;    /* axes rectangle */
    double x0, x1, y0, y1;        /* view limits */
    int nxt, nyt;
    double xt[FIGURE_MAX_TICKS], yt[FIGURE_MAX_TICKS];
    double xstep, ystep;
    double ytick_w;               /* widest y tick label */
    int has_legend;
    double lg0, lgy0, lg1, lgy1;  /* legend box */
};

/* Text and tick sizes at the figure's fonts, px. */
typedef struct figure_metrics {
    double tick_len, pad, label_pad, title_pad, outer;
    double asc10, desc10, line10, asc12, desc12, line12;
} figure_metrics;

/* Data -> output px in a laid-out panel. */
static inline double figure_px_x(const plot_panel *p, double x)
{
    return p->ax0 + (x - p->x0) / (p->x1 - p->x0) * (p->ax1 - p->ax0);
}

static inline double figure_px_y(const plot_panel *p, double y)
{
    return p->ay1 - (y - p->y0) / (p->y1 - p->y0) * (p->ay1 - p->ay0);
}

/* A style's line width and marker size, px (its own, or matplotlib's default). */
static inline double figure_line_width(const plot_style *s)
{
    return s->line_width_px > 0 ? s->line_width_px : PLOT_PT(1.5);
}

static inline double figure_marker_size(const plot_style *s)
{
    return s->marker_size_px > 0 ? s->marker_size_px : PLOT_PT(6.0);
}

/* Puts the panel's legend (has_legend, lg0..lgy1) at its requested place,
 * or at the least covered of matplotlib's candidate places; returns how
 * much data it covers (points and segments under the box). */
size_t figure_legend_place(plot_panel *p, font *f, const figure_metrics *m);
/* The legend's box, edge and handles on the canvas; its labels onto the
 * final RGB image (width x height), as text goes after the downscale. */
void figure_legend_draw(canvas *c, const plot_panel *p, const figure_metrics *m);
void figure_legend_draw_labels(const plot_panel *p, font *f, const figure_metrics *m,
                               unsigned char *rgb, int width, int height);

#endif
