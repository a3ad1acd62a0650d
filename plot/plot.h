/* plot.h — smalab's figures, rendered off-screen (OSMesa, llvmpipe).
 *
 * A small figure library in the spirit of matplotlib's defaults, and on top
 * of it the seed's comparison figures as functions of plain arrays.
 *
 * Model
 *   figure  — an image of width x height pixels (100 dpi: 640 x 480 is
 *             matplotlib's 6.4 x 4.8 in default), split into a grid of
 *             rows x cols panels, with an optional title over all of them.
 *   panel   — one pair of axes: title, axis labels (give the unit:
 *             "time (s)"), limits (automatic: the data range plus a
 *             2 % (x) / 5 % (y) margin, as matplotlib) with "nice" tick
 *             values inside them, optional equal aspect, a legend.
 *   series  — a line and/or markers through (x, y) points; NaN points are
 *             skipped and break the line. Colours come from the Okabe–Ito
 *             palette, which stays distinct for colour-blind readers.
 *
 * Rendering: geometry through legacy OpenGL on an OSMesa context,
 * anti-aliased by 3x3 supersampling and a box downscale; text through
 * FreeType with DejaVu Sans located by fontconfig (10 pt ticks and labels,
 * 12 pt titles at 100 dpi, as matplotlib); PNG through libpng, written
 * atomically. Same input -> byte-identical PNG. No display is needed.
 *
 * Memory: plot_figure_create returns a figure owned by the caller and freed
 * with plot_figure_destroy; panels belong to their figure; series data and
 * strings are copied when added, so the caller's arrays may go away.
 * Threads: a figure (or overlay) must be used by one thread at a time;
 * different figures may be rendered in different threads.
 */
#ifndef SMALAB_PLOT_H
#define SMALAB_PLOT_H

#include <stddef.h>

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Colours, markers, line styles                                            */
/* ------------------------------------------------------------------------ */

typedef struct plot_rgb {
    unsigned char r, g, b;
} plot_rgb;

/* Okabe–Ito palette, in the order series use it. */
enum {
    PLOT_BLUE = 0,       /* #0072B2 */
    PLOT_VERMILLION = 1, /* #D55E00 */
    PLOT_GREEN = 2,      /* #009E73 (bluish green) */
    PLOT_ORANGE = 3,     /* #E69F00 */
    PLOT_PURPLE = 4,     /* #CC79A7 (reddish purple) */
    PLOT_SKY = 5,        /* #56B4E9 (sky blue) */
    PLOT_BLACK = 6,      /* #000000 */
    PLOT_YELLOW = 7,     /* #F0E442 (weak on white: last) */
    PLOT_PALETTE_SIZE = 8
};

/* Palette colour `index` (taken modulo PLOT_PALETTE_SIZE). */
plot_rgb plot_palette(int index);

typedef enum plot_marker {
    PLOT_MARKER_NONE = 0,
    PLOT_MARKER_CIRCLE,   /* open circle, "O" */
    PLOT_MARKER_X,        /* diagonal cross, "X" */
    PLOT_MARKER_DOT,      /* filled circle */
    PLOT_MARKER_SQUARE,   /* open square */
    PLOT_MARKER_PLUS,     /* upright cross */
    PLOT_MARKER_TRIANGLE  /* open triangle, apex up */
} plot_marker;

typedef enum plot_line {
    PLOT_LINE_NONE = 0,
    PLOT_LINE_SOLID,
    PLOT_LINE_DASHED, /* dashes 3.7 x width, gaps 1.6 x width (matplotlib's "--") */
    PLOT_LINE_DOTTED  /* dots 1 x width, gaps 1.65 x width */
} plot_line;

/* How a series is drawn. Widths and sizes are in output pixels. */
typedef struct plot_style {
    int color;            /* palette index (PLOT_BLUE...) */
    plot_line line;
    double line_width_px; /* 0: 2.1 px (1.5 pt, matplotlib's default) */
    plot_marker marker;
    double marker_size_px;/* 0: 8.3 px (6 pt) across */
} plot_style;

/* A solid line of palette colour `color`. */
plot_style plot_style_line(int color);
/* Markers only. */
plot_style plot_style_markers(int color, plot_marker marker);

