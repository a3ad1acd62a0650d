/* Waveform start (hinge knee) and log/video alignment against rendered truth. */
#include "check.h"
#include "sync.h"
#include "util.h"

#include <cjson/cJSON.h>

#define DT 0.00100352 /* an N6705 interval: 49 x 20.48 us */

typedef enum { WAVE_STEP, WAVE_TRAPEZOID, WAVE_SINE } wave_kind;

/* `smalab sample` drives its 12 s videos with a 9.6 s sine; the bench's
 * example spec has 40 s. */
static double sine_period_s = 9.6;

/* The current the bench would drive: floor 38 mA, peak 198 mA. */
static double current_at(wave_kind kind, double start, double t)
{
    double u = t - start;
    if (u <= 0)
        return 0.038;
    switch (kind) {
    case WAVE_STEP:
        return 0.198;
    case WAVE_TRAPEZOID:
        return 0.038 + 0.16 * (u < 0.8 ? u / 0.8 : 1);
    case WAVE_SINE:
        /* model/ and samples/ drive a sine as floor + (peak - floor)(1 - cos)/2 */
        return 0.038 + 0.16 * (1 - cos(2 * M_PI * (u < sine_period_s / 2 ? u : sine_period_s / 2) /
                                       sine_period_s)) / 2;
    }
    return 0;
}

/* The logger's sample: the mean over its interval centred on its time
 * (computed by a fine Riemann sum, independent of the code under test). */
static double logged(wave_kind kind, double start, double t)
{
    double s = 0;
    for (int i = 0; i < 200; i++)
        s += current_at(kind, start, t - DT / 2 + DT * (i + 0.5) / 200);
    return s / 200;
}

static void write_n6705(const char *path, wave_kind kind, double start, double t_end,
                        double noise)
{
    FILE *fp = fopen(path, "w");
    fprintf(fp, "N6705C exported datalog\n\n\"Sample interval: %.8f\"\n\"Trigger sample: 0\"\n"
                "\"Date: Tue Sep  1 16:19:49 2020\"\n\nSample,\"Curr avg 1\",\"Volt avg 2\"\n",
            DT);
    for (long i = 0; (double)i * DT <= t_end; i++) {
        double c = logged(kind, start, (double)i * DT) + noise * rng_gauss();
        fprintf(fp, "%ld,%.9g,%.9g\n", i, c, 30 * c);
    }
    fclose(fp);
}

static void test_hinge(void)
{
    const double knee = 2.00123, slope = 0.02;
    size_t n = 4400;
    double *t = malloc(n * sizeof *t), *y = malloc(n * sizeof *y);
    for (int noisy = 0; noisy < 2; noisy++) {
        for (size_t i = 0; i < n; i++) {
            t[i] = (double)i * DT;
            y[i] = 0.038 + (t[i] > knee ? slope * (t[i] - knee) : 0) +
                   (noisy ? 2e-4 * rng_gauss() : 0);
        }
        sync_hinge fit;
        core_error err;
        core_error_clear(&err);
        check_true("hinge fits", sync_hinge_fit(t, y, n, SYNC_HINGE_LINE, &fit, &err) == 0);
        check_near(noisy ? "hinge knee, ramp 20 mA/s, noise 0.2 mA (s)" : "hinge knee, exact (s)",
                   fit.knee_s, knee, noisy ? 1e-3 : 1e-9);
        check_near("hinge slope", fit.b, slope, noisy ? 1e-3 : 1e-9);
        check_near("hinge floor", fit.floor, 0.038, noisy ? 2e-5 : 1e-12);
    }
    /* a parabola leaving the floor, as a (1 - cos) sine does */
    for (size_t i = 0; i < n; i++) {
        t[i] = (double)i * DT;
        y[i] = 0.038 + (t[i] > knee ? 0.05 * (t[i] - knee) * (t[i] - knee) : 0) + 1e-4 * rng_gauss();
    }
    sync_hinge fit;
    core_error err;
    core_error_clear(&err);
    check_true("parabola hinge fits", sync_hinge_fit(t, y, n, SYNC_HINGE_PARABOLA, &fit, &err) == 0);
    check_near("parabola hinge knee, 0.05 A/s^2, noise 0.1 mA (s)", fit.knee_s, knee, 1e-3);
    check_near("parabola coefficient (A/s^2)", fit.b, 0.05, 1e-3);
    free(t);
    free(y);
}

