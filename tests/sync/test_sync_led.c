/* LED onset against synthesised truth: a step integrated over each exposure. */
#include "check.h"
#include "sync.h"
#include "util.h"

static double gap_error(double x, double s);

/* Placement alone: box brightness of frames around a switch-on at x. */
static void test_place_step(double s, double noise, double limit, const char *name)
{
    double worst = 0;
    for (int trial = 0; trial < 200; trial++) {
        double x = 20 + rng_uniform(); /* anywhere within a frame */
        double b[5];
        long first = (long)floor(x + 0.5) - 2 - (rng_uniform() < 0.5); /* partial: 3rd or 4th */
        for (int i = 0; i < 5; i++)
            b[i] = 20 + 180 * exposure_fraction((double)(first + i), x, s) + noise * rng_gauss();
        double got = sync_led_place_step(b, 5, first, 20, 200, noise, s, NULL);
        /* within 0.05 frame of a gap edge the partial frame holds < 10 % of
         * the light, comparable to the noise: which side it is on is a coin
         * toss there, so those switch-ons are not scored */
        double u = x - floor(x);
        if (s < 1 && (fabs(u - s / 2) < 0.05 || fabs(u - (1 - s / 2)) < 0.05))
            continue;
        worst = fmax(worst, fabs(got - x) - gap_error(x, s));
    }
    check_below(name, worst, limit);
}

/* A rendered scene: dark noisy background, a moving bright marker, and a
 * 9 x 7 px LED at a non-block-aligned place that switches on at x_true. */
typedef struct scene {
    int w, h;
    double x_true, s, noise;
    int led_x, led_y;
    long second_on, off; /* lights twice when off > 0: dark from `off`, lit from `second_on` */
    int never;           /* never lights */
    long probe_off;      /* > 0: a dark probe over a bright 32 x 64 px region withdraws
                            upwards, a block row a frame, over frames probe_off .. + 7 */
} scene;

static void render(const scene *sc, long k, uint8_t *img)
{
    for (int y = 0; y < sc->h; y++)
        for (int x = 0; x < sc->w; x++) {
            double v = 30 + sc->noise * rng_gauss();
            /* marker: a disc of radius 5 px sweeping across the image */
            double mx = fmod(3.0 * (double)k, (double)sc->w), my = 80;
            if ((x - mx) * (x - mx) + (y - my) * (y - my) < 25)
                v = 230;
            /* a second marker arriving late and staying put (not the LED) */
            if (k > 60 && (x - 40) * (x - 40) + (y - 30) * (y - 30) < 16)
                v = 220;
            if (sc->probe_off > 0 && x >= 24 && x < 56 && y >= 40 && y < 104)
                v = y >= 104 - 8 * (k - sc->probe_off + 1) ? 200 : 25;
            if (!sc->never && x >= sc->led_x && x < sc->led_x + 9 && y >= sc->led_y &&
                y < sc->led_y + 7) {
                double f = exposure_fraction((double)k, sc->x_true, sc->s);
                if (sc->off > 0 && k >= sc->off && k < sc->second_on)
                    f = 0;
                v += 190 * f;
            }
            v = v < 0 ? 0 : v > 255 ? 255 : v;
            img[(size_t)y * (size_t)sc->w + (size_t)x] = (uint8_t)lround(v);
        }
}

static int box_margin = 2; /* px around the LED in box mode */

static int run_scene(const scene *sc, int use_box, double fps, double shutter_s, long frames,
                     sync_led_onset *o, core_error *err)
{
    int m = box_margin;
    sync_led_options opt = {.use_box = use_box,
                            .box = {sc->led_x - m, sc->led_y - m, 9 + 2 * m, 7 + 2 * m},
                            .shutter_s = shutter_s, .capture_fps = fps};
    sync_led_detector *det = sync_led_create(&opt, err);
    uint8_t *img = malloc((size_t)sc->w * (size_t)sc->h);
    for (long k = 0; k < frames; k++) {
        render(sc, k, img);
        sync_led_feed(det, img, sc->w, sc->h, (size_t)sc->w, k);
    }
    int rc = sync_led_finish(det, o, err);
    free(img);
    sync_led_destroy(det);
    return rc;
}

/* A switch-on between two exposures leaves no trace of where in the gap it
 * fell: the best estimate is the gap's middle, off by this much. The onset
 * error beyond it is what the tests bound. */
static double gap_error(double x, double s)
{
    double u = x - floor(x); /* exposure of frame k covers k +- s/2 */
    if (u > s / 2 && u < 1 - s / 2)
        return fabs(u - 0.5);
    return 0;
}

