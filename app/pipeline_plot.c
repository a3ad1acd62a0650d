/* pipeline_plot.c — the figures of `smalab run` (plot stage), from the
 * arrays the earlier stages left: OUT/plots/
 *   strain.png          linear: current input, measured vs model strain (Fig. 3.5-3.7)
 *   tip.png             beam: tip X, Y, end-effector error, configuration RMSE (Fig. 3.8-3.9)
 *   configurations.png  beam: rest and maximum-deformation shapes, markers vs model
 *                       (Fig. 2.7-2.10, 3.10)
 *   sma_state.png       both: the model's wire temperature and martensite fraction
 *   hysteresis.png      linear: strain against the model's wire temperature
 *   resistance.png      linear, when the log has voltages: V / I against the strain
 * and the caption report.md prints under each (app_plot_caption).
 */
#include "app.h"
#include "core.h"
#include "plot.h"
#include "score.h"
#include "tracking.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Column j of a frames x markers array. */
static double *marker_column(const double *a, size_t n_frames, size_t n_markers, size_t j)
{
    double *c = malloc((n_frames ? n_frames : 1) * sizeof *c);
    for (size_t k = 0; c && k < n_frames; k++)
        c[k] = a ? a[k * n_markers + j] : NAN;
    return c;
}

static int plot_tip(const char *path, const core_recording *rec, const app_measured *m,
                    const app_modelled *md, core_error *err)
{
    const core_marker_table *t = m->markers;
    size_t n = t->n_frames, nm = t->n_markers, tip = nm - 1;
    double *tx = marker_column(t->x_mm, n, nm, tip), *ty = marker_column(t->y_mm, n, nm, tip);
    double *mx = md ? marker_column(md->x_mm, n, nm, tip) : NULL;
    double *my = md ? marker_column(md->y_mm, n, nm, tip) : NULL;
    int rc = -1;
    if (!tx || !ty || (md && (!mx || !my)))
        core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    else
        rc = plot_fig_tip_errors(path, rec->name, n, t->time_s, tx, ty, mx, my,
                                 md && md->score ? md->score->end_effector_error_mm : NULL,
                                 md && md->score ? md->score->config_rmse_mm : NULL, err);
    free(tx);
    free(ty);
    free(mx);
    free(my);
    return rc;
}

static int plot_configurations(const char *path, const core_recording *rec,
                               const app_measured *m, const app_modelled *md, core_error *err)
{
    const core_marker_table *t = m->markers;
    size_t nm = t->n_markers;
    if (md->rest_frame == (size_t)-1)
        return 0; /* no complete frame: nothing to draw */
    size_t frames[2] = {md->rest_frame, md->max_frame};
    plot_shape tracked[2], model[2];
    for (int i = 0; i < 2; i++) {
        size_t k = frames[i];
        tracked[i] = (plot_shape){nm, t->x_mm + k * nm, t->y_mm + k * nm};
        int modelled = isfinite(md->x_mm[k * nm + nm - 1]);
        model[i] = (plot_shape){modelled ? nm : 0, md->x_mm + k * nm, md->y_mm + k * nm};
    }
    char title[512];
    snprintf(title, sizeof title, "%s: frames %zu and %zu", rec->name, frames[0], frames[1]);
    static const char *const labels[] = {"initial", "max. deformation"};
    return plot_fig_configurations(path, title, 2, tracked, model, labels, err);
}

static int plot_strain(const char *path, const core_recording *rec, const app_measured *m,
                       const app_modelled *md, core_error *err)
{
    const double *t = m->markers->time_s;
    size_t n = m->n_frames;
    plot_trace current = {n, t, m->current_A};
    plot_trace measured = {n, t, md->measured_strain};
    plot_trace model = {n, t, md->strain};
    return plot_fig_linear_strain(path, rec->name, &current, &measured, &model, err);
}

static int plot_sma_state(const char *path, const core_recording *rec, const app_measured *m,
                          const app_modelled *md, core_error *err)
{
    const double *t = m->markers->time_s;
    plot_trace T = {m->n_frames, t, md->temperature_C};
    plot_trace xi = {m->n_frames, t, md->martensite_fraction};
    return plot_fig_sma_state(path, rec->name, &T, &xi, err);
}

static int plot_hysteresis(const char *path, const core_recording *rec, const app_modelled *md,
                           core_error *err)
{
    char title[320];
    snprintf(title, sizeof title, "%s: hysteresis", rec->name);
    return plot_fig_hysteresis(path, title, md->n_frames, md->temperature_C,
                               md->measured_strain, md->strain, err);
}

/* The voltage resistance.png divides by the current: the one named "total",
 * else the first; -1 when the log has none. */
static int resistance_voltage(const core_recording *rec, const app_measured *m)
{
    if (!m->n_voltages || !m->voltages_V)
        return -1;
    for (size_t v = 0; v < m->n_voltages && v < rec->n_voltages; v++)
        if (!strcmp(rec->voltages[v].label, "total"))
            return (int)v;
    return 0;
}

