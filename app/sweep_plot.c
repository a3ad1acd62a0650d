/* sweep_plot.c — the figure of `smalab simulate --sweep` (in the commands
 * module: it needs plot/'s OSMesa). */
#include "app.h"
#include "plot.h"

int app_sweep_png(const char *path, const char *title, const app_sweep_curve *curves, size_t n,
                  core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 560, 1, 1, err);
    if (!fig)
        return -1;
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    int rc = plot_figure_set_title(fig, title) || plot_panel_set_xlabel(p, "x (mm)") ||
             plot_panel_set_ylabel(p, "y (mm)");
    plot_panel_set_equal_aspect(p, 1);
    if (n > 12)
        plot_panel_set_legend(p, PLOT_LEGEND_NONE);
    for (size_t i = 0; i < n && !rc; i++) {
        plot_style st = plot_style_line((int)i);
        rc = plot_panel_add_series(p, curves[i].n_points, curves[i].x_mm, curves[i].y_mm,
                                   curves[i].label, &st, err);
    }
    if (!rc)
        rc = plot_figure_write_png(fig, path, err);
    plot_figure_destroy(fig);
    return rc ? -1 : 0;
}