/* --- the (1 - cos) hinge against its direct definition ---------------- */

/* The COSINE hinge as first written: every evaluation sums the SSE directly
 * over all samples, in order (two cos per sample). sync_hinge_fit keeps
 * only what the knee determines between evaluations and skips the samples
 * left of the knee; it must give the same bits, so that sync.json and
 * signals.csv stay byte-identical. The search is the same golden section. */
typedef struct ref_cosine {
    const double *t, *y;
    size_t n;
    double tau, w_best;
} ref_cosine;

static double ref_cosine_sse(const ref_cosine *c, double tau, double w, double *a_out,
                             double *b_out)
{
    double s1 = 0, sxx = 0, sy = 0, sxy = 0, nn = (double)c->n;
    for (size_t i = 0; i < c->n; i++) {
        double x = c->t[i] > tau ? 1 - cos(w * (c->t[i] - tau)) : 0;
        s1 += x;
        sxx += x * x;
        sy += c->y[i];
        sxy += x * c->y[i];
    }
    double det = nn * sxx - s1 * s1;
    if (!(det > 1e-300))
        return INFINITY;
    double a = (sxx * sy - s1 * sxy) / det, b = (nn * sxy - s1 * sy) / det, sse = 0;
    for (size_t i = 0; i < c->n; i++) {
        double x = c->t[i] > tau ? 1 - cos(w * (c->t[i] - tau)) : 0;
        double e = c->y[i] - a - b * x;
        sse += e * e;
    }
    *a_out = a;
    *b_out = b;
    return sse;
}

static double ref_golden(double (*f)(ref_cosine *, double), ref_cosine *c, double lo, double hi,
                         int iterations, double *f_min)
{
    const double g = 0.6180339887498949;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = f(c, x1), f2 = f(c, x2);
    for (int it = 0; it < iterations && hi - lo > 1e-12 * (1 + fabs(hi)); it++) {
        if (f1 <= f2) {
            hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo);
            f1 = f(c, x1);
        } else {
            lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo);
            f2 = f(c, x2);
        }
    }
    double x = 0.5 * (lo + hi);
    if (f_min)
        *f_min = f(c, x);
    return x;
}

static double ref_at_rate(ref_cosine *c, double w)
{
    double a, b;
    return ref_cosine_sse(c, c->tau, w, &a, &b);
}

static double ref_w0;

static double ref_profile(ref_cosine *c, double tau)
{
    double sse;
    c->tau = tau;
    c->w_best = ref_golden(ref_at_rate, c, 0.3 * ref_w0, 3 * ref_w0, 40, &sse);
    return sse;
}

static void test_cosine_hinge_exact(void)
{
    size_t n = 1500;
    double *t = malloc(n * sizeof *t), *y = malloc(n * sizeof *y);
    const char *names[] = {"sine rise", "sine rise starting early", "ramp", "noise only"};
    for (int c = 0; c < 4; c++) {
        double knee = c == 1 ? 0.05 : 0.6;
        for (size_t i = 0; i < n; i++) {
            t[i] = (double)i * DT;
            double u = t[i] - knee;
            double rise = c == 2 ? 0.2 * u : 0.08 * (1 - cos(2 * M_PI * u / 9.6));
            y[i] = 0.038 + (u > 0 && c != 3 ? rise : 0) + 1.5e-4 * rng_gauss();
        }
        core_error err;
        core_error_clear(&err);
        sync_hinge sm, fit;
        char label[120];
        snprintf(label, sizeof label, "cosine hinge fits: %s", names[c]);
        check_true(label, sync_hinge_fit(t, y, n, SYNC_HINGE_SMOOTH, &sm, &err) == 0 &&
                              sync_hinge_fit(t, y, n, SYNC_HINGE_COSINE, &fit, &err) == 0);
        double span = t[n - 1] - sm.knee_s;
        ref_w0 = sm.b > 0 && sm.c < 0 ? sqrt(-12 * sm.c / sm.b) : 1.0 / span;
        ref_cosine r = {.t = t, .y = y, .n = n};
        double lo = fmax(t[0], sm.knee_s - 0.3 * span), hi = sm.knee_s + 0.3 * span, a, b;
        double tau = ref_golden(ref_profile, &r, lo, hi, 45, NULL);
        ref_profile(&r, tau);
        double sse = ref_cosine_sse(&r, tau, r.w_best, &a, &b);
        snprintf(label, sizeof label,
                 "cosine hinge, %s: knee, rate, floor, amplitude, rms bit-identical to the "
                 "direct sums",
                 names[c]);
        check_true(label, fit.knee_s == tau && fit.c == r.w_best && fit.floor == a &&
                              fit.b == b && fit.rms == sqrt(sse / (double)n));
        if (c == 0)
            check_near("cosine hinge knee, sine rise, noise 0.15 mA (s)", fit.knee_s, knee, 2e-3);
    }
    y[7] = NAN;
    core_error err;
    core_error_clear(&err);
    sync_hinge fit;
    check_true("hinge fit refuses a NaN sample, naming it",
               sync_hinge_fit(t, y, n, SYNC_HINGE_COSINE, &fit, &err) != 0 &&
                   strstr(err.message, "sample 7"));
    free(t);
    free(y);
}

