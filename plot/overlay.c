/* overlay.c — tracked markers and the model beam drawn over video frames. */
#include "plot_internal.h"

#include <math.h>
#include <stdlib.h>

/* 2x2 supersampling: enough for clean circles at video size, and a frame's
 * pixels come back unchanged (a gray pixel drawn as 2x2 equal samples). */
#define OVERLAY_SUPERSAMPLE 2

struct plot_overlay {
    canvas c;
};

plot_overlay *plot_overlay_create(int width_px, int height_px, core_error *err)
{
    if (width_px < 1 || height_px < 1 || width_px > 8192 || height_px > 8192) {
        core_error_set(err, CORE_EXIT_FAILURE, "plot: bad overlay size %dx%d px", width_px,
                       height_px);
        return NULL;
    }
    plot_overlay *ov = calloc(1, sizeof *ov);
    if (!ov) {
        core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        return NULL;
    }
    if (canvas_init(&ov->c, width_px, height_px, OVERLAY_SUPERSAMPLE, err)) {
        free(ov);
        return NULL;
    }
    return ov;
}

void plot_overlay_destroy(plot_overlay *ov)
{
    if (!ov)
        return;
    canvas_free(&ov->c);
    free(ov);
}

int plot_overlay_draw(plot_overlay *ov, const unsigned char *gray, size_t stride,
                      size_t n_markers, const double *marker_x_px, const double *marker_y_px,
                      size_t n_beam, const double *beam_x_px, const double *beam_y_px,
                      unsigned char *rgb_out, core_error *err)
{
    canvas *c = &ov->c;
    if (stride < (size_t)c->width)
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: overlay stride %zu < width %d",
                              stride, c->width);
    plot_rgb black = {0, 0, 0};
    if (canvas_begin(c, black, err))
        return -1;
    canvas_gray_image(c, gray, stride);
    /* Image px coordinates have their origin at the centre of the top-left
     * pixel; canvas coordinates at its corner. */
    if (n_beam >= 2) {
        double *xy = malloc(n_beam * 2 * sizeof *xy);
        if (!xy)
            return core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        for (size_t i = 0; i < n_beam; i++) {
            xy[2 * i] = beam_x_px[i] + 0.5;
            xy[2 * i + 1] = beam_y_px[i] + 0.5;
        }
        canvas_color(plot_palette(PLOT_VERMILLION), 1.0);
        canvas_polyline(c, n_beam, xy, 2.0, PLOT_LINE_SOLID);
        free(xy);
    }
    canvas_color(plot_palette(PLOT_SKY), 1.0);
    for (size_t i = 0; i < n_markers; i++)
        if (isfinite(marker_x_px[i]) && isfinite(marker_y_px[i]))
            canvas_marker(c, marker_x_px[i] + 0.5, marker_y_px[i] + 0.5, PLOT_MARKER_CIRCLE,
                          12.0, 2.0);
    canvas_finish(c, rgb_out);
    return 0;
}
