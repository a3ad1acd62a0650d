/* plot: tick values on known ranges, label formatting, PNG files valid (read
 * back through libpng), of the declared size, not blank, showing the series
 * colours, byte-identical for the same input; the overlay keeps the video
 * pixels and draws the markers where they are. */
#include "check.h"
#include "plot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static char out_dir[512];

static void check_ticks(void)
{
    double t[32], step = 0;
    int n = plot_nice_ticks(0, 97.3, 6, 1, t, 32, &step);
    int ok = n == 6;
    for (int i = 0; ok && i < 6; i++)
        ok = fabs(t[i] - 20.0 * i) < 1e-12;
    check_true("ticks 0..97.3 expand -> 0,20,...,100", ok);
    check_near("ticks 0..97.3 step", step, 20, 0);

    n = plot_nice_ticks(-4.865, 102.165, 6, 0, t, 32, &step);
    check_true("ticks inside -4.9..102.2 -> 0..100 by 20",
               n == 6 && t[0] == 0 && fabs(t[5] - 100) < 1e-12);

    n = plot_nice_ticks(-2.5, 25.6, 6, 0, t, 32, &step);
    check_true("ticks inside -2.5..25.6 -> 0,5,...,25", n == 6 && t[0] == 0 && step == 5 &&
                                                             fabs(t[5] - 25) < 1e-12);

    n = plot_nice_ticks(0.1, 0.3, 2, 0, t, 32, &step);
    check_true("ticks 0.1..0.3 keep both ends (3 ticks of 0.1)",
               n == 3 && fabs(t[0] - 0.1) < 1e-12 && fabs(t[2] - 0.3) < 1e-12);

    n = plot_nice_ticks(0, 10, 4, 1, t, 32, &step);
    check_true("ticks 0..10 with 4 intervals -> step 2.5", n == 5 && step == 2.5);

    n = plot_nice_ticks(-0.0123, 0.0371, 6, 1, t, 32, &step);
    check_true("ticks -0.0123..0.0371 -> step 0.01 from -0.02 to 0.04",
               n == 7 && fabs(step - 0.01) < 1e-15 && fabs(t[0] + 0.02) < 1e-12);

    check_true("no ticks for an empty range", plot_nice_ticks(1, 1, 5, 1, t, 32, NULL) == 0);
    check_true("no ticks for NaN", plot_nice_ticks(NAN, 1, 5, 1, t, 32, NULL) == 0);

    char buf[48];
    check_true("format -5 (U+2212)", !strcmp(plot_format_tick(buf, -5, 5), "\xe2\x88\x92" "5"));
    check_true("format 2.5 step 2.5", !strcmp(plot_format_tick(buf, 2.5, 2.5), "2.5"));
    check_true("format 5 step 2.5 -> 5.0", !strcmp(plot_format_tick(buf, 5, 2.5), "5.0"));
    check_true("format 0.1+0.2 step 0.1", !strcmp(plot_format_tick(buf, 0.1 + 0.2, 0.1), "0.3"));
    check_true("format -1e-17 step 0.1 is 0.0 (no -0)",
               !strcmp(plot_format_tick(buf, -1e-17, 0.1), "0.0"));
    check_true("format 100 step 20", !strcmp(plot_format_tick(buf, 100, 20), "100"));
    check_true("format 0.25 step 0.25", !strcmp(plot_format_tick(buf, 0.25, 0.25), "0.25"));
}

/* Pixels within a small colour distance of `c`. */
static size_t count_colour(const unsigned char *rgb, size_t n_px, plot_rgb c)
{
    size_t n = 0;
    for (size_t i = 0; i < n_px; i++) {
        const unsigned char *p = rgb + 3 * i;
        n += abs(p[0] - c.r) + abs(p[1] - c.g) + abs(p[2] - c.b) < 40;
    }
    return n;
}

static double variance(const unsigned char *rgb, size_t n_px)
{
    double sum = 0, sum2 = 0;
    for (size_t i = 0; i < 3 * n_px; i++) {
        sum += rgb[i];
        sum2 += (double)rgb[i] * rgb[i];
    }
    double mean = sum / (3.0 * n_px);
    return sum2 / (3.0 * n_px) - mean * mean;
}

