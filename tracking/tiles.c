/* tiles.c — the frame buffer of tracking_feed_pixels: a frame's gray is
 * asked of the caller only for the tiles the tracker reads (the windows
 * around followed markers: a few percent of the frame), once per frame. */
#include "internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TILE TRACKING_TILE_PX

void trk_tiles_free(trk_tiles *t)
{
    free(t->pix);
    free(t->stamp);
    memset(t, 0, sizeof *t);
}

int trk_tiles_begin(trk_tiles *t, int width, int height, tracking_pixels_fn fill, void *user)
{
    if (!t->pix || width != t->width || height != t->height) {
        trk_tiles_free(t);
        t->width = width;
        t->height = height;
        t->stride = ((size_t)width + 63) & ~(size_t)63;
        t->cols = (width + TILE - 1) / TILE;
        t->rows = (height + TILE - 1) / TILE;
        t->pix = malloc(t->stride * (size_t)height);
        t->stamp = calloc((size_t)t->cols * (size_t)t->rows, sizeof *t->stamp);
        if (!t->pix || !t->stamp) {
            trk_tiles_free(t);
            return -1;
        }
    }
    t->fill = fill;
    t->user = user;
    if (t->poison)
        memset(t->pix, 255, t->stride * (size_t)height);
    if (++t->frame == 0) { /* the stamps wrapped (after 4e9 frames): start over */
        memset(t->stamp, 0, (size_t)t->cols * (size_t)t->rows * sizeof *t->stamp);
        t->frame = 1;
    }
    return 0;
}

void trk_tiles_need(trk_tiles *t, int x0, int y0, int x1, int y1)
{
    if (!t)
        return;
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > t->width - 1) x1 = t->width - 1;
    if (y1 > t->height - 1) y1 = t->height - 1;
    if (x1 < x0 || y1 < y0)
        return;
    int c0 = x0 / TILE, c1 = x1 / TILE;
    for (int r = y0 / TILE; r <= y1 / TILE; r++) {
        unsigned *stamp = t->stamp + (size_t)r * (size_t)t->cols;
        int y = r * TILE, h = y + TILE <= t->height ? TILE : t->height - y;
        /* Each run of missing tiles along the row in one call. */
        for (int c = c0; c <= c1;) {
            if (stamp[c] == t->frame) {
                c++;
                continue;
            }
            int end = c;
            while (end <= c1 && stamp[end] != t->frame)
                stamp[end++] = t->frame;
            int x = c * TILE, w = (end * TILE <= t->width ? end * TILE : t->width) - x;
            t->fill(t->user, x, y, w, h, t->pix + (size_t)y * t->stride + (size_t)x, t->stride);
            c = end;
        }
    }
}

void trk_tiles_need_around(trk_tiles *t, double x, double y, double reach)
{
    trk_tiles_need(t, (int)floor(x - reach), (int)floor(y - reach), (int)ceil(x + reach),
                   (int)ceil(y + reach));
}
