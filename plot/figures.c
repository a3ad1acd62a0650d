/* figures.c — the seed's comparison figures (ch. 2 and 3) from plain arrays.
 *
 * Convention in every figure: measurement black and solid, model (or
 * prediction) coloured and dashed, so that the pairs stay apart in gray
 * print and for colour-blind readers.
 */
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static const plot_style measured_style = {PLOT_BLACK, PLOT_LINE_SOLID, 0, PLOT_MARKER_NONE, 0};
static const plot_style model_style = {PLOT_VERMILLION, PLOT_LINE_DASHED, 0, PLOT_MARKER_NONE, 0};

/* Adds value * scale against time; arrays of n == 0 (or NULL) are skipped. */
static int add_scaled(plot_panel *p, size_t n, const double *t, const double *v, double scale,
                      const char *label, const plot_style *style, core_error *err)
{
    if (n == 0 || !t || !v)
        return 0;
    double *y = malloc(n * sizeof *y);
    if (!y)
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
    for (size_t i = 0; i < n; i++)
        y[i] = v[i] * scale;
    int rc = plot_panel_add_series(p, n, t, y, label, style, err);
    free(y);
    return rc;
}

static int add_trace(plot_panel *p, const plot_trace *tr, double scale, const char *label,
                     const plot_style *style, core_error *err)
{
    return tr ? add_scaled(p, tr->n, tr->time_s, tr->value, scale, label, style, err) : 0;
}

static int set_labels(plot_panel *p, const char *title, const char *xlabel, const char *ylabel)
{
    return plot_panel_set_title(p, title) | plot_panel_set_xlabel(p, xlabel) |
           plot_panel_set_ylabel(p, ylabel);
}

/* Writes the figure and frees it, whatever happened before. */
static int finish(plot_figure *fig, int failed, const char *path, core_error *err)
{
    if (failed && err && err->status == 0)
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory building the figure", path);
    int rc = failed ? -1 : plot_figure_write_png(fig, path, err);
    if (rc)
        core_error_prefix(err, "figure %s: ", path);
    plot_figure_destroy(fig);
    return rc;
}

int plot_fig_linear_strain(const char *path, const char *title, const plot_trace *current_A,
                           const plot_trace *measured_strain, const plot_trace *model_strain,
                           core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 640, 2, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *top = plot_figure_panel(fig, 0, 0), *bottom = plot_figure_panel(fig, 1, 0);
    failed |= set_labels(top, "Current input", NULL, "current (mA)");
    plot_style current_style = plot_style_line(PLOT_BLUE);
    failed |= add_trace(top, current_A, 1e3, NULL, &current_style, err);
    failed |= set_labels(bottom, "Strain", "time (s)", "strain (%)");
    failed |= add_trace(bottom, measured_strain, 100.0, "measured", &measured_style, err);
    failed |= add_trace(bottom, model_strain, 100.0, "model", &model_style, err);
    return finish(fig, failed, path, err);
}

int plot_fig_tip_errors(const char *path, const char *title, size_t n, const double *time_s,
                        const double *tracked_tip_x_mm, const double *tracked_tip_y_mm,
                        const double *model_tip_x_mm, const double *model_tip_y_mm,
                        const double *end_effector_error_mm, const double *config_rmse_mm,
                        core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 880, 3, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *px = plot_figure_panel(fig, 0, 0), *py = plot_figure_panel(fig, 1, 0),
               *pe = plot_figure_panel(fig, 2, 0);
    failed |= set_labels(px, "Tip X", NULL, "tip x (mm)");
    failed |= add_scaled(px, n, time_s, tracked_tip_x_mm, 1, "tracked", &measured_style, err);
    failed |= add_scaled(px, n, time_s, model_tip_x_mm, 1, "model", &model_style, err);
    failed |= set_labels(py, "Tip Y", NULL, "tip y (mm)");
    failed |= add_scaled(py, n, time_s, tracked_tip_y_mm, 1, "tracked", &measured_style, err);
    failed |= add_scaled(py, n, time_s, model_tip_y_mm, 1, "model", &model_style, err);
    failed |= set_labels(pe, "Model error", "time (s)", "error (mm)");
    plot_style eee = plot_style_line(PLOT_BLUE);
    plot_style cfg = {PLOT_ORANGE, PLOT_LINE_DASHED, 0, PLOT_MARKER_NONE, 0};
    failed |= add_scaled(pe, n, time_s, end_effector_error_mm, 1, "end-effector error", &eee,
                         err);
    failed |= add_scaled(pe, n, time_s, config_rmse_mm, 1, "configuration RMSE", &cfg, err);
    return finish(fig, failed, path, err);
}