/* Reads a PNG back and checks size, content and the colours expected in it. */
static void check_png(const char *name, const char *path, int want_w, int want_h,
                      const int *colours, int n_colours)
{
    core_error err;
    core_error_clear(&err);
    unsigned char *rgb = NULL;
    int w = 0, h = 0;
    char what[256];
    snprintf(what, sizeof what, "%s: PNG reads back", name);
    if (!check_true(what, plot_png_read_rgb(path, &rgb, &w, &h, &err) == 0)) {
        printf("     %s\n", err.message);
        return;
    }
    snprintf(what, sizeof what, "%s: size %dx%d", name, want_w, want_h);
    check_true(what, w == want_w && h == want_h);
    size_t n_px = (size_t)w * h;
    snprintf(what, sizeof what, "%s: pixel variance (not blank)", name);
    check_below(what, 100.0, variance(rgb, n_px));
    snprintf(what, sizeof what, "%s: black text/axes pixels", name);
    check_below(what, 2000, (double)count_colour(rgb, n_px, plot_palette(PLOT_BLACK)));
    for (int i = 0; i < n_colours; i++) {
        snprintf(what, sizeof what, "%s: series colour %d present", name, colours[i]);
        check_below(what, 100, (double)count_colour(rgb, n_px, plot_palette(colours[i])));
    }
    free(rgb);
}

static int build_and_write(const char *path, core_error *err)
{
    plot_figure *fig = plot_figure_create(640, 480, 1, 1, err);
    if (!fig)
        return -1;
    double x[200], y[200], ym[20], xm[20];
    for (int i = 0; i < 200; i++) {
        x[i] = i * 0.05;
        y[i] = sin(x[i]);
    }
    for (int i = 0; i < 20; i++) {
        xm[i] = i * 0.5;
        ym[i] = cos(xm[i]);
    }
    plot_panel *p = plot_figure_panel(fig, 0, 0);
    plot_panel_set_title(p, "Test figure");
    plot_panel_set_xlabel(p, "time (s)");
    plot_panel_set_ylabel(p, "value (mm)");
    plot_style line = plot_style_line(PLOT_BLUE);
    plot_style marks = plot_style_markers(PLOT_VERMILLION, PLOT_MARKER_X);
    int rc = plot_panel_add_series(p, 200, x, y, "sin", &line, err) ||
             plot_panel_add_series(p, 20, xm, ym, "cos", &marks, err) ||
             plot_figure_write_png(fig, path, err);
    plot_figure_destroy(fig);
    return rc ? -1 : 0;
}

static void check_figure(void)
{
    core_error err;
    core_error_clear(&err);
    char a[600], b[600];
    snprintf(a, sizeof a, "%s/basic_a.png", out_dir);
    snprintf(b, sizeof b, "%s/basic_b.png", out_dir);
    check_true("basic figure written", build_and_write(a, &err) == 0);
    check_true("basic figure written again", build_and_write(b, &err) == 0);
    int colours[2] = {PLOT_BLUE, PLOT_VERMILLION};
    check_png("basic", a, 640, 480, colours, 2);
    check_true("same input -> byte-identical PNG", check_same_bytes(a, b));

    check_true("figure of 10x10 px rejected", plot_figure_create(10, 10, 1, 1, &err) == NULL &&
                                                  err.status == CORE_EXIT_FAILURE);
    plot_figure *tiny = plot_figure_create(64, 64, 4, 4, &err);
    core_error_clear(&err);
    check_true("panels too small for their labels is an error",
               tiny && plot_figure_render(tiny, &err) != 0 && strstr(err.message, "too small"));
    plot_figure_destroy(tiny);
    FILE *fp = fopen(b, "wb");
    if (fp) {
        fputs("not a png", fp);
        fclose(fp);
    }
    unsigned char *rgb = NULL;
    int w, h;
    core_error_clear(&err);
    check_true("garbage PNG is an error", plot_png_read_rgb(b, &rgb, &w, &h, &err) != 0 &&
                                              strstr(err.message, "basic_b.png") != NULL);
}

