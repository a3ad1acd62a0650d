/* LED onset: a stationary spot going from dark to lit, placed between frames. */
#include "sync.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BLOCK_PX 8       /* auto mode: the image is watched in 8 x 8 px blocks */
#define BASE_FRAMES 4    /* frames that must be dark before a switch-on counts */
#define PRE 3            /* frames of history kept before a rise */
#define POST 12          /* frames kept from a rise on */
#define MIN_STEP 8.0     /* gray levels: smallest block step taken for a switch-on */
#define MIN_STEP_BOX 1.0 /* in a given box, which may be much larger than the LED */
#define MAX_LED_BLOCKS 64
#define LED_ALONE_FRAMES 2 /* no other switch-on this close in time (frames) */

/* One watched region: a block (auto) or the given box. */
typedef struct region {
    double sum_pre, sumsq_pre; /* over the dark frames */
    long n_pre;
    long rise;                 /* first frame over the dark level; -1 */
    float pre[PRE];            /* frames rise-PRE .. rise-1 */
    float post[POST];          /* frames rise .. rise+POST-1 */
    int n_post;
    double lit;                /* lit level once post[] is full */
    long fell, rerise;         /* after the rise: dropped below mid-level, lit again; -1 */
    int npix;
} region;

struct sync_led_detector {
    sync_led_options opt;
    int width, height;
    int bx, by;               /* blocks across, down (auto); 1 x 1 for a box */
    size_t n_regions;
    region *regions;
    float *ring;              /* PRE frames of region means: ring[(frame % PRE) * n + i] */
    double *acc;              /* per-region pixel sums of the current frame */
    long next_frame;
    core_error error;         /* first feeding error, reported by finish */
};

sync_led_detector *sync_led_create(const sync_led_options *opt, core_error *err)
{
    if (!(opt->capture_fps > 0)) {
        core_error_set(err, CORE_EXIT_USAGE, "LED detector: capture_fps must be positive");
        return NULL;
    }
    if (opt->use_box && (opt->box[2] <= 0 || opt->box[3] <= 0 || opt->box[0] < 0 || opt->box[1] < 0)) {
        core_error_set(err, CORE_EXIT_USAGE, "sync.led box {x: %d, y: %d, w: %d, h: %d}: expected "
                       "x, y >= 0 and w, h > 0", opt->box[0], opt->box[1], opt->box[2], opt->box[3]);
        return NULL;
    }
    sync_led_detector *d = calloc(1, sizeof *d);
    if (!d) {
        core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        return NULL;
    }
    d->opt = *opt;
    return d;
}

void sync_led_destroy(sync_led_detector *d)
{
    if (!d)
        return;
    free(d->regions);
    free(d->ring);
    free(d->acc);
    free(d);
}

static int first_frame_setup(sync_led_detector *d, int width, int height)
{
    d->width = width;
    d->height = height;
    if (d->opt.use_box) {
        const int *b = d->opt.box;
        if (b[0] + b[2] > width || b[1] + b[3] > height)
            return core_error_set(&d->error, CORE_EXIT_USAGE,
                                  "sync.led box {x: %d, y: %d, w: %d, h: %d} is outside the "
                                  "%d x %d px frame",
                                  b[0], b[1], b[2], b[3], width, height);
        d->bx = d->by = 1;
    } else {
        d->bx = (width + BLOCK_PX - 1) / BLOCK_PX;
        d->by = (height + BLOCK_PX - 1) / BLOCK_PX;
    }
    d->n_regions = (size_t)d->bx * (size_t)d->by;
    d->regions = calloc(d->n_regions, sizeof *d->regions);
    d->ring = calloc(d->n_regions * PRE, sizeof *d->ring);
    d->acc = calloc(d->n_regions, sizeof *d->acc);
    if (!d->regions || !d->ring || !d->acc)
        return core_error_set(&d->error, CORE_EXIT_FAILURE, "out of memory (LED detector)");
    for (size_t i = 0; i < d->n_regions; i++) {
        region *r = &d->regions[i];
        r->rise = r->fell = r->rerise = -1;
        if (d->opt.use_box) {
            r->npix = d->opt.box[2] * d->opt.box[3];
        } else {
            int x = (int)(i % (size_t)d->bx) * BLOCK_PX, y = (int)(i / (size_t)d->bx) * BLOCK_PX;
            int w = width - x < BLOCK_PX ? width - x : BLOCK_PX;
            int h = height - y < BLOCK_PX ? height - y : BLOCK_PX;
            r->npix = w * h;
        }
    }
    return 0;
}

