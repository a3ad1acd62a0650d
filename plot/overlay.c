/* overlay.c — tracked markers and the model beam drawn over video frames.
 *
 * Unlike the figures this runs once per video frame inside the single
 * decoding pass, so it does not go through OSMesa (a full-frame clear,
 * draw and read-back cost about 10 ms per 640 x 512 frame on llvmpipe).
 * The few shapes are rasterised directly: the coverage of a pixel is its
 * centre's distance to the shape's centre line against the half width, with
 * a one-pixel ramp for anti-aliasing.
 */
#include "plot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BEAM_WIDTH_PX 2.0
#define MARKER_RADIUS_PX 6.0
#define MARKER_WIDTH_PX 2.0

struct plot_overlay {
    int width, height;
    unsigned char *beam, *marks; /* coverage layers, 0..255 */
};

plot_overlay *plot_overlay_create(int width_px, int height_px, core_error *err)
{
    if (width_px < 1 || height_px < 1 || width_px > 16384 || height_px > 16384) {
        core_error_set(err, CORE_EXIT_FAILURE, "plot: bad overlay size %dx%d px", width_px,
                       height_px);
        return NULL;
    }
    plot_overlay *ov = calloc(1, sizeof *ov);
    size_t n = (size_t)width_px * height_px;
    if (ov) {
        ov->beam = malloc(n);
        ov->marks = malloc(n);
    }
    if (!ov || !ov->beam || !ov->marks) {
        plot_overlay_destroy(ov);
        core_error_set(err, CORE_EXIT_FAILURE, "plot: out of memory");
        return NULL;
    }
    ov->width = width_px;
    ov->height = height_px;
    return ov;
}

void plot_overlay_destroy(plot_overlay *ov)
{
    if (!ov)
        return;
    free(ov->beam);
    free(ov->marks);
    free(ov);
}

/* Coverage 0..255 of a pixel whose centre lies `d` px from a stroke's centre line. */
static unsigned coverage(double d, double half_width)
{
    double c = half_width + 0.5 - d;
    return c <= 0 ? 0 : c >= 1 ? 255 : (unsigned)lround(c * 255);
}

static void put_max(unsigned char *layer, size_t i, unsigned v)
{
    if (v > layer[i])
        layer[i] = (unsigned char)v;
}

/* Pixel bounds of a box around the shape, clipped to the frame; 0 when empty. */
static int bounds(const plot_overlay *ov, double x0, double y0, double x1, double y1,
                  double margin, int b[4])
{
    if (!(isfinite(x0) && isfinite(y0) && isfinite(x1) && isfinite(y1)))
        return 0;
    b[0] = (int)fmax(0, floor(fmin(x0, x1) - margin));
    b[1] = (int)fmax(0, floor(fmin(y0, y1) - margin));
    b[2] = (int)fmin(ov->width - 1, ceil(fmax(x0, x1) + margin));
    b[3] = (int)fmin(ov->height - 1, ceil(fmax(y0, y1) + margin));
    return b[0] <= b[2] && b[1] <= b[3];
}

static void stroke_segment(plot_overlay *ov, double x0, double y0, double x1, double y1,
                           double width)
{
    int b[4];
    double hw = width / 2;
    if (!bounds(ov, x0, y0, x1, y1, hw + 1, b))
        return;
    double dx = x1 - x0, dy = y1 - y0, len2 = dx * dx + dy * dy;
    for (int y = b[1]; y <= b[3]; y++) {
        for (int x = b[0]; x <= b[2]; x++) {
            double t = len2 > 0 ? ((x - x0) * dx + (y - y0) * dy) / len2 : 0;
            t = t < 0 ? 0 : t > 1 ? 1 : t; /* nearest point on the segment: round caps */
            double d = hypot(x - (x0 + t * dx), y - (y0 + t * dy));
            put_max(ov->beam, (size_t)y * ov->width + x, coverage(d, hw));
        }
    }
}

static void stroke_ring(plot_overlay *ov, double cx, double cy, double r, double width)
{
    int b[4];
    double hw = width / 2;
    if (!bounds(ov, cx, cy, cx, cy, r + hw + 1, b))
        return;
    for (int y = b[1]; y <= b[3]; y++)
        for (int x = b[0]; x <= b[2]; x++)
            put_max(ov->marks, (size_t)y * ov->width + x,
                    coverage(fabs(hypot(x - cx, y - cy) - r), hw));
}

static unsigned char mix(unsigned base, unsigned top, unsigned a)
{
    return (unsigned char)((base * (255 - a) + top * a + 127) / 255);
}

int plot_overlay_draw(plot_overlay *ov, const unsigned char *gray, size_t stride,
                      size_t n_markers, const double *marker_x_px, const double *marker_y_px,
                      size_t n_beam, const double *beam_x_px, const double *beam_y_px,
                      unsigned char *rgb_out, core_error *err)
{
    if (stride < (size_t)ov->width)
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: overlay stride %zu < width %d",
                              stride, ov->width);
    size_t n = (size_t)ov->width * ov->height;
    memset(ov->beam, 0, n);
    memset(ov->marks, 0, n);
    /* Image px coordinates (origin at the top-left pixel's centre) are the
     * pixel indices themselves. NaN points break the beam line. */
    for (size_t i = 0; i + 1 < n_beam; i++)
        stroke_segment(ov, beam_x_px[i], beam_y_px[i], beam_x_px[i + 1], beam_y_px[i + 1],
                       BEAM_WIDTH_PX);
    for (size_t i = 0; i < n_markers; i++)
        stroke_ring(ov, marker_x_px[i], marker_y_px[i], MARKER_RADIUS_PX, MARKER_WIDTH_PX);
    plot_rgb b = plot_palette(PLOT_VERMILLION), m = plot_palette(PLOT_SKY);
    for (int y = 0; y < ov->height; y++) {
        const unsigned char *g = gray + (size_t)y * stride;
        const unsigned char *cb = ov->beam + (size_t)y * ov->width;
        const unsigned char *cm = ov->marks + (size_t)y * ov->width;
        unsigned char *o = rgb_out + (size_t)y * ov->width * 3;
        for (int x = 0; x < ov->width; x++, o += 3) {
            unsigned v = g[x];
            if ((cb[x] | cm[x]) == 0) {
                o[0] = o[1] = o[2] = (unsigned char)v;
                continue;
            }
            o[0] = mix(mix(v, b.r, cb[x]), m.r, cm[x]);
            o[1] = mix(mix(v, b.g, cb[x]), m.g, cm[x]);
            o[2] = mix(mix(v, b.b, cb[x]), m.b, cm[x]);
        }
    }
    return 0;
}