static void check_seed_figures(void)
{
    core_error err;
    core_error_clear(&err);
    enum { N = 600 };
    static double t[N], cur[N], eps[N], eps_m[N], tx[N], ty[N], mx[N], my[N], eee[N], cfg[N];
    for (int i = 0; i < N; i++) {
        t[i] = -1 + i * 0.02;
        int on = t[i] > 0 && t[i] < 6;
        cur[i] = on ? 0.198 : 0.038;
        eps_m[i] = 0.0456 - (on ? 0.044 * (1 - exp(-t[i])) : 0);
        eps[i] = eps_m[i] + 0.001 * sin(3 * t[i]);
        tx[i] = 100 - (on ? 30 * (1 - exp(-t[i])) : 0);
        ty[i] = on ? 50 * (1 - exp(-t[i])) : 0;
        mx[i] = tx[i] + 1;
        my[i] = ty[i] - 2;
        eee[i] = hypot(1, 2);
        cfg[i] = 1.2;
    }
    char path[600];
    plot_trace c = {N, t, cur}, m = {N, t, eps}, mm = {N, t, eps_m};
    snprintf(path, sizeof path, "%s/linear.png", out_dir);
    check_true("linear figure", plot_fig_linear_strain(path, "Linear", &c, &m, &mm, &err) == 0);
    int lin_colours[2] = {PLOT_BLUE, PLOT_VERMILLION};
    check_png("linear", path, 640, 640, lin_colours, 2);

    snprintf(path, sizeof path, "%s/tip.png", out_dir);
    check_true("tip figure",
               plot_fig_tip_errors(path, NULL, N, t, tx, ty, mx, my, eee, cfg, &err) == 0);
    int tip_colours[3] = {PLOT_VERMILLION, PLOT_BLUE, PLOT_ORANGE};
    check_png("tip", path, 640, 880, tip_colours, 3);

    double sx[2][11], sy[2][11];
    for (int k = 0; k < 2; k++)
        for (int j = 0; j <= 10; j++) {
            double kappa = k ? 0.0137 : 0.002, s = 10.0 * j;
            sx[k][j] = sin(kappa * s) / kappa;
            sy[k][j] = (1 - cos(kappa * s)) / kappa;
        }
    plot_shape tracked[2] = {{11, sx[0], sy[0]}, {11, sx[1], sy[1]}};
    const char *labels[2] = {"initial", "max. deformation"};
    snprintf(path, sizeof path, "%s/config.png", out_dir);
    check_true("configuration figure",
               plot_fig_configurations(path, "Configurations", 2, tracked, tracked, labels,
                                       &err) == 0);
    int cfg_colours[2] = {PLOT_BLUE, PLOT_VERMILLION};
    check_png("configurations", path, 640, 560, cfg_colours, 2);

    plot_trace a = {N, t, tx}, b = {N, t, ty}, ang = {N, t, cfg};
    snprintf(path, sizeof path, "%s/sensing.png", out_dir);
    check_true("sensing figure",
               plot_fig_sensing(path, NULL, &a, &b, &ang, &a, &b, &ang, &err) == 0);
    int sens_colours[1] = {PLOT_BLUE};
    check_png("sensing", path, 640, 880, sens_colours, 1);
    if (err.status)
        printf("     %s\n", err.message);
}

/* Dots everywhere but the lower-left corner: the automatic legend must go
 * there and hide none of them, so the blue pixel count is the same as
 * without a legend (whose one entry is not blue). Also exercises a 2 x 2 grid of panels. */
