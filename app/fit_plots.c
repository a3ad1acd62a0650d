/* fit_plots.c — the figures of `smalab fit` (plot/'s figure API): the
 * tracked tip against the nominal and the fitted model, the fitted model's
 * residual over time, and the parameters' correlations. */
#include "app.h"
#include "core.h"
#include "fit.h"
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The tip (last marker) y of the tracked frames, of the nominal and of the
 * fitted model; a linear actuator: measured and model strain. */
typedef struct tip_traces {
    size_t n;
    double *t, *tracked, *nominal, *fitted, *residual;
} tip_traces;

static void traces_free(tip_traces *tt)
{
    free(tt->t), free(tt->tracked), free(tt->nominal), free(tt->fitted), free(tt->residual);
}

static int model_tip(const fit_recording *r, const fit_result *res, const double *values,
                     double *tip, double *measured, core_error *err)
{
    size_t nf = r->n_frames, nm = r->n_markers;
    int linear = r->actuator.type == CORE_ACTUATOR_LINEAR;
    double *buf = malloc(2 * nf * (linear ? 1 : nm) * sizeof *buf + 1);
    if (!buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    int rc = linear ? fit_model_frames(r, res->params, res->n_params, values, NULL, NULL, buf,
                                       buf + nf, err)
                    : fit_model_frames(r, res->params, res->n_params, values, buf, buf + nf * nm,
                                       NULL, NULL, err);
    for (size_t k = 0; !rc && k < nf; k++) {
        tip[k] = linear ? buf[k] : buf[nf * nm + k * nm + nm - 1];
        if (measured)
            measured[k] = linear ? buf[nf + k] : r->y_mm[k * nm + nm - 1];
    }
    free(buf);
    return rc;
}

static int tip_traces_of(const fit_recording *r, const fit_result *res, tip_traces *tt,
                         core_error *err)
{
    size_t n = r->n_frames;
    memset(tt, 0, sizeof *tt);
    tt->n = n;
    tt->t = malloc(n * sizeof *tt->t);
    tt->tracked = malloc(n * sizeof *tt->tracked);
    tt->nominal = malloc(n * sizeof *tt->nominal);
    tt->fitted = malloc(n * sizeof *tt->fitted);
    tt->residual = malloc(n * sizeof *tt->residual);
    if (!tt->t || !tt->tracked || !tt->nominal || !tt->fitted || !tt->residual)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    memcpy(tt->t, r->time_s, n * sizeof *tt->t);
    double *scratch = malloc(n * sizeof *scratch);
    int rc = !scratch || model_tip(r, res, NULL, tt->nominal, scratch, err) ||
             model_tip(r, res, res->value, tt->fitted, tt->tracked, err);
    free(scratch);
    for (size_t k = 0; !rc && k < n; k++)
        tt->residual[k] = tt->fitted[k] - tt->tracked[k];
    return rc ? -1 : 0;
}

/* The figures for the first fitted recording. */
static int tip_figures(const char *out_dir, const fit_recording *r, const fit_result *res,
                       core_error *err)
{
    tip_traces tt;
    int linear = r->actuator.type == CORE_ACTUATOR_LINEAR, rc = tip_traces_of(r, res, &tt, err);
    const char *unit = linear ? "strain" : "tip y (mm)";
    plot_figure *fig = rc ? NULL : plot_figure_create(900, 560, 1, 1, err);
    plot_style tracked = plot_style_line(PLOT_BLACK), nominal = plot_style_line(PLOT_SKY),
               fitted = plot_style_line(PLOT_VERMILLION);
    nominal.line = PLOT_LINE_DOTTED;
    fitted.line = PLOT_LINE_DASHED;
    char title[512], path[4200];
    snprintf(title, sizeof title, "%s: tracked vs nominal vs fitted", r->name);
    if (fig) {
        plot_panel *p = plot_figure_panel(fig, 0, 0);
        plot_panel_set_title(p, title);
        plot_panel_set_xlabel(p, "time (s)");
        plot_panel_set_ylabel(p, unit);
        snprintf(path, sizeof path, "%s/plots/fit_tip.png", out_dir);
        rc = plot_panel_add_series(p, tt.n, tt.t, tt.tracked, "tracked", &tracked, err) ||
             plot_panel_add_series(p, tt.n, tt.t, tt.nominal, "nominal model", &nominal, err) ||
             plot_panel_add_series(p, tt.n, tt.t, tt.fitted, "fitted model", &fitted, err) ||
             plot_figure_write_png(fig, path, err);
        plot_figure_destroy(fig);
    }
    fig = rc ? NULL : plot_figure_create(900, 420, 1, 1, err);
    if (fig) {
        plot_panel *p = plot_figure_panel(fig, 0, 0);
        snprintf(title, sizeof title, "%s: fitted model - tracked", r->name);
        plot_panel_set_title(p, title);
        plot_panel_set_xlabel(p, "time (s)");
        plot_panel_set_ylabel(p, linear ? "strain residual" : "tip y residual (mm)");
        plot_style st = plot_style_line(PLOT_BLUE);
        snprintf(path, sizeof path, "%s/plots/fit_residuals.png", out_dir);
        rc = plot_panel_add_series(p, tt.n, tt.t, tt.residual, "residual", &st, err) ||
             plot_figure_write_png(fig, path, err);
        plot_figure_destroy(fig);
    }
    traces_free(&tt);
    return rc || !fig ? -1 : 0;
}

/* Each parameter pair's correlation as a point (pair index, r), with the
 * ±0.95 lines past which a pair is not separately determined. */
static int correlation_figure(const char *out_dir, const fit_result *res, core_error *err)
{
    size_t n = res->n_params, n_pairs = n * (n - 1) / 2;
    if (n_pairs == 0)
        return 0;
    double x[FIT_MAX_PARAMS * FIT_MAX_PARAMS], y[FIT_MAX_PARAMS * FIT_MAX_PARAMS];
    double lx[2] = {0.5, (double)n_pairs + 0.5}, hi[2] = {0.95, 0.95}, lo[2] = {-0.95, -0.95};
    plot_figure *fig = plot_figure_create(900, 480, 1, 1, err);
    if (!fig)
        return -1;
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    char title[1024] = "parameter correlations:";
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        for (size_t j = i + 1; j < n; j++, k++) {
            x[k] = (double)k + 1;
            y[k] = res->corr[i][j];
            size_t used = strlen(title);
            snprintf(title + used, sizeof title - used, " %zu=%s/%s", k + 1,
                     res->params[i].def->name, res->params[j].def->name);
        }
    plot_panel_set_title(p, title);
    plot_panel_set_xlabel(p, "parameter pair");
    plot_panel_set_ylabel(p, "correlation");
    plot_panel_set_ylim(p, -1.05, 1.05);
    plot_panel_set_xlim(p, lx[0], lx[1]);
    plot_style pts = plot_style_markers(PLOT_BLUE, PLOT_MARKER_DOT);
    plot_style limit = plot_style_line(PLOT_VERMILLION);
    limit.line = PLOT_LINE_DASHED;
    char path[4200];
    snprintf(path, sizeof path, "%s/plots/fit_correlation.png", out_dir);
    int rc = plot_panel_add_series(p, k, x, y, "r", &pts, err) ||
             plot_panel_add_series(p, 2, lx, hi, "|r| = 0.95", &limit, err) ||
             plot_panel_add_series(p, 2, lx, lo, NULL, &limit, err) ||
             plot_figure_write_png(fig, path, err);
    plot_figure_destroy(fig);
    return rc ? -1 : 0;
}

int app_fit_plots(const char *out_dir, const struct fit_recording *recs, size_t n_recs,
                  const struct fit_result *res, core_error *err)
{
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/plots", out_dir);
    if (core_mkdir_p(dir, err))
        return -1;
    if (n_recs && tip_figures(out_dir, &recs[0], res, err))
        return -1;
    return correlation_figure(out_dir, res, err);
}