static void test_waveform_start(double noise_A, double limit_s)
{
    const struct {
        wave_kind kind;
        const char *name;
    } cases[] = {{WAVE_STEP, "step"}, {WAVE_TRAPEZOID, "trapezoid (0.8 s ramp)"},
                 {WAVE_SINE, "sine (1 - cos)"}};
    for (int c = 0; c < 3; c++) {
        double worst = 0;
        for (int trial = 0; trial < 3; trial++) {
            double start = 2.0 + 0.000317 * trial + 0.2 * trial;
            const char *p = test_path("wave.csv");
            double tail = cases[c].kind == WAVE_SINE ? 0.4 * sine_period_s : 3;
            write_n6705(p, cases[c].kind, start, start + tail, noise_A);
            sync_log_info info;
            core_error err;
            core_error_clear(&err);
            sync_waveform_start ws;
            double zero = NAN;
            if (sync_log_open(&info, p, &err) ||
                sync_log_zero(&info, 0, CORE_LOG_ZERO_WAVEFORM, 0, &zero, &ws, NULL, NULL, &err)) {
                printf("     %s\n", err.message);
                worst = INFINITY;
                continue;
            }
            worst = fmax(worst, fabs(zero - start));
            if (trial == 0)
                check_near("floor current (A)", ws.floor_A, 0.038, 1e-4);
        }
        char name[160];
        snprintf(name, sizeof name, "waveform start error, %s, sine period %g s, noise %g mA (s)",
                 cases[c].name, sine_period_s, noise_A * 1e3);
        check_below(name, worst, limit_s);
    }
}

/* --- end to end: rendered LED video + log, against the true offset ---- */

static double video_time(void *user, double frame)
{
    return frame / *(const double *)user;
}

static void render_led(uint8_t *img, int w, int h, long k, double x_true, double s)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            double v = 25 + 2 * rng_gauss();
            if (x >= 50 && x < 58 && y >= 10 && y < 18)
                v += 200 * exposure_fraction((double)k, x_true, s);
            img[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)lround(v < 0 ? 0 : v > 255 ? 255 : v);
        }
}