static void region_means(sync_led_detector *d, const uint8_t *gray, size_t stride)
{
    memset(d->acc, 0, d->n_regions * sizeof *d->acc);
    if (d->opt.use_box) {
        const int *b = d->opt.box;
        double s = 0;
        for (int y = b[1]; y < b[1] + b[3]; y++)
            for (int x = b[0]; x < b[0] + b[2]; x++)
                s += gray[(size_t)y * stride + (size_t)x];
        d->acc[0] = s;
    } else {
        for (int y = 0; y < d->height; y++) {
            const uint8_t *row = gray + (size_t)y * stride;
            double *acc = d->acc + (size_t)(y / BLOCK_PX) * (size_t)d->bx;
            for (int x = 0; x < d->width; x++)
                acc[x / BLOCK_PX] += row[x];
        }
    }
    for (size_t i = 0; i < d->n_regions; i++)
        d->acc[i] /= d->regions[i].npix;
}

static double dark_mean(const region *r)
{
    return r->sum_pre / (double)r->n_pre;
}

static double dark_sigma(const region *r)
{
    double m = dark_mean(r);
    double v = r->sumsq_pre / (double)r->n_pre - m * m;
    return v > 0 ? sqrt(v) : 0;
}

static double rise_threshold(const region *r, double min_step)
{
    double step = 6 * dark_sigma(r);
    return dark_mean(r) + (step > min_step ? step : min_step);
}

static void region_update(sync_led_detector *d, size_t i, long frame, double v)
{
    region *r = &d->regions[i];
    if (r->rise < 0) {
        if (frame >= BASE_FRAMES && v > rise_threshold(r, d->opt.use_box ? MIN_STEP_BOX : MIN_STEP)) {
            r->rise = frame;
            for (int k = 0; k < PRE; k++)
                r->pre[k] = d->ring[(size_t)((frame - PRE + k) % PRE) * d->n_regions + i];
            r->post[r->n_post++] = (float)v;
        } else {
            r->sum_pre += v;
            r->sumsq_pre += v * v;
            r->n_pre++;
        }
    } else if (r->n_post < POST) {
        r->post[r->n_post++] = (float)v;
        if (r->n_post == POST) {
            double s = 0;
            for (int k = 2; k < POST; k++)
                s += r->post[k];
            r->lit = s / (POST - 2);
        }
    } else {
        double mid = 0.5 * (dark_mean(r) + r->lit);
        if (r->fell < 0 && v < mid)
            r->fell = frame;
        else if (r->fell >= 0 && r->rerise < 0 && v > mid)
            r->rerise = frame;
    }
}

int sync_led_feed(sync_led_detector *d, const uint8_t *gray, int width, int height,
                  size_t stride, long frame_index)
{
    if (d->error.status)
        return -1;
    if (frame_index != d->next_frame)
        return core_error_set(&d->error, CORE_EXIT_FAILURE,
                              "LED detector: frame %ld fed after frame %ld (expected %ld)",
                              frame_index, d->next_frame - 1, d->next_frame);
    if (frame_index == 0 && first_frame_setup(d, width, height))
        return -1;
    if (width != d->width || height != d->height)
        return core_error_set(&d->error, CORE_EXIT_FAILURE,
                              "frame %ld is %d x %d px, the first frame was %d x %d px",
                              frame_index, width, height, d->width, d->height);
    region_means(d, gray, stride);
    for (size_t i = 0; i < d->n_regions; i++) {
        region_update(d, i, frame_index, d->acc[i]);
        d->ring[(size_t)(frame_index % PRE) * d->n_regions + i] = (float)d->acc[i];
    }
    d->next_frame++;
    return 0;
}

/* --- placement ------------------------------------------------------------- */