/* Below this current V / I says more about the logger's offset than the wire. */
#define RESISTANCE_MIN_CURRENT_A 5e-3

static int plot_resistance(const char *path, const core_recording *rec, const app_measured *m,
                           const app_modelled *md, int v, core_error *err)
{
    size_t n = m->n_frames;
    double *R = malloc((n ? n : 1) * sizeof *R);
    if (!R)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t k = 0; k < n; k++) {
        double I = m->current_A[k];
        R[k] = I >= RESISTANCE_MIN_CURRENT_A ? m->voltages_V[k * m->n_voltages + (size_t)v] / I
                                             : NAN;
    }
    char title[320], label[128];
    snprintf(title, sizeof title, "%s: resistance", rec->name);
    snprintf(label, sizeof label, "%s / current_A (measured)", rec->voltages[v].label);
    int rc = plot_fig_resistance_strain(path, title, n, md->measured_strain, R, label, err);
    free(R);
    return rc;
}

static int plot_linear(const char *dir, const core_recording *rec, const app_measured *m,
                       const app_modelled *md, core_error *err)
{
    char path[4300];
    int v = resistance_voltage(rec, m);
    return app_path(path, sizeof path, dir, "strain.png", err) ||
                   plot_strain(path, rec, m, md, err) ||
                   app_path(path, sizeof path, dir, "sma_state.png", err) ||
                   plot_sma_state(path, rec, m, md, err) ||
                   app_path(path, sizeof path, dir, "hysteresis.png", err) ||
                   plot_hysteresis(path, rec, md, err) ||
                   (v >= 0 && (app_path(path, sizeof path, dir, "resistance.png", err) ||
                               plot_resistance(path, rec, m, md, v, err)))
               ? -1
               : 0;
}

int app_plot_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                 const app_modelled *md, core_error *err)
{
    char dir[4200], path[4300];
    if (app_path(dir, sizeof dir, out_dir, "plots", err) || core_mkdir_p(dir, err))
        return -1;
    if (md && md->is_linear)
        return plot_linear(dir, rec, m, md, err);
    if (app_path(path, sizeof path, dir, "tip.png", err) || plot_tip(path, rec, m, md, err))
        return -1;
    if (md && (app_path(path, sizeof path, dir, "configurations.png", err) ||
               plot_configurations(path, rec, m, md, err) ||
               app_path(path, sizeof path, dir, "sma_state.png", err) ||
               plot_sma_state(path, rec, m, md, err)))
        return -1;
    return 0;
}

/* What each figure plots, by file and column (report.md prints it under the
 * figure; docs/outputs.md lists the same). */
static const char *const CAPTIONS[][2] = {
    {"strain.png", "current input and wire strain against time. Top: signals.csv `current_A` "
                   "(drawn in mA) against `time_s`. Bottom: model.csv `strain` (model, dashed) "
                   "and the tracked strain (the span of the two end markers in markers.csv "
                   "`x_mm`, `y_mm`, docs/outputs.md; measured, solid), in %, against `time_s`."},
    {"sma_state.png", "the model's SMA wire against time: sma_state.csv `temperature_C` (°C, top) "
                      "and `martensite_fraction` (ξ, bottom) against `time_s` (the first wire "
                      "group of a per-segment series)."},
    {"hysteresis.png", "hysteresis loop: strain (%) against the model's wire temperature "
                       "(sma_state.csv `temperature_C`, °C) at the same frames, in time order; "
                       "model: model.csv `strain` (dashed); measured: the tracked strain "
                       "(solid)."},
    {"resistance.png", "resistance against the tracked strain: signals.csv's voltage named "
                       "`total` (else its first voltage column) divided by `current_A`, Ω, at "
                       "frames with at least 5 mA, against the tracked strain (%)."},
    {"tip.png", "tip X and Y against `time_s`: markers.csv `x_mm`, `y_mm` of the last marker "
                "(tracked, solid) and model.csv `x_mm`, `y_mm` of the last marker (model, "
                "dashed); bottom: errors.csv `end_effector_error_mm` and `config_rmse_mm` (mm)."},
    {"configurations.png", "the rest frame and the frame of maximum deformation (frame numbers "
                           "in the title), beam frame in mm: markers.csv `x_mm`, `y_mm` "
                           "(tracked, markers) and model.csv `x_mm`, `y_mm` (model, lines)."},
    {"sensing.png", "sensing.csv `tip_x_mm`, `tip_y_mm`, `tip_angle_deg` (predicted from the "
                    "voltages, dashed) and the tracked tip from markers.csv (solid) against "
                    "`time_s`."},
};

const char *app_plot_caption(const char *png_name)
{
    for (size_t i = 0; i < sizeof CAPTIONS / sizeof *CAPTIONS; i++)
        if (!strcmp(png_name, CAPTIONS[i][0]))
            return CAPTIONS[i][1];
    return NULL;
}