static void test_alignment(double fps, double s, wave_kind kind, const char *name)
{
    double worst_ms = 0, worst_signal = 0;
    for (int trial = 0; trial < 3; trial++) {
        double x_true = 12.0 + 0.29 * trial + 0.07;   /* LED switch-on, frame axis */
        double start = 3.0 + 0.01234 + 0.1 * trial;  /* waveform start, log time */
        double offset_true = start - x_true / fps;
        long frames = 60;
        const char *p = test_path("align.csv");
        write_n6705(p, kind, start, start + (kind == WAVE_SINE ? 0.4 * sine_period_s : 1.5), 1.5e-4);
        sync_led_options opt = {.shutter_s = s / fps, .capture_fps = fps};
        core_error err;
        core_error_clear(&err);
        sync_led_detector *det = sync_led_create(&opt, &err);
        int w = 96, h = 64;
        uint8_t *img = malloc((size_t)w * (size_t)h);
        for (long k = 0; k < frames; k++) {
            render_led(img, w, h, k, x_true, s);
            sync_led_feed(det, img, w, h, (size_t)w, k);
        }
        free(img);
        sync_led_onset led;
        sync_log_info info;
        sync_waveform_start ws;
        double zero = NAN;
        int rc = sync_led_finish(det, &led, &err);
        sync_led_destroy(det);
        if (!rc)
            rc = sync_log_open(&info, p, &err) ||
                 sync_log_zero(&info, 0, CORE_LOG_ZERO_WAVEFORM, 0, &zero, &ws, NULL, NULL, &err);
        if (rc) {
            printf("     %s\n", err.message);
            worst_ms = INFINITY;
            continue;
        }
        double f = fps;
        double offset = zero - video_time(&f, led.led_on_frame);
        worst_ms = fmax(worst_ms, 1e3 * fabs(offset - offset_true));
        /* signals: the current averaged over each exposure */
        int cols[2] = {0, 1};
        double *out = malloc((size_t)frames * 2 * sizeof *out);
        size_t covered = 0;
        if (sync_signals_at_frames(&info, cols, 2, video_time, &f, offset, s / fps, (size_t)frames,
                                   out, &covered, NULL, &err) == 0) {
            for (long k = 0; k < frames; k++) {
                double c = 0; /* truth: the mean of the true current over the exposure */
                for (int i = 0; i < 400; i++)
                    c += current_at(kind, start,
                                    (double)k / fps + offset_true + (s / fps) * ((i + 0.5) / 400 - 0.5)) /
                         400;
                if (kind != WAVE_STEP || fabs((double)k - x_true) > 1)
                    worst_signal = fmax(worst_signal, fabs(out[2 * k] - c));
            }
            check_true("voltage column is 30 ohm x current",
                       fabs(out[2 * (frames - 1) + 1] - 30 * out[2 * (frames - 1)]) < 1e-6);
        }
        free(out);
    }
    char buf[160];
    snprintf(buf, sizeof buf, "alignment error, %s (ms)", name);
    check_below(buf, worst_ms, 1.0);
    snprintf(buf, sizeof buf, "frame-averaged current error, %s (A)", name);
    check_below(buf, worst_signal, 1e-3);
}

static void test_log_ends_early(void)
{
    const char *p = test_path("short.csv");
    write_n6705(p, WAVE_TRAPEZOID, 0.5, 1.0, 0);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    sync_log_open(&info, p, &err);
    double fps = 100, *out = malloc(200 * sizeof *out);
    size_t covered = 0;
    int col = 0;
    /* frames at log time k/100 + 0.2, window 10 ms: the log (0..~1.0 s) ends first */
    int rc = sync_signals_at_frames(&info, &col, 1, video_time, &fps, 0.2, 0.01, 200, out,
                                    &covered, NULL, &err);
    /* last sample: floor(1.0 / DT) * DT; frame k inside when 0.2 + k/100 + 0.005 <= it */
    double last = floor(1.0 / DT) * DT;
    double want = floor((last - 0.205) * 100 + 1e-9) + 1;
    check_true("short log: no error, a warning", rc == 0);
    check_near("short log: frames covered", (double)covered, want, 0);
    check_true("short log: NaN past the end", isnan(out[199]) && !isnan(out[0]));
    free(out);
}

/* The whole stage on a manifest-like recording: trigger and seconds zeros,
 * offset, sync.json and signals.csv. */
