/* canvas.c — anti-aliased 2-D geometry through OSMesa (legacy OpenGL).
 *
 * llvmpipe offers no multisampled OSMesa buffer, so the canvas renders at
 * ss x the output size and canvas_finish averages ss x ss blocks. Lines are
 * triangles (quads per segment, disks at joins) rather than GL wide lines,
 * whose joins leave notches. Triangles of one colour are batched into one
 * glDrawArrays call: a draw call per primitive made a 2500-point figure
 * several times slower.
 */
#include "plot_internal.h"

#include <GL/gl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int canvas_init(canvas *c, int width, int height, int ss, core_error *err)
{
    memset(c, 0, sizeof *c);
    c->width = width;
    c->height = height;
    c->ss = ss;
    c->rgba = malloc((size_t)width * ss * (size_t)height * ss * 4);
    c->tri = malloc(CANVAS_BATCH_VERTICES * 2 * sizeof *c->tri);
    c->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 0, 0, 0, NULL);
    if (!c->rgba || !c->tri || !c->ctx) {
        canvas_free(c);
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "plot: cannot create an OSMesa context of %dx%d px", width * ss,
                              height * ss);
    }
    return 0;
}

void canvas_free(canvas *c)
{
    free(c->tri);
    if (c->ctx) {
        if (OSMesaGetCurrentContext() == c->ctx)
            OSMesaMakeCurrent(NULL, NULL, 0, 0, 0); /* no current context left on freed pixels */
        OSMesaDestroyContext(c->ctx);
    }
    free(c->rgba);
    memset(c, 0, sizeof *c);
}

int canvas_begin(canvas *c, plot_rgb bg, core_error *err)
{
    int W = c->width * c->ss, H = c->height * c->ss;
    if (!OSMesaMakeCurrent(c->ctx, c->rgba, GL_UNSIGNED_BYTE, W, H))
        return core_error_set(err, CORE_EXIT_FAILURE, "plot: OSMesaMakeCurrent failed (%dx%d)",
                              W, H);
    glViewport(0, 0, W, H);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glOrtho(0, c->width, c->height, 0, -1, 1);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glEnableClientState(GL_VERTEX_ARRAY);
    c->n_tri = 0;
    return 0;
}

/* Draws the batched triangles. */
static void flush(canvas *c)
{
    if (c->n_tri == 0)
        return;
    glVertexPointer(2, GL_FLOAT, 0, c->tri);
    glDrawArrays(GL_TRIANGLES, 0, (GLsizei)c->n_tri);
    c->n_tri = 0;
}

/* Triangles are batched in a fixed buffer, drawn when it fills up. */
static void triangle(canvas *c, double x0, double y0, double x1, double y1, double x2,
                     double y2)
{
    if (c->n_tri + 3 > CANVAS_BATCH_VERTICES)
        flush(c);
    float *v = c->tri + 2 * c->n_tri;
    v[0] = (float)x0;
    v[1] = (float)y0;
    v[2] = (float)x1;
    v[3] = (float)y1;
    v[4] = (float)x2;
    v[5] = (float)y2;
    c->n_tri += 3;
}

/* Quad with corners in strip order a, b, c, d (a-b and c-d opposite edges). */
static void quad(canvas *c, double ax, double ay, double bx, double by, double cx, double cy,
                 double dx, double dy)
{
    triangle(c, ax, ay, bx, by, cx, cy);
    triangle(c, bx, by, dx, dy, cx, cy);
}

void canvas_clip(canvas *c, double x0, double y0, double x1, double y1)
{
    flush(c);
    int s = c->ss;
    int ix0 = (int)floor(x0 * s), ix1 = (int)ceil(x1 * s);
    int iy0 = (int)floor((c->height - y1) * s), iy1 = (int)ceil((c->height - y0) * s);
    glEnable(GL_SCISSOR_TEST);
    glScissor(ix0, iy0, ix1 - ix0, iy1 - iy0);
}

void canvas_noclip(canvas *c)
{
    flush(c);
    glDisable(GL_SCISSOR_TEST);
}