/* ------------------------------------------------------------------------ */
/* Figures, panels, series                                                  */
/* ------------------------------------------------------------------------ */

typedef struct plot_figure plot_figure;
typedef struct plot_panel plot_panel;

typedef enum plot_legend_loc {
    PLOT_LEGEND_BEST = 0, /* the inside corner/edge covering the fewest data (default);
                             automatic y limits grow when every place covers data */
    PLOT_LEGEND_NONE,
    PLOT_LEGEND_UPPER_RIGHT,
    PLOT_LEGEND_UPPER_LEFT,
    PLOT_LEGEND_LOWER_LEFT,
    PLOT_LEGEND_LOWER_RIGHT
} plot_legend_loc;

/* A white figure of width x height px (each at least 64, at most 8192)
 * with rows x cols panels (row 0 at the top). NULL with `err` set on bad
 * sizes or allocation failure. */
plot_figure *plot_figure_create(int width_px, int height_px, int rows, int cols,
                                core_error *err);
void plot_figure_destroy(plot_figure *fig);

/* A title over all panels (copied; NULL removes it). */
int plot_figure_set_title(plot_figure *fig, const char *title);

/* The panel at (row, col), owned by the figure; NULL when out of range. */
plot_panel *plot_figure_panel(plot_figure *fig, int row, int col);

/* Panel texts (UTF-8, copied; NULL removes). Put the unit in the label. */
int plot_panel_set_title(plot_panel *p, const char *title);
int plot_panel_set_xlabel(plot_panel *p, const char *label);
int plot_panel_set_ylabel(plot_panel *p, const char *label);
/* Fixed limits (lo < hi). Without a call the limits are the data range of
 * all series plus a margin (2 % on x, 5 % on y; more on y when the legend
 * needs head room). Ticks always lie inside the limits. */
void plot_panel_set_xlim(plot_panel *p, double lo, double hi);
void plot_panel_set_ylim(plot_panel *p, double lo, double hi);
/* One mm on x is as long as one mm on y (configuration plots). */
void plot_panel_set_equal_aspect(plot_panel *p, int on);
void plot_panel_set_legend(plot_panel *p, plot_legend_loc loc);
/* Light grid lines at the ticks (on by default). */
void plot_panel_set_grid(plot_panel *p, int on);

/* Adds a series of n points (x[i], y[i]); `label` (copied, may be NULL)
 * appears in the legend. Returns 0, or -1 with `err` set. */
int plot_panel_add_series(plot_panel *p, size_t n, const double *x, const double *y,
                          const char *label, const plot_style *style, core_error *err);

/* Renders the figure (layout, ticks, legend, text). Called by
 * plot_figure_write_png when needed; call it yourself to get the pixels. */
int plot_figure_render(plot_figure *fig, core_error *err);
/* The rendered image: height rows of width RGB triples, top row first;
 * owned by the figure, valid until the figure changes or is destroyed.
 * NULL before rendering. */
const unsigned char *plot_figure_pixels(const plot_figure *fig, int *width_px, int *height_px);
/* Renders and writes an 8-bit RGB PNG atomically. */
int plot_figure_write_png(plot_figure *fig, const char *path, core_error *err);

/* ------------------------------------------------------------------------ */
/* Ticks                                                                    */
/* ------------------------------------------------------------------------ */

/* Nice tick values for [lo, hi]: multiples of a step 1, 2, 2.5 or 5 x 10^k,
 * the smallest such step giving at most `max_intervals` intervals.
 * expand != 0: the ticks enclose [lo, hi] (first <= lo, last >= hi:
 * 0..97.3 with 6 intervals -> 0, 20, ..., 100; for callers who want limits
 * at ticks); expand == 0: the ticks lie inside [lo, hi] (what panels use). Writes at most `capacity` values to `ticks` and returns
 * how many, or 0 for a non-finite or empty range. `step` (may be NULL)
 * receives the step. */
int plot_nice_ticks(double lo, double hi, int max_intervals, int expand, double *ticks,
                    int capacity, double *step);