static double lit_fraction(double k, double x, double s)
{
    double f = (k - x) / s + 0.5;
    return f < 0 ? 0 : f > 1 ? 1 : f;
}

double sync_led_place_step(const double *brightness, size_t n, long first_frame, double dark,
                           double lit, double noise, double exposure_frames, double *sd_frames)
{
    double s = exposure_frames > 1 ? 1 : exposure_frames < 0.01 ? 0.01 : exposure_frames;
    double sigma = fabs(noise / (lit - dark));
    if (!(sigma > 2e-3))
        sigma = 2e-3; /* 8-bit quantisation and model error even without noise */
    /* Posterior over a fine grid of the span the frames can tell apart. */
    enum { GRID = 4000 };
    double lo = (double)first_frame - 0.5, hi = (double)first_frame + (double)n - 0.5;
    double chi_min = INFINITY, chi[GRID];
    for (int g = 0; g < GRID; g++) {
        double x = lo + (hi - lo) * (g + 0.5) / GRID, c = 0;
        for (size_t i = 0; i < n; i++) {
            double e = (brightness[i] - dark) / (lit - dark) -
                       lit_fraction((double)first_frame + (double)i, x, s);
            c += e * e;
        }
        chi[g] = c / (2 * sigma * sigma);
        chi_min = chi[g] < chi_min ? chi[g] : chi_min;
    }
    double w_sum = 0, m1 = 0, m2 = 0;
    for (int g = 0; g < GRID; g++) {
        double x = lo + (hi - lo) * (g + 0.5) / GRID, w = exp(chi_min - chi[g]);
        w_sum += w;
        m1 += w * x;
        m2 += w * x * x;
    }
    double mean = m1 / w_sum, var = m2 / w_sum - mean * mean;
    if (sd_frames)
        *sd_frames = var > 0 ? sqrt(var) : 0;
    return mean;
}

/* --- finishing -------------------------------------------------------------- */

/* A clean, sustained dark-to-lit step in region r. */
static int is_candidate(const region *r)
{
    if (r->rise < BASE_FRAMES || r->n_post < POST || r->fell >= 0)
        return 0;
    double dark = dark_mean(r), step = r->lit - dark;
    if (step < MIN_STEP || r->post[1] < dark + 0.8 * step)
        return 0;
    double var = 0;
    for (int k = 2; k < POST; k++) {
        double e = r->post[k] - r->lit;
        var += e * e;
        if (r->post[k] < dark + 0.5 * step)
            return 0;
    }
    return sqrt(var / (POST - 2)) < 0.15 * step;
}

/* Region value at `frame` from its kept history; NaN when not kept. */
static double region_value(const region *r, long frame)
{
    long k = frame - r->rise;
    if (k >= 0 && k < r->n_post)
        return r->post[k];
    if (k < 0 && k >= -PRE)
        return r->pre[PRE + k];
    return NAN;
}

/* Grows the group of candidate blocks around `seed` that rose on the seed's
 * frame or the next; marks them in `group` (1) and returns their count. */
static size_t grow_group(const sync_led_detector *d, const unsigned char *cand, size_t seed,
                         unsigned char *group, size_t *stack)
{
    long r0 = d->regions[seed].rise;
    size_t n = 0, top = 0;
    stack[top++] = seed;
    group[seed] = 1;
    while (top) {
        size_t i = stack[--top];
        n++;
        int x = (int)(i % (size_t)d->bx), y = (int)(i / (size_t)d->bx);
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int nx = x + dx, ny = y + dy;
                if (nx < 0 || ny < 0 || nx >= d->bx || ny >= d->by)
                    continue;
                size_t j = (size_t)ny * (size_t)d->bx + (size_t)nx;
                if (group[j] || !cand[j] || d->regions[j].rise > r0 + 1)
                    continue;
                group[j] = 1;
                stack[top++] = j;
            }
    }
    return n;
}