void canvas_color(canvas *c, plot_rgb rgb, double alpha)
{
    flush(c);
    glColor4f(rgb.r / 255.0f, rgb.g / 255.0f, rgb.b / 255.0f, (float)alpha);
}

void canvas_fill_rect(canvas *c, double x0, double y0, double x1, double y1)
{
    quad(c, x0, y0, x1, y0, x0, y1, x1, y1);
}

/* A rectangle outline whose stroke is centred on the rectangle's edges. */
void canvas_stroke_rect(canvas *c, double x0, double y0, double x1, double y1, double width)
{
    double h = width / 2;
    canvas_fill_rect(c, x0 - h, y0 - h, x1 + h, y0 + h);
    canvas_fill_rect(c, x0 - h, y1 - h, x1 + h, y1 + h);
    canvas_fill_rect(c, x0 - h, y0 + h, x0 + h, y1 - h);
    canvas_fill_rect(c, x1 - h, y0 + h, x1 + h, y1 - h);
}

/* One straight piece of stroke with butt ends. */
void canvas_segment(canvas *c, double x0, double y0, double x1, double y1, double width)
{
    double dx = x1 - x0, dy = y1 - y0, len = hypot(dx, dy);
    if (!(len > 0))
        return;
    double nx = -dy / len * width / 2, ny = dx / len * width / 2;
    quad(c, x0 + nx, y0 + ny, x0 - nx, y0 - ny, x1 + nx, y1 + ny, x1 - nx, y1 - ny);
}

static int disk_sides(const canvas *c, double r)
{
    int n = (int)ceil(r * c->ss * 2.0);
    return n < 8 ? 8 : n > 48 ? 48 : n;
}

void canvas_disk(canvas *c, double x, double y, double r)
{
    int n = disk_sides(c, r);
    for (int i = 0; i < n; i++) {
        double a0 = 2 * M_PI * i / n, a1 = 2 * M_PI * (i + 1) / n;
        triangle(c, x, y, x + r * cos(a0), y + r * sin(a0), x + r * cos(a1), y + r * sin(a1));
    }
}

static void ring(canvas *c, double x, double y, double r, double width)
{
    int n = disk_sides(c, r);
    double ro = r + width / 2, ri = r - width / 2;
    if (ri < 0)
        ri = 0;
    for (int i = 0; i < n; i++) {
        double a0 = 2 * M_PI * i / n, a1 = 2 * M_PI * (i + 1) / n;
        double c0 = cos(a0), s0 = sin(a0), c1 = cos(a1), s1 = sin(a1);
        quad(c, x + ro * c0, y + ro * s0, x + ri * c0, y + ri * s0, x + ro * c1, y + ro * s1,
             x + ri * c1, y + ri * s1);
    }
}

/* A continuous piece (no NaN) with round joins; `round_caps` adds end disks. */
static void stroke_piece(canvas *c, size_t n, const double *xy, double width, int round_caps)
{
    for (size_t i = 0; i + 1 < n; i++)
        canvas_segment(c, xy[2 * i], xy[2 * i + 1], xy[2 * i + 2], xy[2 * i + 3], width);
    for (size_t i = 0; i < n; i++) {
        int end = i == 0 || i + 1 == n;
        if (!end || round_caps)
            canvas_disk(c, xy[2 * i], xy[2 * i + 1], width / 2);
    }
}

/* Splits a continuous piece into dashes of `on` px separated by `off` px. */
static void stroke_dashed(canvas *c, size_t n, const double *xy, double width, double on,
                          double off)
{
    double *dash = malloc((n + 2) * 2 * sizeof *dash);
    if (!dash)
        return;
    size_t m = 0;
    int drawing = 1;
    double left = on; /* length left in the current dash or gap */
    dash[m++] = xy[0];
    dash[m++] = xy[1];
    for (size_t i = 0; i + 1 < n; i++) {
        double x0 = xy[2 * i], y0 = xy[2 * i + 1], x1 = xy[2 * i + 2], y1 = xy[2 * i + 3];
        double len = hypot(x1 - x0, y1 - y0), at = 0;
        while (len - at > left) {
            at += left;
            double px = x0 + (x1 - x0) * at / len, py = y0 + (y1 - y0) * at / len;
            if (drawing) {
                dash[m++] = px;
                dash[m++] = py;
                stroke_piece(c, m / 2, dash, width, 0);
            }
            m = 0;
            dash[m++] = px;
            dash[m++] = py;
            drawing = !drawing;
            left = drawing ? on : off;
        }
        left -= len - at;
        if (drawing) {
            dash[m++] = x1;
            dash[m++] = y1;
        } else {
            m = 0;
        }
    }
    if (drawing && m >= 4)
        stroke_piece(c, m / 2, dash, width, 0);
    free(dash);
}

