/* The truth of the rendered recordings (samples/) against independent
 * references: the arc geometry and the exposure window (unimorph), two
 * capture rates on the sidecar's clock, the linear rig's voltage law and an
 * actuator built off its drawing. Run through test_samples (its main and
 * helpers in test_samples.c). */
#include "capture.h"
#include "check.h"
#include "samples.h"
#include "samples_test.h"
#include "sync.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* --- truth ---------------------------------------------------------------- */

void test_truth(void)
{
    char dir[4200];
    if (generate("unimorph-step", "truth", 11, SAMPLES_LOG_DLOG, 1, dir, sizeof dir)) {
        check_true("generate", 0);
        return;
    }
    cJSON *t = truth_of(dir);
    check_true("truth.json parses", t != NULL);
    if (!t)
        return;
    const cJSON *frames = cJSON_GetObjectItemCaseSensitive(t, "frames");
    double fps = num(t, "capture_fps"), sh = num(t, "shutter_s");
    double mpp = num(t, "mm_per_px"), a = num(t, "axis_angle_rad");
    double ox = cJSON_GetArrayItem(cJSON_GetObjectItem(t, "origin_px"), 0)->valuedouble;
    double oy = cJSON_GetArrayItem(cJSON_GetObjectItem(t, "origin_px"), 1)->valuedouble;
    double kappa = num(t, "rest_curvature_per_mm");
    check_near("frames in truth", cJSON_GetArraySize(frames), 200, 0);

    /* The stand-in at rest is an arc of the rest curvature: the rendered
     * centroids must sit on it (px from the closed-form arc). */
    const cJSON *f0 = cJSON_GetArrayItem(frames, 0);
    double worst = 0, spacing_err = 0;
    for (int j = 0; j <= 10; j++) {
        double s = 10.0 * j, x = sin(kappa * s) / kappa, y = (1 - cos(kappa * s)) / kappa;
        double px = ox + (x * cos(a) + y * sin(a)) / mpp, py = oy + (x * sin(a) - y * cos(a)) / mpp;
        double e = hypot(at(f0, "x_px", j) - px, at(f0, "y_px", j) - py);
        worst = fmax(worst, e);
        if (j > 0) {
            double chord = hypot(at(f0, "x_mm", j) - at(f0, "x_mm", j - 1),
                                 at(f0, "y_mm", j) - at(f0, "y_mm", j - 1));
            spacing_err = fmax(spacing_err, fabs(chord - 2 * sin(5 * kappa) / kappa));
        }
    }
    check_below("rest: rendered centroid vs closed-form arc (px)", worst, 0.01);
    check_below("rest: marker spacing vs arc chord of 10 mm (mm)", spacing_err, 0.005);
    check_near("marker 0 at the beam-frame origin: x", at(f0, "x_mm", 0), 0, 0.003);
    check_near("marker 0 at the beam-frame origin: y", at(f0, "y_mm", 0), 0, 0.003);

    /* Spacing stays 10 mm of arc while bending: chord <= 10 mm, and >= the
     * chord of the tightest arc (80° over 100 mm). */
    double k_max = 80.0 * M_PI / 180 / 100, chord_min = 2 * sin(5 * k_max) / k_max;
    int spacing_ok = 1;
    for (int k = 0; k < cJSON_GetArraySize(frames); k++) {
        const cJSON *f = cJSON_GetArrayItem(frames, k);
        for (int j = 1; j <= 10; j++) {
            double chord = hypot(at(f, "x_mm", j) - at(f, "x_mm", j - 1),
                                 at(f, "y_mm", j) - at(f, "y_mm", j - 1));
            spacing_ok &= chord <= 10.0 + 0.01 && chord >= chord_min - 0.01;
        }
    }
    check_true("marker spacing is 10 mm of arc in every frame", spacing_ok);

    /* LED: the switch-on lies inside the first lit frame's exposure and
     * its lit fraction is the part of the exposure after it. */
    double on = num(t, "led_on_frame");
    int first = -1;
    for (int k = 0; k < cJSON_GetArraySize(frames) && first < 0; k++)
        if (num(cJSON_GetArrayItem(frames, k), "led_lit_fraction") > 0)
            first = k;
    double half = 0.5 * sh * fps;
    check_true("LED switch-on inside the first lit frame's exposure",
               first >= 0 && on > first - half && on < first + half);
    double lit = num(cJSON_GetArrayItem(frames, first), "led_lit_fraction");
    check_near("first lit fraction = exposure after switch-on", lit, (first + half - on) / (2 * half), 1e-9);
    check_true("first lit frame only partly lit", lit > 0 && lit < 1);
    check_near("offset_s = log - video time of the waveform start", num(t, "offset_s"),
               num(t, "waveform_start_log_s") - num(t, "waveform_start_video_s"), 1e-12);
    check_near("led_on_frame = fps x waveform start (video)", on,
               fps * num(t, "waveform_start_video_s"), 1e-9);

    /* The LED as seen in the decoded video: dark, partly lit, lit. */
    char video[8400];
    snprintf(video, sizeof video, "%s/%s", dir, cJSON_GetObjectItem(t, "video")->valuestring);
    const cJSON *led = cJSON_GetObjectItem(cJSON_GetObjectItem(t, "led"), "center_px");
    int lx = (int)lround(cJSON_GetArrayItem(led, 0)->valuedouble);
    int ly = (int)lround(cJSON_GetArrayItem(led, 1)->valuedouble);
    core_error err;
    core_error_clear(&err);
    capture_reader *r = capture_open(video, &err);
    double before = NAN, at_first = NAN, after = NAN;
    capture_frame f;
    while (r && capture_read(r, &f, &err) == 1) {
        double v = f.gray[(size_t)ly * f.stride + lx];
        if (f.index == first - 1)
            before = v;
        if (f.index == first)
            at_first = v;
        if (f.index == first + 2)
            after = v;
    }
    capture_close(r);
    printf("  LED pixel: %g (before), %g (first lit, fraction %.2f), %g (lit)\n", before, at_first,
           lit, after);
    check_below("LED dark before", before, 45);
    check_true("LED lit after", after > 150);
    check_near("first lit frame brightness ~ lit fraction", (at_first - before) / (after - before),
               lit, 0.15);
    cJSON_Delete(t);
}