int plot_fig_configurations(const char *path, const char *title, size_t n_shapes,
                            const plot_shape *tracked, const plot_shape *model,
                            const char *const *labels, core_error *err)
{
    static const plot_marker markers[] = {PLOT_MARKER_CIRCLE, PLOT_MARKER_X, PLOT_MARKER_SQUARE,
                                          PLOT_MARKER_TRIANGLE, PLOT_MARKER_PLUS};
    plot_figure *fig = plot_figure_create(640, 560, 1, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    failed |= set_labels(p, NULL, "x (mm)", "y (mm)");
    plot_panel_set_equal_aspect(p, 1);
    char label[256];
    for (size_t k = 0; k < n_shapes && !failed; k++) {
        const char *name = labels && labels[k] ? labels[k] : "configuration";
        int color = (int)k;
        plot_style line = plot_style_line(color);
        plot_style dots = plot_style_markers(color, markers[k % 5]);
        dots.marker_size_px = 10;
        if (model && model[k].n) {
            snprintf(label, sizeof label, "%s, model", name);
            failed |= plot_panel_add_series(p, model[k].n, model[k].x_mm, model[k].y_mm, label,
                                            &line, err);
        }
        if (tracked && tracked[k].n) {
            snprintf(label, sizeof label, "%s, tracked", name);
            failed |= plot_panel_add_series(p, tracked[k].n, tracked[k].x_mm, tracked[k].y_mm,
                                            label, &dots, err);
        }
    }
    return finish(fig, failed, path, err);
}

int plot_fig_sensing(const char *path, const char *title, const plot_trace *tracked_x_mm,
                     const plot_trace *tracked_y_mm, const plot_trace *tracked_angle_deg,
                     const plot_trace *predicted_x_mm, const plot_trace *predicted_y_mm,
                     const plot_trace *predicted_angle_deg, core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 880, 3, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    const plot_trace *tracked[3] = {tracked_x_mm, tracked_y_mm, tracked_angle_deg};
    const plot_trace *predicted[3] = {predicted_x_mm, predicted_y_mm, predicted_angle_deg};
    static const char *const titles[3] = {"Tip x", "Tip y", "Tip angle"};
    static const char *const ylabels[3] = {"tip x (mm)", "tip y (mm)", "tip angle (deg)"};
    plot_style predicted_style = {PLOT_BLUE, PLOT_LINE_DASHED, 0, PLOT_MARKER_NONE, 0};
    for (int i = 0; i < 3; i++) {
        plot_panel *p = plot_figure_panel(fig, i, 0);
        failed |= set_labels(p, titles[i], i == 2 ? "time (s)" : NULL, ylabels[i]);
        failed |= add_trace(p, tracked[i], 1, "tracked", &measured_style, err);
        failed |= add_trace(p, predicted[i], 1, "predicted from voltages", &predicted_style, err);
    }
    return finish(fig, failed, path, err);
}

int plot_fig_sma_state(const char *path, const char *title, const plot_trace *temperature_C,
                       const plot_trace *martensite_fraction, core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 640, 2, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *top = plot_figure_panel(fig, 0, 0), *bottom = plot_figure_panel(fig, 1, 0);
    plot_panel_set_legend(top, PLOT_LEGEND_NONE);
    plot_panel_set_legend(bottom, PLOT_LEGEND_NONE);
    failed |= set_labels(top, "Wire temperature (model)", NULL, "temperature (°C)");
    failed |= add_trace(top, temperature_C, 1, NULL, &model_style, err);
    failed |= set_labels(bottom, "Martensite fraction (model)", "time (s)",
                         "martensite fraction ξ (–)");
    failed |= add_trace(bottom, martensite_fraction, 1, NULL, &model_style, err);
    return finish(fig, failed, path, err);
}

int plot_fig_hysteresis(const char *path, const char *title, size_t n, const double *temperature_C,
                        const double *measured_strain, const double *model_strain,
                        core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 560, 1, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    failed |= set_labels(p, NULL, "model wire temperature (°C)", "strain (%)");
    failed |= add_scaled(p, n, temperature_C, measured_strain, 100.0, "measured",
                         &measured_style, err);
    failed |= add_scaled(p, n, temperature_C, model_strain, 100.0, "model", &model_style, err);
    return finish(fig, failed, path, err);
}

int plot_fig_resistance_strain(const char *path, const char *title, size_t n,
                               const double *strain, const double *resistance_ohm,
                               const char *label, core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 560, 1, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    failed |= set_labels(p, NULL, "tracked strain (%)", "resistance (Ω)");
    double *x = malloc((n ? n : 1) * sizeof *x);
    failed |= !x;
    for (size_t i = 0; x && i < n; i++)
        x[i] = strain[i] * 100.0;
    plot_style dots = plot_style_markers(PLOT_BLACK, PLOT_MARKER_DOT);
    dots.marker_size_px = 4;
    if (x)
        failed |= plot_panel_add_series(p, n, x, resistance_ohm, label, &dots, err);
    free(x);
    return finish(fig, failed, path, err);
}

int plot_fig_campaign_errors(const char *path, const char *title, size_t n,
                             const double *const *values, const char *const *labels,
                             size_t n_values, const char *ylabel, core_error *err)
{
    plot_figure *fig = plot_figure_create(720, 480, 1, 1, err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    failed |= set_labels(p, NULL, "recording (# in campaign.csv)", ylabel);
    plot_panel_set_xlim(p, 0.4, (double)n + 0.6);
    /* a stem (matplotlib's stem plot) of value v at x = i + 1 (+ an offset per kind):
     * the segment (x, 0)-(x, v), NaN between stems, and a dot at its top */
    double *x = malloc(3 * (n ? n : 1) * sizeof *x), *y = malloc(3 * (n ? n : 1) * sizeof *y);
    failed |= !x || !y;
    double width = 0.6 / (double)(n_values ? n_values : 1);
    for (size_t k = 0; k < n_values && !failed; k++) {
        for (size_t i = 0; i < n; i++) {
            double xc = (double)(i + 1) - 0.3 + width * ((double)k + 0.5);
            x[3 * i] = x[3 * i + 1] = xc;
            x[3 * i + 2] = NAN;
            y[3 * i] = 0.0;
            y[3 * i + 1] = values[k][i];
            y[3 * i + 2] = NAN;
        }
        plot_style stem = plot_style_line((int)k);
        plot_style top = plot_style_markers((int)k, PLOT_MARKER_DOT);
        top.marker_size_px = 10;
        failed |= plot_panel_add_series(p, 3 * n, x, y, NULL, &stem, err);
        for (size_t i = 0; i < n; i++)
            x[i] = x[3 * i], y[i] = y[3 * i + 1];
        failed |= plot_panel_add_series(p, n, x, y, labels[k], &top, err);
    }
    free(x);
    free(y);
    return finish(fig, failed, path, err);
}

int plot_fig_campaign_peaks(const char *path, const char *title, const plot_campaign_panel *panels,
                            size_t n_panels, core_error *err)
{
    plot_figure *fig = plot_figure_create(560 * (int)(n_panels ? n_panels : 1), 560, 1,
                                          (int)(n_panels ? n_panels : 1), err);
    if (!fig)
        return -1;
    int failed = plot_figure_set_title(fig, title);
    char label[320];
    for (size_t q = 0; q < n_panels && !failed; q++) {
        plot_panel *p = plot_figure_panel(fig, 0, (int)q);
        const plot_campaign_panel *pp = &panels[q];
        failed |= set_labels(p, pp->title, "peak current (mA)", pp->ylabel);
        for (size_t k = 0; k < pp->n_groups && !failed; k++) {
            const plot_campaign_group *g = &pp->groups[k];
            double *mA = malloc((g->n ? g->n : 1) * sizeof *mA);
            if (!mA) {
                failed = 1;
                break;
            }
            for (size_t i = 0; i < g->n; i++)
                mA[i] = g->peak_current_A[i] * 1e3;
            plot_style tracked = plot_style_markers((int)k, PLOT_MARKER_CIRCLE);
            plot_style model = plot_style_markers((int)k, PLOT_MARKER_X);
            tracked.marker_size_px = model.marker_size_px = 11;
            snprintf(label, sizeof label, "%s, tracked", g->name);
            failed |= plot_panel_add_series(p, g->n, mA, g->tracked, label, &tracked, err);
            snprintf(label, sizeof label, "%s, model", g->name);
            failed |= plot_panel_add_series(p, g->n, mA, g->model, label, &model, err);
            free(mA);
        }
    }
    return finish(fig, failed, path, err);
}
