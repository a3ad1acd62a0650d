/* pipeline_sensing.c — the self-sensing stage of `smalab run` (when the
 * manifest names a trained `sensing_model`) and its figure.
 *
 * The prediction reads only OUT/signals.csv (the voltages), never the
 * video: what a lab would have without a camera. The figure compares it
 * with the tracked tip.
 */
#include "app.h"
#include "core.h"
#include "plot.h"
#include "sensing.h"

#include <math.h>
#include <stdlib.h>

int app_sensing_run(const core_recording *rec, const char *out_dir, double *flagged_share,
                    core_error *err)
{
    char signals[4200], sensing[4200];
    if (app_path(signals, sizeof signals, out_dir, "signals.csv", err) ||
        app_path(sensing, sizeof sensing, out_dir, "sensing.csv", err))
        return -1;
    if (sensing_predict_file(rec->sensing_model_path, signals, sensing, flagged_share, err)) {
        core_error_prefix(err, "sensing model %s: ", rec->sensing_model_path);
        return -1;
    }
    return 0;
}

static const char *type_name(core_actuator_type t)
{
    return t == CORE_ACTUATOR_LINEAR ? "linear" : t == CORE_ACTUATOR_UNIMORPH ? "unimorph" : "series";
}

int app_sensing_check(const char *model_path, const core_recording *rec, core_error *err)
{
    sensing_model *m = sensing_model_load(model_path, err);
    if (!m)
        return -1;
    const core_actuator *a = sensing_model_actuator(m);
    int rc = 0;
    if (a && a->type != rec->actuator.type)
        rc = core_error_set(err, CORE_EXIT_USAGE,
                            "%s: the hybrid sensing model %s: its feature model:* needs a %s "
                            "actuator, the recording's is %s", rec->manifest_path, model_path,
                            type_name(a->type), type_name(rec->actuator.type));
    sensing_model_destroy(m);
    return rc;
}

/* The tracked tip (last marker) and tip angle (direction of the last two
 * markers, degrees), as sensing defines its targets. */
static int tracked_tip(const core_marker_table *t, double **x, double **y, double **angle)
{
    size_t n = t->n_frames, nm = t->n_markers;
    *x = malloc((n + 1) * sizeof **x);
    *y = malloc((n + 1) * sizeof **y);
    *angle = malloc((n + 1) * sizeof **angle);
    if (!*x || !*y || !*angle)
        return -1;
    for (size_t k = 0; k < n; k++) {
        const double *xs = t->x_mm + k * nm, *ys = t->y_mm + k * nm;
        (*x)[k] = xs[nm - 1];
        (*y)[k] = ys[nm - 1];
        (*angle)[k] = nm < 2 ? NAN
                             : atan2(ys[nm - 1] - ys[nm - 2], xs[nm - 1] - xs[nm - 2]) * 180.0 / M_PI;
    }
    return 0;
}

int app_plot_sensing(const core_recording *rec, const char *out_dir, const app_measured *m,
                     core_error *err)
{
    char path[4200];
    if (app_path(path, sizeof path, out_dir, "sensing.csv", err))
        return -1;
    sensing_table pred;
    if (sensing_table_read(path, &pred, err))
        return -1;
    long ct = sensing_table_column(&pred, "time_s"), cx = sensing_table_column(&pred, "tip_x_mm");
    long cy = sensing_table_column(&pred, "tip_y_mm"), ca = sensing_table_column(&pred, "tip_angle_deg");
    double *tx = NULL, *ty = NULL, *ta = NULL, *col[4] = {NULL, NULL, NULL, NULL};
    int rc = -1;
    if (ct < 0 || cx < 0 || cy < 0 || ca < 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: expected time_s, tip_x_mm, tip_y_mm, "
                       "tip_angle_deg columns", path);
        goto done;
    }
    long cols[4] = {ct, cx, cy, ca};
    for (int c = 0; c < 4; c++) {
        col[c] = malloc((pred.n_rows + 1) * sizeof *col[c]);
        for (size_t i = 0; col[c] && i < pred.n_rows; i++)
            col[c][i] = pred.values[i * pred.n_cols + (size_t)cols[c]];
    }
    if (!col[0] || !col[1] || !col[2] || !col[3] || tracked_tip(m->markers, &tx, &ty, &ta)) {
        core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        goto done;
    }
    const double *t = m->markers->time_s;
    size_t n = m->n_frames;
    plot_trace trx = {n, t, tx}, try_ = {n, t, ty}, tra = {n, t, ta};
    plot_trace px = {pred.n_rows, col[0], col[1]}, py = {pred.n_rows, col[0], col[2]};
    plot_trace pa = {pred.n_rows, col[0], col[3]};
    if (app_path(path, sizeof path, out_dir, "plots/sensing.png", err) == 0)
        rc = plot_fig_sensing(path, rec->name, &trx, &try_, &tra, &px, &py, &pa, err);
done:
    for (int c = 0; c < 4; c++)
        free(col[c]);
    free(tx);
    free(ty);
    free(ta);
    sensing_table_free(&pred);
    return rc;
}