/* --- two capture rates (newer sidecar schema) --------------------------- */

void test_multirate(void)
{
    char dir[4200];
    if (generate_at("unimorph-sine", "multirate", 4, SAMPLES_LOG_DLOG, 1, 400, dir, sizeof dir)) {
        check_true("generate", 0);
        return;
    }
    cJSON *t = truth_of(dir);
    char video[8400];
    snprintf(video, sizeof video, "%s/%s", dir, cJSON_GetObjectItem(t, "video")->valuestring);
    capture_clock clk;
    core_error err;
    core_error_clear(&err);
    check_true("sidecar clock", capture_clock_for_video(video, 0, &clk, &err) == 0);
    check_near("two rate segments", (double)clk.n_segments, 2, 0);
    /* 40 % of 2 s at 100 fps, the remaining 1.2 s at 400 fps */
    check_near("segment 2 starts at frame 80", (double)clk.segments[1].first_frame, 80, 0);
    check_near("frame count 80 + 480", (double)clk.frame_count, 560, 0);
    capture_reader *r = capture_open(video, &err);
    capture_frame f;
    while (r && capture_read(r, &f, &err) == 1)
        ;
    check_near("decoded frames", r ? (double)capture_frames_read(r) : -1, 560, 0);
    capture_close(r);
    const cJSON *frames = cJSON_GetObjectItem(t, "frames");
    double t_on = num(t, "waveform_start_video_s"), worst = 0;
    for (int k = 0; k < cJSON_GetArraySize(frames); k++)
        worst = fmax(worst, fabs(num(cJSON_GetArrayItem(frames, k), "time_s") + t_on -
                                 capture_clock_time(&clk, k)));
    check_below("truth frame times follow the sidecar's clock (s)", worst, 1e-12);
    check_near("led_on_frame on the multi-rate axis", num(t, "led_on_frame"),
               capture_clock_frame(&clk, t_on), 1e-9);
    cJSON_Delete(t);
}