static void test_align_outputs(void)
{
    const char *p = test_path("rec.csv");
    write_n6705(p, WAVE_TRAPEZOID, 1.0, 3.0, 0);
    core_recording rec;
    memset(&rec, 0, sizeof rec);
    snprintf(rec.manifest_path, sizeof rec.manifest_path, "%s", test_path("recording.yaml"));
    snprintf(rec.power_log_path, sizeof rec.power_log_path, "%s", p);
    rec.current.output = 1;
    rec.n_voltages = 1;
    snprintf(rec.voltages[0].label, sizeof rec.voltages[0].label, "tap1");
    rec.voltages[0].ref.output = 2;
    rec.log_zero_mode = CORE_LOG_ZERO_TRIGGER;
    sync_led_onset led = {.led_on_frame = 10.25, .confidence = 0.9};
    double fps = 100;
    sync_outputs o;
    core_error err;
    core_error_clear(&err);
    int rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    if (rc)
        printf("     %s\n", err.message);
    check_true("sync_align with log_zero trigger", rc == 0);
    check_near("trigger zero: offset = 0 - led/fps (s)", o.result.offset_s, -0.1025, 1e-12);
    check_near("time_s of frame 10 (s)", o.time_s[10], -0.0025, 1e-12);
    /* frame 110: log time 1.1 - 0.1025 = 0.9975 s, before the ramp at 1 s */
    check_near("current at frame 110 is the floor (A)", o.values[2 * 110], 0.038, 1e-6);
    check_true("frames before the log (t < 0) are NaN", isnan(o.values[0]) && o.result.frames_covered == 120 - 11);
    check_true("outputs written", sync_write_outputs(test_dir, &rec, &o, &led, &err) == 0);
    core_error_clear(&err);
    cJSON *j = core_json_read(test_path("sync.json"), &err);
    check_true("sync.json has the contract's keys",
               j && cJSON_GetObjectItem(j, "led_on_frame") && cJSON_GetObjectItem(j, "capture_fps") &&
                   cJSON_GetObjectItem(j, "log_zero_s") && cJSON_GetObjectItem(j, "offset_s") &&
                   cJSON_GetObjectItem(j, "confidence"));
    check_near("sync.json offset_s", j ? cJSON_GetObjectItem(j, "offset_s")->valuedouble : NAN,
               -0.1025, 1e-9);
    cJSON_Delete(j);
    FILE *fp = fopen(test_path("signals.csv"), "r");
    char line[256] = "";
    size_t rows = 0;
    if (fp && fgets(line, sizeof line, fp))
        for (char buf[256]; fgets(buf, sizeof buf, fp);)
            rows++;
    if (fp)
        fclose(fp);
    check_true("signals.csv header", strcmp(line, "frame,time_s,current_A,tap1\n") == 0);
    check_near("signals.csv rows", (double)rows, 120, 0);
    sync_outputs_free(&o);
    /* a number of seconds, and a zero outside the log */
    rec.log_zero_mode = CORE_LOG_ZERO_SECONDS;
    rec.log_zero_s = 1.5;
    rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    check_near("seconds zero: offset (s)", rc ? NAN : o.result.offset_s, 1.5 - 0.1025, 1e-12);
    sync_outputs_free(&o);
    rec.log_zero_s = 99;
    core_error_clear(&err);
    rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    check_true("a zero outside the log is an error naming the file", rc != 0 && strstr(err.message, p));
    sync_outputs_free(&o);
    rec.log_zero_mode = CORE_LOG_ZERO_TRIGGER;
    rec.voltages[0].ref.output = 4;
    core_error_clear(&err);
    rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    printf("     %s\n", err.message);
    check_true("a voltage channel the log lacks: status 2, named", rc != 0 && err.status == 2 &&
                                                                        strstr(err.message, "tap1"));
    sync_outputs_free(&o);
    /* channels.current pointing at the voltage column (30 x the current, up
     * to ~6 V) with one 0.1 mm wire: limit 100 A/mm^2 x pi 0.1^2 / 4 = 0.7854 A */
    rec.voltages[0].ref.output = 2;
    rec.actuator.sma.diameter_m = 0.1e-3;
    rec.actuator.sma.wires = 1;
    core_error_clear(&err);
    rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    check_true("the real current passes the plausibility check", rc == 0);
    sync_outputs_free(&o);
    snprintf(rec.current.name, sizeof rec.current.name, "Volt avg 2");
    core_error_clear(&err);
    rc = sync_align(&rec, &led, video_time, &fps, fps, 0.002, 120, &o, &err);
    printf("     %s\n", err.message);
    check_true("a voltage column as the current: error with the column, value and limit",
               rc != 0 && err.status == 1 && strstr(err.message, "Volt avg 2") &&
                   strstr(err.message, "0.7854 A") && strstr(err.message, p));
    sync_outputs_free(&o);
}

/* A gap in the log (issue 19 item 7): a 14585A log at 1 ms with samples
 * missing from 1.0 to 1.1 s (100 intervals) and from 1.5 to 1.503 s (3
 * intervals, under the 5-interval limit). The value is v = t, so a window's
 * average is its centre wherever the log is the line through its samples. */
