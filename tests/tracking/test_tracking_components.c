/* tracking's OpenCV labelling (trk_cv_components: threshold, crop to the
 * bright pixels, connected components, moments) against a plain pixel
 * loop: an 8-connected flood fill of the pixels above the threshold in the
 * window, with each region's sums in integers. Random windows (inside the
 * image, on its edges, the whole frame) over frames of touching, merged
 * and lone spots with noise: every region, its order, area, box, peak,
 * weighted centroid and second moments must agree; without the shape
 * (shape_min_area), every field but the moments and the peak. (The box catches
 * OpenCV 4.6's cv::boundingRect of a mask, which can end short on the
 * right: opencv#24217.) */
#include "check.h"
#include "cv_shim.h"

#include <stdint.h>

#define W 320
#define H 240
#define MAX_REGIONS (W * H / 4 + 1) /* 8-connected regions are a pixel apart */

static uint64_t rng_state = 88172645463325252ull;

static double uniform(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

/* Dark noisy background with spots of radius 1..8 px, some touching. */
static void render(uint8_t *img)
{
    for (int i = 0; i < W * H; i++)
        img[i] = (uint8_t)(30 + 12 * uniform());
    int n = 10 + (int)(50 * uniform());
    for (int k = 0; k < n; k++) {
        double cx = W * uniform(), cy = H * uniform(), r = 1 + 7 * uniform();
        double amp = 60 + 190 * uniform();
        for (int y = (int)(cy - r - 1); y <= (int)(cy + r + 1); y++)
            for (int x = (int)(cx - r - 1); x <= (int)(cx + r + 1); x++) {
                if (x < 0 || y < 0 || x >= W || y >= H)
                    continue;
                double d = hypot(x - cx, y - cy), v = img[y * W + x] + amp * (1 - d / (r + 1));
                if (d <= r + 1)
                    img[y * W + x] = (uint8_t)(v > 255 ? 255 : v);
            }
    }
}

typedef struct ref_region {
    long first;  /* raster index of its first pixel */
    long n, sx, sy, sxx, syy, sxy, sv, svx, svy; /* integer sums, image coordinates */
    int x0, y0, x1, y1, peak;
} ref_region;

static int stack_x[W * H], stack_y[W * H];

/* Flood fill of the window [x0, x1] x [y0, y1]: regions in raster order. */
static int reference(const uint8_t *img, int x0, int y0, int x1, int y1, int t, ref_region *out)
{
    static int seen[W * H];
    memset(seen, 0, sizeof seen);
    int n_out = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            if (img[y * W + x] <= t || seen[y * W + x] || n_out == MAX_REGIONS)
                continue;
            ref_region r = {.first = (long)y * W + x, .x0 = x, .y0 = y, .x1 = x, .y1 = y};
            int top = 0;
            stack_x[top] = x, stack_y[top] = y, top++;
            seen[y * W + x] = 1;
            while (top) {
                top--;
                int px = stack_x[top], py = stack_y[top], v = img[py * W + px];
                r.n++, r.sx += px, r.sy += py;
                r.sxx += (long)px * px, r.syy += (long)py * py, r.sxy += (long)px * py;
                r.sv += v - t, r.svx += (long)(v - t) * px, r.svy += (long)(v - t) * py;
                r.peak = v > r.peak ? v : r.peak;
                r.x0 = px < r.x0 ? px : r.x0, r.x1 = px > r.x1 ? px : r.x1;
                r.y0 = py < r.y0 ? py : r.y0, r.y1 = py > r.y1 ? py : r.y1;
                for (int dy = -1; dy <= 1; dy++)
                    for (int dx = -1; dx <= 1; dx++) {
                        int qx = px + dx, qy = py + dy;
                        if (qx < x0 || qy < y0 || qx > x1 || qy > y1 || seen[qy * W + qx] ||
                            img[qy * W + qx] <= t)
                            continue;
                        seen[qy * W + qx] = 1;
                        stack_x[top] = qx, stack_y[top] = qy, top++;
                    }
            }
            out[n_out++] = r;
        }
    return n_out;
}

/* Regions described without their shape (trk_cv_components's
 * shape_min_area), over the whole run. */
static long plain_regions;

/* Returns the number of mismatching fields over the window's regions;
 * with shape_min_area > 0, a region smaller than it may come without its
 * shape (NaN moments, peak -1), every other field the same. */