/* --- linear rig and the voltage law --------------------------------------- */

typedef struct {
    double sum_i, sum_v;
    size_t n;
    double until;
} acc_t;

static int on_rows(void *u, const sync_log_chunk *c, core_error *e)
{
    (void)e;
    acc_t *a = u;
    for (size_t i = 0; i < c->n; i++) {
        if (c->time_s[i] > a->until)
            return SYNC_STREAM_STOP;
        a->sum_i += c->values[2 * i];
        a->sum_v += c->values[2 * i + 1];
        a->n++;
    }
    return 0;
}


void test_linear(void)
{
    char dir[4200];
    if (generate("linear-trapezoid", "linear", 5, SAMPLES_LOG_N6705_CSV, 0, dir, sizeof dir)) {
        check_true("generate", 0);
        return;
    }
    check_recording(dir, 200);
    cJSON *t = truth_of(dir);
    const cJSON *frames = cJSON_GetObjectItemCaseSensitive(t, "frames");
    check_true("motion from the project's model",
               strstr(cJSON_GetObjectItem(t, "motion_model")->valuestring, "model_linear_simulate") != NULL);
    /* The lower crimp sits at the stretched wire length (markers_mm on the unstrained wire). */
    int ok = 1;
    double min_x = 1e9, max_x = 0;
    for (int k = 0; k < cJSON_GetArraySize(frames); k++) {
        const cJSON *f = cJSON_GetArrayItem(frames, k);
        double want = 272.0 * (1 + num(f, "strain"));
        ok &= fabs(at(f, "x_mm", 1) - want) < 0.05 && fabs(at(f, "x_mm", 0)) < 0.02; /* blur */
        min_x = fmin(min_x, at(f, "x_mm", 1));
        max_x = fmax(max_x, at(f, "x_mm", 1));
    }
    check_true("lower crimp at 272 mm x (1 + strain) in every frame", ok);
    printf("  lower crimp moved %.2f mm in 2 s\n", max_x - min_x);
    check_true("lower crimp moves up while heated", max_x - min_x > 0.5);

    /* Tap voltage at rest against the resistivity law (3.14)-(3.16) from
     * the truth's wire state: R = rho l / A, l = 136 mm (1 + eps),
     * d = d0 (1 - nu eps). */
    char path[8400];
    snprintf(path, sizeof path, "%s/datalog.csv", dir);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    if (sync_log_open(&info, path, &err)) {
        check_true("log opens", 0);
        cJSON_Delete(t);
        return;
    }
    core_channel_ref cur = {1, ""}, tap = {2, ""};
    int cols[2] = {sync_log_find(&info, &cur, SYNC_QUANTITY_CURRENT, &err),
                   sync_log_find(&info, &tap, SYNC_QUANTITY_VOLTAGE, &err)};
    acc_t ac = {0, 0, 0, 0.8}; /* the log's first 0.8 s: floor current, wire at rest */
    sync_log_stream(&info, cols, 2, -INFINITY, on_rows, &ac, &err);
    const cJSON *f0 = cJSON_GetArrayItem(frames, 0);
    double xi = num(f0, "martensite_fraction"), T = num(f0, "temperature_C"), eps = num(f0, "strain");
    double rho = xi * (76.9e-8 + 0.134e-8 * T) + (1 - xi) * (70.7e-8 + 0.034e-8 * T);
    double d = 0.1e-3 * (1 - 0.33 * eps);
    double R = rho * 0.136 * (1 + eps) / (M_PI * d * d / 4);
    check_near("tap 1 resistance at rest (V/I) vs (3.14)-(3.16)", ac.sum_v / ac.sum_i, R, 0.01 * R);
    cJSON_Delete(t);
}

/* --- as built -------------------------------------------------------------- */

