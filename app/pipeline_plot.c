/* pipeline_plot.c — the figures of `smalab run` (plot stage), from the
 * arrays the earlier stages left: OUT/plots/
 *   strain.png          linear: current input, measured vs model strain (Fig. 3.5-3.7)
 *   tip.png             beam: tip X, Y, end-effector error, configuration RMSE (Fig. 3.8-3.9)
 *   configurations.png  beam: rest and maximum-deformation shapes, markers vs model
 *                       (Fig. 2.7-2.10, 3.10)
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

int app_plot_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                 const app_modelled *md, core_error *err)
{
    char dir[4200], path[4300];
    if (app_path(dir, sizeof dir, out_dir, "plots", err) || core_mkdir_p(dir, err))
        return -1;
    if (md && md->is_linear)
        return app_path(path, sizeof path, dir, "strain.png", err) ||
                       plot_strain(path, rec, m, md, err)
                   ? -1
                   : 0;
    if (app_path(path, sizeof path, dir, "tip.png", err) || plot_tip(path, rec, m, md, err))
        return -1;
    if (md && (app_path(path, sizeof path, dir, "configurations.png", err) ||
               plot_configurations(path, rec, m, md, err)))
        return -1;
    return 0;
}