static size_t blue_pixels_of(plot_legend_loc loc, const char *path)
{
    core_error err;
    core_error_clear(&err);
    plot_figure *fig = plot_figure_create(800, 600, 2, 2, &err);
    if (!fig)
        return 0;
    double x[100], y[100];
    size_t n = 0;
    for (int i = 0; i < 10; i++)
        for (int j = 0; j < 10; j++)
            if (i >= 4 || j >= 4) {
                x[n] = i / 9.0;
                y[n++] = j / 9.0;
            }
    plot_style dots = plot_style_markers(PLOT_BLUE, PLOT_MARKER_DOT);
    for (int k = 0; k < 4; k++) {
        plot_panel *p = plot_figure_panel(fig, k / 2, k % 2);
        plot_panel_set_legend(p, loc);
        plot_panel_set_ylim(p, -0.05, 1.05);
        plot_panel_set_xlim(p, -0.05, 1.05);
        plot_panel_add_series(p, n, x, y, NULL, &dots, &err);
        /* the legend's only entry: a vermillion line outside the view, so
           that the legend itself adds no blue */
        double lx[2] = {5, 6};
        plot_style line = plot_style_line(PLOT_VERMILLION);
        plot_panel_add_series(p, 2, lx, lx, "off-view line", &line, &err);
    }
    size_t count = 0;
    if (plot_figure_write_png(fig, path, &err) == 0) {
        int w, h;
        const unsigned char *rgb = plot_figure_pixels(fig, &w, &h);
        count = count_colour(rgb, (size_t)w * h, plot_palette(PLOT_BLUE));
    }
    plot_figure_destroy(fig);
    return count;
}

static void check_legend_placement(void)
{
    char path[600];
    snprintf(path, sizeof path, "%s/legend_none.png", out_dir);
    size_t without = blue_pixels_of(PLOT_LEGEND_NONE, path);
    snprintf(path, sizeof path, "%s/legend_best.png", out_dir);
    size_t with = blue_pixels_of(PLOT_LEGEND_BEST, path);
    snprintf(path, sizeof path, "%s/legend_upper_right.png", out_dir);
    size_t forced = blue_pixels_of(PLOT_LEGEND_UPPER_RIGHT, path);
    check_below("2x2 figure has data pixels", 1000, (double)without);
    check_near("best legend hides no data (blue px with / without)", (double)with,
               (double)without, 0);
    check_below("a legend forced over the data does hide some (test can fail)",
                (double)forced, (double)without - 50);
}

/* Ground truth: a flat gray frame, one marker at a known place. */
static void check_overlay(void)
{
    core_error err;
    core_error_clear(&err);
    enum { W = 160, H = 120 };
    static unsigned char gray[W * H], rgb[W * H * 3];
    memset(gray, 100, sizeof gray);
    double mx[2] = {40, NAN}, my[2] = {30, NAN};
    double bx[2] = {10, 150}, by[2] = {100, 100};
    plot_overlay *ov = plot_overlay_create(W, H, &err);
    if (!check_true("overlay created", ov != NULL))
        return;
    check_true("overlay drawn",
               plot_overlay_draw(ov, gray, W, 2, mx, my, 2, bx, by, rgb, &err) == 0);
    const unsigned char *far = rgb + (10 * W + 100) * 3;
    check_true("far pixel keeps the video gray", far[0] == 100 && far[1] == 100 && far[2] == 100);
    const unsigned char *centre = rgb + (30 * W + 40) * 3;
    check_true("marker centre keeps the video gray", centre[0] == 100 && centre[2] == 100);
    /* ring radius 6 px, 2 px wide: the pixel 6 px right of the centre is on it */
    plot_rgb sky = plot_palette(PLOT_SKY);
    const unsigned char *on_ring = rgb + (30 * W + 46) * 3;
    check_true("marker ring drawn in sky blue", abs(on_ring[0] - sky.r) + abs(on_ring[1] - sky.g) +
                                                      abs(on_ring[2] - sky.b) < 60);
    plot_rgb verm = plot_palette(PLOT_VERMILLION);
    const unsigned char *on_beam = rgb + (100 * W + 80) * 3;
    check_true("beam line drawn in vermillion", abs(on_beam[0] - verm.r) +
                                                     abs(on_beam[1] - verm.g) +
                                                     abs(on_beam[2] - verm.b) < 60);
    plot_overlay_destroy(ov);
}

int main(int argc, char **argv)
{
    snprintf(out_dir, sizeof out_dir, "%s", argc > 1 ? argv[1] : "/tmp/smalab-plot-test");
    core_error err;
    core_error_clear(&err);
    if (core_mkdir_p(out_dir, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    check_ticks();
    check_figure();
    check_seed_figures();
    check_legend_placement();
    check_overlay();
    return check_exit_status();
}