void canvas_polyline(canvas *c, size_t n, const double *xy, double width, plot_line style)
{
    size_t start = 0;
    while (start < n) {
        while (start < n && !(isfinite(xy[2 * start]) && isfinite(xy[2 * start + 1])))
            start++;
        size_t end = start;
        while (end < n && isfinite(xy[2 * end]) && isfinite(xy[2 * end + 1]))
            end++;
        size_t len = end - start;
        if (len >= 1) {
            const double *p = xy + 2 * start;
            if (style == PLOT_LINE_DASHED)
                stroke_dashed(c, len, p, width, 3.7 * width, 1.6 * width);
            else if (style == PLOT_LINE_DOTTED)
                stroke_dashed(c, len, p, width, 1.0 * width, 1.65 * width);
            else if (len >= 2)
                stroke_piece(c, len, p, width, 1);
        }
        start = end;
    }
}

void canvas_marker(canvas *c, double x, double y, plot_marker m, double size, double width)
{
    double r = size / 2;
    switch (m) {
    case PLOT_MARKER_CIRCLE:
        ring(c, x, y, r, width);
        break;
    case PLOT_MARKER_DOT:
        canvas_disk(c, x, y, r);
        break;
    case PLOT_MARKER_X: {
        double d = r * 0.8;
        canvas_segment(c, x - d, y - d, x + d, y + d, width);
        canvas_segment(c, x - d, y + d, x + d, y - d, width);
        break;
    }
    case PLOT_MARKER_PLUS:
        canvas_segment(c, x - r, y, x + r, y, width);
        canvas_segment(c, x, y - r, x, y + r, width);
        break;
    case PLOT_MARKER_SQUARE: {
        double d = r * 0.85;
        canvas_stroke_rect(c, x - d, y - d, x + d, y + d, width);
        break;
    }
    case PLOT_MARKER_TRIANGLE: {
        double xy[8];
        for (int i = 0; i < 4; i++) {
            double a = -M_PI / 2 + 2 * M_PI * (i % 3) / 3;
            xy[2 * i] = x + r * cos(a);
            xy[2 * i + 1] = y + 0.15 * r + r * sin(a);
        }
        stroke_piece(c, 4, xy, width, 0);
        canvas_disk(c, xy[0], xy[1], width / 2);
        break;
    }
    case PLOT_MARKER_NONE:
        break;
    }
}

void canvas_finish(canvas *c, unsigned char *rgb)
{
    flush(c);
    glFinish();
    int s = c->ss, W = c->width * s, H = c->height * s;
    unsigned area = (unsigned)(s * s);
    for (int r = 0; r < c->height; r++) {
        for (int col = 0; col < c->width; col++) {
            unsigned sum[3] = {0, 0, 0};
            for (int k = 0; k < s; k++) {
                int gl_row = H - 1 - (r * s + k);
                const unsigned char *p = c->rgba + ((size_t)gl_row * W + (size_t)col * s) * 4;
                for (int l = 0; l < s; l++, p += 4) {
                    sum[0] += p[0];
                    sum[1] += p[1];
                    sum[2] += p[2];
                }
            }
            unsigned char *o = rgb + ((size_t)r * c->width + col) * 3;
            for (int ch = 0; ch < 3; ch++)
                o[ch] = (unsigned char)((sum[ch] + area / 2) / area);
        }
    }
}