static int fill_onset(const sync_led_detector *d, const unsigned char *group, sync_led_onset *o,
                      core_error *err)
{
    long r0 = -1;
    for (size_t i = 0; i < d->n_regions; i++)
        if (group[i] && (r0 < 0 || d->regions[i].rise < r0))
            r0 = d->regions[i].rise;
    /* Pixel-weighted sums over the group, relative to each block's dark level. */
    double b[5] = {0}, lit = 0, dark = 0, var = 0;
    double npix = 0;
    int x0 = d->width, y0 = d->height, x1 = 0, y1 = 0;
    for (size_t i = 0; i < d->n_regions; i++) {
        if (!group[i])
            continue;
        const region *r = &d->regions[i];
        double dm = dark_mean(r), w = r->npix;
        for (int k = 0; k < 5; k++)
            b[k] += w * (region_value(r, r0 - 2 + k) - dm);
        lit += w * (r->lit - dm);
        dark += w * dm;
        var += w * w * dark_sigma(r) * dark_sigma(r);
        npix += w;
        if (d->opt.use_box) {
            x0 = d->opt.box[0], y0 = d->opt.box[1];
            x1 = x0 + d->opt.box[2], y1 = y0 + d->opt.box[3];
        } else {
            int bx = (int)(i % (size_t)d->bx) * BLOCK_PX, by = (int)(i / (size_t)d->bx) * BLOCK_PX;
            x0 = bx < x0 ? bx : x0;
            y0 = by < y0 ? by : y0;
            x1 = bx + BLOCK_PX > x1 ? bx + BLOCK_PX : x1;
            y1 = by + BLOCK_PX > y1 ? by + BLOCK_PX : y1;
        }
    }
    for (int k = 0; k < 5; k++)
        if (!isfinite(b[k]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "LED switch-on at frame %ld too close to the start", r0);
    double fps = d->opt.capture_fps;
    int shutter_known = d->opt.shutter_s > 0 && isfinite(d->opt.shutter_s);
    double s = shutter_known ? d->opt.shutter_s * fps : 1.0;
    if (s > 1)
        s = 1;
    double noise = sqrt(var), sd = 0;
    /* frames r0-2 .. r0+2: the partial one is r0-1 or r0, dark and lit around */
    o->led_on_frame = sync_led_place_step(b, 5, r0 - 2, 0, lit, noise, s, &sd);
    /* Residual of the step model over the five frames around the step. */
    double resid = 0;
    for (int k = 0; k < 5; k++) {
        double e = b[k] / lit - lit_fraction((double)(r0 - 2 + k), o->led_on_frame, s);
        resid += e * e;
    }
    resid = sqrt(resid / 5);
    double snr = noise > 0 ? lit / noise : 1e6;
    double conf = snr / (snr + 10) * fmax(0, 1 - 5 * resid) / (1 + (sd / 0.05) * (sd / 0.05));
    if (!shutter_known)
        conf *= 0.5;
    o->first_lit_frame = b[1] / lit > 0.03 ? r0 - 1 : r0;
    o->box[0] = x0;
    o->box[1] = y0;
    o->box[2] = (x1 > d->width ? d->width : x1) - x0;
    o->box[3] = (y1 > d->height ? d->height : y1) - y0;
    o->dark_level = dark / npix;
    o->lit_level = (dark + lit) / npix;
    o->noise = noise / npix;
    o->exposure_frames = s;
    o->uncertainty_frames = sd;
    o->confidence = conf;
    o->frames_seen = d->next_frame;
    return 0;
}

static int finish_box(const sync_led_detector *d, sync_led_onset *o, core_error *err)
{
    const region *r = &d->regions[0];
    const int *b = d->opt.box;
    if (r->rise < 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "the LED in box {x: %d, y: %d, w: %d, h: %d} never lights over %ld "
                              "frames (dark level %.1f)",
                              b[0], b[1], b[2], b[3], d->next_frame, dark_mean(r));
    if (r->n_post < POST)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "the LED lights at frame %ld, less than %d frames before the end",
                              r->rise, POST);
    if (r->rerise >= 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "the LED lights twice: on at frame %ld, off at %ld, on again at %ld "
                              "(one switch-on expected)",
                              r->rise, r->fell, r->rerise);
    if (r->fell >= 0)
        fprintf(stderr, "warning: the LED lit at frame %ld goes dark again at frame %ld\n",
                r->rise, r->fell);
    unsigned char one = 1;
    return fill_onset(d, &one, o, err);
}