static int compare_window(trk_cv *cv, const uint8_t *img, int x0, int y0, int x1, int y1, int t,
                          double min_area, double max_area, double shape_min_area, long *regions)
{
    static ref_region ref[MAX_REGIONS];
    static trk_cv_component got[MAX_REGIONS];
    int n_ref = reference(img, x0, y0, x1, y1, t, ref), kept = 0;
    for (int i = 0; i < n_ref; i++) /* the reference's area filter, order kept */
        if (ref[i].n >= min_area && ref[i].n <= max_area)
            ref[kept++] = ref[i];
    int n = trk_cv_components(cv, img, W, H, W, x0, y0, x1, y1, t, min_area, max_area,
                              shape_min_area, got, MAX_REGIONS);
    if (n != kept) {
        printf("window %d,%d-%d,%d threshold %d: %d regions, flood fill %d\n", x0, y0, x1, y1,
               t, n, kept);
        return 1 + abs(n - kept);
    }
    int bad = 0;
    for (int i = 0; i < n; i++) {
        const ref_region *r = &ref[i];
        const trk_cv_component *c = &got[i];
        double nn = (double)r->n * (double)r->n;
        double mu20 = (double)(r->n * r->sxx - r->sx * r->sx) / nn;
        double mu02 = (double)(r->n * r->syy - r->sy * r->sy) / nn;
        double mu11 = (double)(r->n * r->sxy - r->sx * r->sy) / nn;
        int plain = c->peak == -1 && isnan(c->mu20) && isnan(c->mu02) && isnan(c->mu11);
        plain_regions += plain;
        bad += plain && !(r->n < shape_min_area);
        bad += c->area != r->n || c->x0 != r->x0 || c->y0 != r->y0 || c->x1 != r->x1 ||
               c->y1 != r->y1 || (!plain && c->peak != r->peak) || c->weight != (double)r->sv;
        bad += c->wx != (double)r->svx / (double)r->sv || c->wy != (double)r->svy / (double)r->sv;
        bad += !plain && (c->mu20 != mu20 || c->mu02 != mu02 || c->mu11 != mu11);
        bad += fabs(c->cx - (double)r->sx / r->n) > 1e-9 || fabs(c->cy - (double)r->sy / r->n) > 1e-9;
        if (bad) {
            printf("window %d,%d-%d,%d threshold %d, region %d: area %d/%ld box %d,%d-%d,%d / "
                   "%d,%d-%d,%d peak %d/%d wx %.17g/%.17g mu20 %.17g/%.17g\n",
                   x0, y0, x1, y1, t, i, c->area, r->n, c->x0, c->y0, c->x1, c->y1, r->x0, r->y0,
                   r->x1, r->y1, c->peak, r->peak, c->wx, (double)r->svx / r->sv, c->mu20, mu20);
            break;
        }
    }
    *regions += n;
    return bad;
}

int main(void)
{
    static uint8_t img[W * H];
    trk_cv *cv = trk_cv_create();
    check_true("OpenCV scratch created", cv != NULL);
    long regions = 0, windows = 0;
    int bad = 0;
    for (int frame = 0; frame < 40 && cv; frame++) {
        render(img);
        int t = 40 + (int)(60 * uniform());
        bad += compare_window(cv, img, 0, 0, W - 1, H - 1, t, 1, 1e9, 0, &regions);
        bad += compare_window(cv, img, 0, 0, W - 1, H - 1, t, 6, 120, 0, &regions);
        windows += 2;
        for (int k = 0; k < 60; k++, windows++) {
            int half = 2 + (int)(40 * uniform());
            int cx = (int)(W * uniform()), cy = (int)(H * uniform());
            int x0 = cx - half < 0 ? 0 : cx - half, y0 = cy - half < 0 ? 0 : cy - half;
            int x1 = cx + half >= W ? W - 1 : cx + half, y1 = cy + half >= H ? H - 1 : cy + half;
            bad += compare_window(cv, img, x0, y0, x1, y1, t, k % 2 ? 3 : 1, 1e9, 0, &regions);
            /* as a followed marker's window: no shape below 60 px² */
            bad += compare_window(cv, img, x0, y0, x1, y1, t, 3, 1e9, 60, &regions);
        }
    }
    printf("%ld windows, %ld regions compared\n", windows, regions);
    check_true("many regions compared", regions > 10000);
    printf("%ld regions described without their shape\n", plain_regions);
    check_true("the shapeless description taken (a region alone in its window)",
               plain_regions > 100);
    check_true("OpenCV labelling = flood fill: every region, field for field", bad == 0);
    trk_cv_destroy(cv);
    return check_exit_status();
}