/* Formats a tick value with as many decimals as `step` needs ("2.5",
 * "100"), a true minus sign (U+2212) for negatives, and no "-0".
 * `buf` must hold at least 48 bytes. Returns buf. */
char *plot_format_tick(char *buf, double value, double step);

/* ------------------------------------------------------------------------ */
/* PNG                                                                      */
/* ------------------------------------------------------------------------ */

/* Writes width x height RGB (top row first) as an 8-bit PNG, atomically,
 * with no time stamp (same pixels -> same bytes). */
int plot_png_write_rgb(const char *path, const unsigned char *rgb, int width_px,
                       int height_px, core_error *err);
/* Reads a PNG as 8-bit RGB (alpha dropped, gray expanded). *rgb is malloc'd
 * and owned by the caller (free()). */
int plot_png_read_rgb(const char *path, unsigned char **rgb, int *width_px, int *height_px,
                      core_error *err);
/* The same from an open stream, errors naming `path` (fuzz_png reads
 * fmemopen'd bytes: no file system). */
int plot_png_read_rgb_stream(FILE *fp, const char *path, unsigned char **rgb, int *width_px,
                             int *height_px, core_error *err);

/* ------------------------------------------------------------------------ */
/* The seed's figures                                                       */
/* ------------------------------------------------------------------------ */

/* A sampled signal: n samples of `value` at times `time_s` (s); NaN values
 * are gaps. Arrays are the caller's. */
typedef struct plot_trace {
    size_t n;
    const double *time_s;
    const double *value;
} plot_trace;

/* A beam configuration in the beam frame: n points (x_mm[i], y_mm[i]), mm.
 * Arrays are the caller's. */
typedef struct plot_shape {
    size_t n;
    const double *x_mm;
    const double *y_mm;
} plot_shape;

/* Every figure function writes one PNG to `path` (atomically); `title`
 * (over all panels) may be NULL; a trace or shape with n == 0, or NULL, is
 * left out. Returns 0, or -1 with `err` naming the figure. */

/* Linear actuator (Fig. 3.5–3.7): two panels over time, 640 x 640 px.
 * Top: the current input (A, drawn in mA). Bottom: measured strain (black)
 * and model strain (vermillion, dashed), drawn in %. */
int plot_fig_linear_strain(const char *path, const char *title, const plot_trace *current_A,
                           const plot_trace *measured_strain, const plot_trace *model_strain,
                           core_error *err);

/* Unimorph tip and errors (Fig. 3.8–3.9): three panels over the same n
 * frames, 640 x 880 px: tip X, tip Y (tracked black vs model vermillion
 * dashed, mm), and the end-effector error (blue) and configuration RMSE
 * (orange, dashed), mm. Any of the model/error arrays may be NULL. */
int plot_fig_tip_errors(const char *path, const char *title, size_t n, const double *time_s,
                        const double *tracked_tip_x_mm, const double *tracked_tip_y_mm,
                        const double *model_tip_x_mm, const double *model_tip_y_mm,
                        const double *end_effector_error_mm, const double *config_rmse_mm,
                        core_error *err);

/* Configurations (Fig. 2.7–2.10, 3.10): for each of n_shapes
 * configurations (e.g. initial, maximum deformation), the tracked markers
 * as markers (O, X, square, triangle, ... in turn) and the model as a line of
 * the same colour; equal aspect, mm, 640 x 560 px. `labels[k]` names
 * configuration k in the legend ("initial", "max. deformation"); the legend
 * reads "<label>, tracked" and "<label>, model". model[k].n may be 0. */
int plot_fig_configurations(const char *path, const char *title, size_t n_shapes,
                            const plot_shape *tracked, const plot_shape *model,
                            const char *const *labels, core_error *err);

/* Self-sensing (sensing.csv vs markers): three panels over time, 640 x 880
 * px: tip x (mm), tip y (mm), tip angle (deg); tracked (black) vs predicted
 * from the voltages (blue, dashed). The predicted time base may differ
 * from the tracked one. */