static int finish_auto(const sync_led_detector *d, sync_led_onset *o, core_error *err)
{
    size_t n = d->n_regions;
    unsigned char *cand = calloc(n, 1), *group = calloc(n, 1), *done = calloc(n, 1);
    size_t *stack = malloc(n * sizeof *stack);
    int rc = (!cand || !group || !done || !stack)
                 ? core_error_set(err, CORE_EXIT_FAILURE, "out of memory")
                 : 1;
    long twice = -1, twice_off = -1, twice_on = -1;
    for (size_t i = 0; rc > 0 && i < n; i++) {
        const region *r = &d->regions[i];
        cand[i] = (unsigned char)is_candidate(r);
        if (r->rerise >= 0 && r->rise >= BASE_FRAMES && (twice < 0 || r->rise < twice)) {
            twice = r->rise;
            twice_off = r->fell;
            twice_on = r->rerise;
        }
    }
    /* The groups of clean steps, earliest first. */
    long *g_rise = malloc(n * sizeof *g_rise);
    size_t *g_size = malloc(n * sizeof *g_size), n_groups = 0;
    int *gid = malloc(n * sizeof *gid);
    if (rc > 0 && (!g_rise || !g_size || !gid))
        rc = core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    while (rc > 0) {
        size_t seed = n;
        for (size_t i = 0; i < n; i++)
            if (cand[i] && !done[i] &&
                (seed == n || d->regions[i].rise < d->regions[seed].rise ||
                 (d->regions[i].rise == d->regions[seed].rise &&
                  d->regions[i].lit - dark_mean(&d->regions[i]) >
                      d->regions[seed].lit - dark_mean(&d->regions[seed]))))
                seed = i;
        if (seed == n)
            break;
        memset(group, 0, n);
        g_size[n_groups] = grow_group(d, cand, seed, group, stack);
        g_rise[n_groups] = d->regions[seed].rise;
        for (size_t i = 0; i < n; i++)
            if (group[i]) {
                done[i] = 1;
                gid[i] = (int)n_groups;
            }
        n_groups++;
    }
    /* The LED: the earliest group that is small (a group too big is a
     * lighting change) and alone in time: steps elsewhere within
     * LED_ALONE_FRAMES of it are a scene change sweeping the view (a
     * probe or a hand withdrawn before the switch-on: unimorph-curl with
     * probe=0-1 rose in six groups over frames 51-58, and its first was
     * taken for the LED, 0.39 s early). */
    for (size_t g = 0; rc > 0 && g < n_groups; g++) {
        int alone = 1;
        for (size_t h = 0; h < n_groups; h++)
            alone &= h == g || labs(g_rise[h] - g_rise[g]) > LED_ALONE_FRAMES;
        if (!alone || g_size[g] > MAX_LED_BLOCKS || g_size[g] * 20 > n)
            continue;
        for (size_t i = 0; i < n; i++)
            group[i] = done[i] && gid[i] == (int)g;
        rc = fill_onset(d, group, o, err);
    }
    free(g_rise);
    free(g_size);
    free(gid);
    if (rc > 0 && twice >= 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "the LED lights twice: on at frame %ld, off at %ld, on again at %ld "
                            "(one switch-on expected; give sync.led as a box to choose)",
                            twice, twice_off, twice_on);
    if (rc > 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "no LED switch-on found in %ld frames: no small stationary spot goes "
                            "from dark to lit and stays lit (give sync.led as a box)",
                            d->next_frame);
    free(cand);
    free(group);
    free(done);
    free(stack);
    return rc;
}

void sync_led_set_capture_fps(sync_led_detector *d, double capture_fps)
{
    if (capture_fps > 0)
        d->opt.capture_fps = capture_fps;
}

int sync_led_finish(sync_led_detector *d, sync_led_onset *o, core_error *err)
{
    memset(o, 0, sizeof *o);
    if (d->error.status)
        return core_error_set(err, d->error.status, "%s", d->error.message);
    if (d->next_frame < BASE_FRAMES + POST)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "only %ld frames: the LED onset needs at least %d", d->next_frame,
                              BASE_FRAMES + POST);
    return d->opt.use_box ? finish_box(d, o, err) : finish_auto(d, o, err);
}