/* A linear wire built 5 % thicker than drawn, in a 25 °C room: the log's tap
 * resistance at rest follows the as-built diameter through (3.14)-(3.16),
 * actuator.yaml keeps the drawing, truth.json names both. */
void test_as_built(void)
{
    samples_options o;
    samples_options_default(&o, "linear-step");
    o.width = 320;
    o.height = 256;
    o.duration_s = 1.0;
    o.log = SAMPLES_LOG_N6705_CSV;
    snprintf(o.as_built, sizeof o.as_built, "sma.diameter_mm=x1.05,ambient_C=25");
    char dir[4200];
    snprintf(dir, sizeof dir, "%s/built", root);
    core_error err;
    core_error_clear(&err);
    if (!check_true("as-built sample generates", samples_generate(&o, dir, &err) == 0)) {
        printf("  %s\n", err.message);
        return;
    }
    char path[8400];
    snprintf(path, sizeof path, "%s/actuator.yaml", dir);
    core_actuator a;
    if (check_true("actuator.yaml loads", core_actuator_load(&a, path, &err) == 0)) {
        check_near("actuator.yaml keeps the nominal diameter (mm)", a.sma.diameter_m * 1e3, 0.1, 1e-12);
        core_actuator_free(&a);
    }
    cJSON *t = truth_of(dir);
    const cJSON *ab = cJSON_GetObjectItemCaseSensitive(t, "as_built");
    const cJSON *d_ab = cJSON_GetObjectItemCaseSensitive(ab, "sma.diameter_mm");
    check_near("truth: nominal diameter", num(d_ab, "nominal"), 0.1, 1e-12);
    check_near("truth: as-built diameter", num(d_ab, "as_built"), 0.105, 1e-12);
    check_near("truth: as-built room", num(cJSON_GetObjectItemCaseSensitive(ab, "ambient_C"), "as_built"), 25, 0);
    const cJSON *f0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(t, "frames"), 0);
    check_true("the wire rests near the as-built room (> 25 °C, < 30 °C)",
               num(f0, "temperature_C") > 25 && num(f0, "temperature_C") < 30);
    snprintf(path, sizeof path, "%s/datalog.csv", dir);
    sync_log_info info;
    if (!check_true("log opens", sync_log_open(&info, path, &err) == 0)) {
        cJSON_Delete(t);
        return;
    }
    core_channel_ref cur = {1, ""}, tap = {2, ""};
    int cols[2] = {sync_log_find(&info, &cur, SYNC_QUANTITY_CURRENT, &err),
                   sync_log_find(&info, &tap, SYNC_QUANTITY_VOLTAGE, &err)};
    acc_t ac = {0, 0, 0, 0.8};
    sync_log_stream(&info, cols, 2, -INFINITY, on_rows, &ac, &err);
    double xi = num(f0, "martensite_fraction"), T = num(f0, "temperature_C"), eps = num(f0, "strain");
    double rho = xi * (76.9e-8 + 0.134e-8 * T) + (1 - xi) * (70.7e-8 + 0.034e-8 * T);
    double d = 0.105e-3 * (1 - 0.33 * eps);
    double R = rho * 0.136 * (1 + eps) / (M_PI * d * d / 4);
    check_near("tap 1 resistance at rest vs (3.14)-(3.16) at the as-built diameter",
               ac.sum_v / ac.sum_i, R, 0.01 * R);
    cJSON_Delete(t);
    samples_options_default(&o, "unimorph-step");
    snprintf(o.as_built, sizeof o.as_built, "no_such_key=1");
    core_error_clear(&err);
    check_true("an unknown --as-built key is a usage error",
               samples_generate(&o, dir, &err) && err.status == CORE_EXIT_USAGE &&
                   strstr(err.message, "no_such_key"));
    snprintf(o.as_built, sizeof o.as_built, "offset_mm=x-1");
    core_error_clear(&err);
    check_true("an out-of-range as-built value is a usage error",
               samples_generate(&o, dir, &err) && err.status == CORE_EXIT_USAGE &&
                   strstr(err.message, "offset_mm"));
}