static void test_log_gap(void)
{
    const char *p = test_path("gap.csv");
    FILE *fp = fopen(p, "w");
    fprintf(fp, "Sampling Period: 0.001\nTime,Channel 1 Current Avg\n");
    for (int i = 0; i <= 2000; i++)
        if ((i <= 1000 || i >= 1100) && (i <= 1500 || i >= 1503))
            fprintf(fp, "%.3f,%.3f\n", i * 1e-3, i * 1e-3);
    fclose(fp);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    check_true("gap log opens", sync_log_open(&info, p, &err) == 0);
    double ws[4] = {0.5, 0.995, 1.05, 1.5005}, we[4] = {0.51, 0.9995, 1.06, 1.5015}, out[4];
    size_t covered = 0;
    int col = 0;
    sync_log_gaps gaps;
    check_true("gap: no error",
               sync_average_windows(&info, &col, 1, ws, we, 4, out, &covered, &gaps, &err) == 0);
    check_near("gap: one gap over 5 intervals (the 3-interval hole is none)", (double)gaps.count, 1, 0);
    check_near("gap: the limit, 5 intervals (s)", gaps.limit_s, 0.005, 1e-12);
    check_near("gap: the longest, 1.000 to 1.100 s (s)", gaps.longest_s, 0.1, 1e-9);
    check_near("gap: it starts at 1.000 s", gaps.longest_from_s, 1.0, 1e-12);
    check_near("gap: one frame touches it", (double)gaps.frames, 1, 0);
    check_near("gap: before it, the centre", out[0], 0.505, 1e-9);
    check_near("gap: a window ending just before it", out[1], 0.99725, 1e-9);
    check_true("gap: a window inside the 100-interval gap is NaN", isnan(out[2]));
    check_near("gap: a 3-interval hole is interpolated", out[3], 1.501, 1e-9);
    check_near("gap: frames covered", (double)covered, 3, 0);
}

/* A fuzzer's find: a 14585A log of wild values whose waveform-start fit
 * extrapolated its knee to -38,595 s, before the first sample, and was
 * returned as the log zero. A zero outside the log is an error. */
static void test_waveform_start_outside_log(void)
{
    static const char log[] =
        "14585A Exported Waveform\nSampling Period:3800\n"
        "Time,File1 Instrument A Channel 1 Current Avg\n"
        "0,0.0115254847\n"
        "3800,6.65055398e-33\n"
        "7600,2.51788564e-12\n"
        "11400,5.80516286e-31\n"
        "15200,-8.48425503e+17\n"
        "19000,-3.69731403e+28\n"
        "22800,7.03782423e+22\n"
        "26600,8.1150894e-08\n"
        "30400,6.41270759e-10\n"
        "34200,1.7750731e+28\n"
        "38000,3.69731403e+28\n"
        "41800,-3.69731403e+28\n"
        "45600,4.51521899e+27\n"
        "49400,1.00228998e-08\n"
        "53200,5.13813159e-10\n";
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    double zero = 0, first = 0, last = 0;
    sync_waveform_start ws;
    int rc = sync_log_open_buffer(&info, log, sizeof log - 1, "wild.csv", &err);
    check_true("wild log opens", rc == 0);
    if (rc)
        return;
    rc = sync_log_zero(&info, 0, CORE_LOG_ZERO_WAVEFORM, 0, &zero, &ws, &first, &last, &err);
    check_true("wild log: a waveform start outside the log is an error", rc != 0);
    check_true("wild log: the error names the file and the fitted time",
               strstr(err.message, "wild.csv") && strstr(err.message, "outside the log"));
}

int main(void)
{
    test_hinge();
    test_cosine_hinge_exact();
    test_waveform_start(1.5e-4, 1e-3); /* what `smalab sample` writes */
    /* A 40 s sine leaves the floor so gently that 0.1 mA of noise hides its
     * first second: measured 0.9-2 ms (near the 1 ms goal); bounded at 3 ms. */
    sine_period_s = 40;
    test_waveform_start(1e-4, 3e-3);
    sine_period_s = 9.6;
    test_alignment(100, 1.0, WAVE_TRAPEZOID, "100 fps, shutter 1/100, trapezoid");
    test_alignment(200, 1.0, WAVE_STEP, "200 fps, shutter 1/200, step");
    test_alignment(200, 0.8, WAVE_SINE, "200 fps, shutter 1/250, sine");
    test_log_ends_early();
    test_align_outputs();
    test_log_gap();
    test_waveform_start_outside_log();
    return check_exit_status();
}