static void test_rendered(void)
{
    double fps = 100;
    const struct {
        double s;
        const char *name;
    } cases[] = {{1.0, "full-period shutter"}, {0.5, "shutter 1/200 at 100 fps"}};
    for (int c = 0; c < 2; c++) {
        double worst_auto = 0, worst_box = 0, conf_min = 1;
        for (int trial = 0; trial < 6; trial++) {
            scene sc = {.w = 160, .h = 120, .x_true = 25.0 + trial * 0.173 + 0.04,
                        .s = cases[c].s, .noise = 2.0, .led_x = 131, .led_y = 13};
            sync_led_onset o;
            core_error err;
            core_error_clear(&err);
            if (run_scene(&sc, 0, fps, cases[c].s / fps, 90, &o, &err)) {
                printf("     %s\n", err.message);
                worst_auto = INFINITY;
                continue;
            }
            worst_auto = fmax(worst_auto, fabs(o.led_on_frame - sc.x_true) - gap_error(sc.x_true, sc.s));
            if (gap_error(sc.x_true, sc.s) == 0)
                conf_min = fmin(conf_min, o.confidence);
            else
                check_true("switch-on between exposures: low confidence, sd > 0.1 frame",
                           o.confidence < 0.5 && o.uncertainty_frames > 0.1);
            if (trial == 0)
                check_true("auto finds the LED box",
                           o.box[0] <= sc.led_x && o.box[0] + o.box[2] >= sc.led_x + 9 &&
                               o.box[1] <= sc.led_y && o.box[1] + o.box[3] >= sc.led_y + 7 &&
                               o.box[2] <= 24 && o.box[3] <= 24);
            core_error_clear(&err);
            if (run_scene(&sc, 1, fps, cases[c].s / fps, 90, &o, &err) == 0)
                worst_box = fmax(worst_box, fabs(o.led_on_frame - sc.x_true) - gap_error(sc.x_true, sc.s));
            else
                worst_box = INFINITY;
        }
        char name[128];
        snprintf(name, sizeof name, "rendered LED onset error beyond the gap, auto, %s (frames)", cases[c].name);
        check_below(name, worst_auto, 0.1);
        snprintf(name, sizeof name, "rendered LED onset error beyond the gap, box, %s (frames)", cases[c].name);
        check_below(name, worst_box, 0.1);
        snprintf(name, sizeof name, "confidence of a clean step inside an exposure, %s", cases[c].name);
        check_true(name, conf_min > 0.7);
    }
}

/* A box much larger than the LED: its mean steps by a few gray levels only. */
static void test_large_box(void)
{
    scene sc = {.w = 160, .h = 120, .x_true = 30.37, .s = 1, .noise = 2, .led_x = 100, .led_y = 40};
    box_margin = 20; /* 49 x 47 px box: the LED is 3 % of it, a 5-level step */
    sync_led_onset o;
    core_error err;
    core_error_clear(&err);
    int rc = run_scene(&sc, 1, 100, 0.01, 60, &o, &err);
    box_margin = 2;
    if (rc)
        printf("     %s\n", err.message);
    check_below("LED onset error in a box 36 x the LED area (frames)",
                rc ? INFINITY : fabs(o.led_on_frame - sc.x_true), 0.1);
}

static void test_bad_leds(void)
{
    scene sc = {.w = 160, .h = 120, .x_true = 25.3, .s = 1, .noise = 2, .led_x = 131, .led_y = 13,
                .never = 1};
    sync_led_onset o;
    core_error err;
    core_error_clear(&err);
    int rc = run_scene(&sc, 1, 100, 0.01, 60, &o, &err);
    printf("     %s\n", err.message);
    check_true("box LED that never lights is reported", rc != 0 && strstr(err.message, "never lights"));
    sc.never = 0;
    sc.off = 45;
    sc.second_on = 52;
    core_error_clear(&err);
    rc = run_scene(&sc, 1, 100, 0.01, 70, &o, &err);
    printf("     %s\n", err.message);
    check_true("box LED lighting twice is reported with its frames",
               rc != 0 && strstr(err.message, "lights twice") && strstr(err.message, "45") &&
                   strstr(err.message, "52"));
    /* auto, only the LED switches (markers absent): lights twice */
    core_error_clear(&err);
    rc = run_scene(&sc, 0, 100, 0.01, 58, &o, &err);
    printf("     %s\n", err.message);
    check_true("auto LED lighting twice is reported", rc != 0 && strstr(err.message, "lights twice"));
}

/* A probe withdrawn before the LED lights reveals bright things block row
 * after block row: clean, sustained switch-ons, but several over a few
 * frames, where the LED is one alone. */
static void test_probe_before_led(void)
{
    scene sc = {.w = 160, .h = 120, .x_true = 40.3, .s = 1, .noise = 2, .led_x = 131, .led_y = 13,
                .probe_off = 20};
    sync_led_onset o;
    core_error err;
    core_error_clear(&err);
    int rc = run_scene(&sc, 0, 100, 0.01, 70, &o, &err);
    printf("     probe withdrawn at frames 20-27, LED at %.1f: onset %.3f (box %d %d %d %d)\n",
           sc.x_true, rc ? NAN : o.led_on_frame, o.box[0], o.box[1], o.box[2], o.box[3]);
    check_below("LED onset with a probe withdrawn before it (frames)",
                rc ? INFINITY : fabs(o.led_on_frame - sc.x_true), 0.1);
}

int main(void)
{
    test_place_step(1.0, 0.0, 2e-3, "placement, full-period exposure, no noise (frames)");
    test_place_step(1.0, 2.0, 0.1, "placement, full-period exposure, noise 2/180 (frames)");
    test_place_step(0.5, 1.0, 0.1, "placement beyond the gap, half-period exposure, noise 1/180 (frames)");
    test_rendered();
    test_large_box();
    test_bad_leds();
    test_probe_before_led();
    return check_exit_status();
}