int plot_fig_sensing(const char *path, const char *title, const plot_trace *tracked_x_mm,
                     const plot_trace *tracked_y_mm, const plot_trace *tracked_angle_deg,
                     const plot_trace *predicted_x_mm, const plot_trace *predicted_y_mm,
                     const plot_trace *predicted_angle_deg, core_error *err);

/* The SMA wire's model state over time (linear and beam runs): two panels,
 * 640 x 640 px: wire temperature (°C) and martensite fraction ξ (–), model
 * (vermillion, dashed). */
int plot_fig_sma_state(const char *path, const char *title, const plot_trace *temperature_C,
                       const plot_trace *martensite_fraction, core_error *err);
/* The hysteresis loop (linear actuator): strain (drawn in %) against the
 * model's wire temperature (°C) at the same n frames, in time order so the
 * heating and cooling branches show as a loop; measured black, model
 * vermillion dashed. 640 x 560 px. */
int plot_fig_hysteresis(const char *path, const char *title, size_t n, const double *temperature_C,
                        const double *measured_strain, const double *model_strain,
                        core_error *err);
/* Resistance (Ω, from the log's voltage over current) against the tracked
 * strain (drawn in %), n frames as black dots labelled `label`. 640 x 560. */
int plot_fig_resistance_strain(const char *path, const char *title, size_t n,
                               const double *strain, const double *resistance_ohm,
                               const char *label, core_error *err);
/* Campaign: a stem plot (a line from 0 to the value, a dot on top) of
 * n_values quantities (values[k][i], NaN: none) for each of n recordings at
 * x = 1..n (their # in campaign.csv), side by side in palette order, legend
 * labels[k]; y label `ylabel` with its unit. 720 x 480 px. */
int plot_fig_campaign_errors(const char *path, const char *title, size_t n,
                             const double *const *values, const char *const *labels,
                             size_t n_values, const char *ylabel, core_error *err);
/* One actuator's recordings in a campaign (arrays of n, the caller's). */
typedef struct plot_campaign_group {
    const char *name;
    size_t n;
    const double *peak_current_A;
    const double *tracked, *model; /* peak response, in the figure's unit; NaN: none */
} plot_campaign_group;
/* One panel of plot_fig_campaign_peaks: its groups (the caller's). */
typedef struct plot_campaign_panel {
    const char *title, *ylabel;
    const plot_campaign_group *groups;
    size_t n_groups;
} plot_campaign_panel;
/* Campaign: peak response against peak current (drawn in mA), one panel per
 * entry of `panels` side by side (560 x 560 px each), one colour per actuator
 * group (palette order), tracked as open circles and model as crosses. */
int plot_fig_campaign_peaks(const char *path, const char *title, const plot_campaign_panel *panels,
                            size_t n_panels, core_error *err);

/* ------------------------------------------------------------------------ */
/* Video overlay                                                            */
/* ------------------------------------------------------------------------ */

/* Draws tracked markers and the model beam over 8-bit gray video frames,
 * for an `--overlay` video. One overlay is created per video size and
 * reused for every frame. It runs inside the decoding pass, so it does not
 * use OSMesa: the shapes are rasterised directly with anti-aliased edges
 * (about 0.35 ms per 640 x 512 frame); pixels away from them keep the
 * video's gray value exactly. */
typedef struct plot_overlay plot_overlay;

plot_overlay *plot_overlay_create(int width_px, int height_px, core_error *err);
void plot_overlay_destroy(plot_overlay *ov);

/* `gray`: height rows of `stride` bytes (>= width). Markers: n_markers
 * image positions in px (origin at the centre of the top-left pixel; NaN =
 * not tracked), drawn as sky-blue open circles. Beam: n_beam points of the
 * model's centre line in image px, drawn as a vermillion line (n_beam may
 * be 0). `rgb_out`: width*height*3 bytes from the caller, top row first
 * (the layout OpenCV's BGR writer wants after a channel swap: R, G, B). */
int plot_overlay_draw(plot_overlay *ov, const unsigned char *gray, size_t stride,
                      size_t n_markers, const double *marker_x_px, const double *marker_y_px,
                      size_t n_beam, const double *beam_x_px, const double *beam_y_px,
                      unsigned char *rgb_out, core_error *err);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_PLOT_H */
