/* Tests of samples/ (smalab sample): determinism, the written formats read
 * back through the readers of the other stages (capture's sidecar and
 * video reader, core's manifest loader, sync's power-log reader), and the
 * truth checked against independent references (the arc geometry, the
 * exposure window, the resistivity law).
 *
 * usage: test_samples determinism SMALAB | formats | truth | linear | multirate */
#include "capture.h"
#include "check.h"
#include "samples.h"
#include "sync.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char root[4096];

static int generate_at(const char *name, const char *sub, uint64_t seed, samples_log_format log,
                       int standin, double post_fps, char *dir, size_t dir_size)
{
    samples_options o;
    samples_options_default(&o, name);
    o.post_fps = post_fps;
    if (post_fps > 0)
        o.shutter_s = 1.0 / 800;
    o.seed = seed;
    o.log = log;
    o.width = 320;
    o.height = 256;
    o.duration_s = 2.0;
    o.standin_motion = standin;
    snprintf(dir, dir_size, "%s/%s", root, sub);
    core_error err;
    core_error_clear(&err);
    int rc = samples_generate(&o, dir, &err);
    if (rc)
        printf("generate %s: %s\n", name, err.message);
    return rc;
}

static int generate(const char *name, const char *sub, uint64_t seed, samples_log_format log,
                    int standin, char *dir, size_t dir_size)
{
    return generate_at(name, sub, seed, log, standin, 0, dir, dir_size);
}

static long read_file(const char *path, unsigned char **out)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return -1;
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    *out = malloc((size_t)n + 1);
    if (fread(*out, 1, (size_t)n, fp) != (size_t)n)
        n = -1;
    fclose(fp);
    return n;
}

static cJSON *truth_of(const char *dir)
{
    char path[8400];
    snprintf(path, sizeof path, "%s/truth.json", dir);
    core_error err;
    core_error_clear(&err);
    return core_json_read(path, &err);
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static double at(const cJSON *frame, const char *key, int j)
{
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(frame, key), j);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* --- determinism ------------------------------------------------------------ */

/* Runs `smalab sample` (a fresh process, as users run it). */
static int run_cli(const char *smalab, const char *sub, const char *seed, const char *duration,
                   char *dir, size_t size)
{
    snprintf(dir, size, "%s/%s", root, sub);
    char cmd[8400];
    snprintf(cmd, sizeof cmd,
             "'%s' sample unimorph-step -o '%s' --seed %s --size 320x256 --duration %s 2>/dev/null",
             smalab, dir, seed, duration);
    return system(cmd);
}

static void test_determinism(const char *smalab)
{
    char a[4200], b[4200], c[4200];
    check_true("smalab sample A", run_cli(smalab, "a", "7", "1.5", a, sizeof a) == 0);
    check_true("smalab sample B (same seed)", run_cli(smalab, "b", "7", "1.5", b, sizeof b) == 0);
    check_true("smalab sample C (other seed)", run_cli(smalab, "c", "8", "1.5", c, sizeof c) == 0);
    DIR *d = opendir(a);
    int files = 0, identical = 1;
    struct dirent *e;
    while (d && (e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char pa[8400], pb[8400];
        snprintf(pa, sizeof pa, "%s/%s", a, e->d_name);
        snprintf(pb, sizeof pb, "%s/%s", b, e->d_name);
        unsigned char *x = NULL, *y = NULL;
        long nx = read_file(pa, &x), ny = read_file(pb, &y);
        int same = nx >= 0 && nx == ny && memcmp(x, y, (size_t)nx) == 0;
        printf("  %s: %ld bytes %s\n", e->d_name, nx, same ? "identical" : "DIFFERENT");
        identical &= same;
        files++;
        free(x);
        free(y);
    }
    if (d)
        closedir(d);
    check_near("files written (mov, txt, dlog, 2 yaml, truth), no temporaries", files, 6, 0);
    check_true("same seed: byte-identical files", identical);
    unsigned char *x = NULL, *y = NULL;
    char pa[8400], pc[8400];
    snprintf(pa, sizeof pa, "%s/truth.json", a);
    snprintf(pc, sizeof pc, "%s/truth.json", c);
    long nx = read_file(pa, &x), nc = read_file(pc, &y);
    check_true("other seed: different truth", nx != nc || memcmp(x, y, (size_t)nx) != 0);
    free(x);
    free(y);
    /* Bad usage: exit status 2 and nothing written. */
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "'%s' sample no-such-sample -o '%s/bad' 2>/dev/null", smalab, root);
    int st = system(cmd);
    check_true("unknown sample: exit status 2", WIFEXITED(st) && WEXITSTATUS(st) == 2);
    struct stat sb;
    snprintf(pa, sizeof pa, "%s/bad", root);
    check_true("unknown sample: no folder written", stat(pa, &sb) != 0);
}

/* --- formats -------------------------------------------------------------- */

/* The video, sidecar and manifests of a generated recording, through the
 * readers of capture/ and core/. */
static void check_recording(const char *dir, long want_frames)
{
    core_recording rec;
    core_error err;
    core_error_clear(&err);
    int rc = core_recording_load(&rec, dir, &err);
    check_true("recording.yaml + actuator.yaml load", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    check_true("manifest: tag family", strcmp(rec.tag_family, "tag36h11") == 0);
    capture_clock clk;
    check_true("sidecar found next to the video",
               capture_clock_for_video(rec.video_path, 0, &clk, &err) == 0);
    check_near("sidecar: Frame Rate", capture_clock_fps(&clk, 0), 100, 0);
    check_near("sidecar: Shutter 1/500", clk.shutter_s, 0.002, 1e-12);
    check_near("sidecar: Frame count", (double)clk.frame_count, (double)want_frames, 0);
    check_near("sidecar: Horizontal", clk.width, 320, 0);
    check_near("sidecar: Vertical", clk.height, 256, 0);
    capture_reader *r = capture_open(rec.video_path, &err);
    check_true("video opens", r != NULL);
    if (r) {
        capture_frame f;
        while (capture_read(r, &f, &err) == 1)
            ;
        check_near("decoded frames = Frame count", (double)capture_frames_read(r),
                   (double)want_frames, 0);
        check_true("H.264", strcmp(capture_codec_fourcc(r), "avc1") == 0 ||
                                strcmp(capture_codec_fourcc(r), "h264") == 0);
        char warning[8192];
        check_true("no frame-count warning",
                   capture_clock_check_count(&clk, capture_frames_read(r), rec.video_path, warning,
                                             sizeof warning) == 0);
        capture_close(r);
    }
    core_recording_free(&rec);
}

typedef struct log_check {
    size_t n;
    double first_current, max_current, t_peak;
} log_check;

static int on_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    (void)err;
    log_check *lc = user;
    for (size_t i = 0; i < c->n; i++) {
        double I = c->values[i];
        if (lc->n == 0)
            lc->first_current = I;
        if (I > lc->max_current)
            lc->max_current = I;
        if (lc->t_peak < 0 && I > 0.118)
            lc->t_peak = c->time_s[i];
        lc->n++;
    }
    return 0;
}

static void check_log(const char *dir, const char *file, samples_log_format fmt,
                      const cJSON *truth)
{
    char path[8400];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    int rc = sync_log_open(&info, path, &err);
    check_true("sync reads the power log", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    static const sync_log_format want[] = {SYNC_LOG_DLOG, SYNC_LOG_N6705_CSV, SYNC_LOG_14585A_CSV};
    check_true("format detected from content", info.format == want[fmt]);
    double interval = num(truth, "log_sample_interval_s");
    check_near("sample interval", info.interval_s, interval, 1e-12);
    double ticks = interval / 20.48e-6;
    check_near("interval is a multiple of 20.48 us", ticks, round(ticks), 1e-6);
    check_near("columns: total V, current, two taps", (double)info.n_columns, 4, 0);
    if (fmt == SAMPLES_LOG_DLOG)
        check_near("dlog: header count = frames in the file", (double)info.header_count,
                   (double)info.n_samples, 0);
    core_channel_ref ref = {1, ""};
    if (fmt == SAMPLES_LOG_14585A_CSV)
        snprintf(ref.name, sizeof ref.name, "File1 Instrument A Channel 1 Current Avg"), ref.output = 0;
    int col = sync_log_find(&info, &ref, SYNC_QUANTITY_CURRENT, &err);
    check_true("current column found", col >= 0);
    if (col < 0)
        return;
    log_check lc = {0, 0, 0, -1};
    check_true("log streams", sync_log_stream(&info, &col, 1, -INFINITY, on_chunk, &lc, &err) == 0);
    check_near("current starts at the 38 mA floor", lc.first_current, 0.038, 0.001);
    check_near("current peaks at 198 mA", lc.max_current, 0.198, 0.001);
    double lead = num(truth, "waveform_start_log_s");
    check_true("log starts 1-3 s before the waveform", lead >= 1 && lead <= 3);
    check_near("step found at the true log time of the waveform start", lc.t_peak, lead,
               interval * 1.01);
}

static void test_formats(void)
{
    static const char *const files[] = {"default.dlog", "datalog.csv", "waveform.csv"};
    for (int f = 0; f < 3; f++) {
        char dir[4200], sub[32];
        snprintf(sub, sizeof sub, "fmt%d", f);
        printf("-- log format %s\n", samples_log_format_name((samples_log_format)f));
        if (generate("unimorph-step", sub, 3, (samples_log_format)f, f != 0, dir, sizeof dir)) {
            check_true("generate", 0);
            continue;
        }
        cJSON *truth = truth_of(dir);
        check_true("truth.json parses", truth != NULL);
        check_recording(dir, 200);
        check_log(dir, files[f], (samples_log_format)f, truth);
        cJSON_Delete(truth);
    }

    /* The raw layouts, byte by byte, on a known 2-sample log. */
    samples_log_column cols[3] = {{1, 0}, {1, 1}, {2, 0}};
    double v[6] = {1.5, 0.038, 0.25, 2.0, 0.198, -0.125};
    core_error err;
    core_error_clear(&err);
    char path[8400];
    snprintf(path, sizeof path, "%s/raw.dlog", root);
    samples_log_write(path, SAMPLES_LOG_DLOG, 49 * 20.48e-6, 2, 3, cols, v, &err);
    unsigned char *b = NULL;
    long n = read_file(path, &b);
    const char *end = n > 0 ? strstr((const char *)b, "</dlog>\n") : NULL;
    check_true("dlog: header ends with </dlog> line", end != NULL);
    if (end) {
        const unsigned char *p = (const unsigned char *)end + 8;
        long long count = 0;
        for (int i = 0; i < 8; i++)
            count = count << 8 | p[i];
        check_near("dlog: big-endian int64 sample count", (double)count, 2, 0);
        check_near("dlog: file size = header + 8 + 2 x 3 floats", (double)n,
                   (double)((p + 8 - b) + 24), 0);
        /* 2.0f is 0x40000000 and -0.125f is 0xBE000000, big-endian */
        check_true("dlog: big-endian float32, voltage before current, id order",
                   p[8 + 12] == 0x40 && p[8 + 13] == 0 && p[8 + 20] == 0xBE && p[8 + 23] == 0);
        check_true("dlog: <1ua> tag and sense flags",
                   strstr((const char *)b, "<1ua>") && strstr((const char *)b, "<sense_curr>1") &&
                       strstr((const char *)b, "<tint>0.00100352</tint>"));
    }
    free(b);
    snprintf(path, sizeof path, "%s/raw.csv", root);
    samples_log_write(path, SAMPLES_LOG_N6705_CSV, 49 * 20.48e-6, 2, 3, cols, v, &err);
    n = read_file(path, &b);
    b[n] = 0;
    check_true("n6705 csv: exact layout",
               strcmp((char *)b, "N6705B exported datalog\n\n\"Sample interval: 0.00100352\"\n"
                                 "\"Trigger sample: 0\"\n\"Date: Tue Sep  1 16:19:49 2020\"\n\n"
                                 "Sample,\"Volt avg 1\",\"Curr avg 1\",\"Volt avg 2\"\n"
                                 "0,1.5,0.038,0.25\n1,2,0.198,-0.125\n") == 0);
    free(b);
    snprintf(path, sizeof path, "%s/raw14585.csv", root);
    samples_log_write(path, SAMPLES_LOG_14585A_CSV, 5 * 20.48e-6, 2, 3, cols, v, &err);
    n = read_file(path, &b);
    b[n] = 0;
    check_true("14585a csv: exact layout (CRLF, exponents)",
               strcmp((char *)b, "14585A Exported Waveform\r\nSampling Period:0.0001024\r\n"
                                 "Date:09/01/2020 16:19:49\r\nTime,File1 Instrument A Channel 1 "
                                 "Voltage Avg,File1 Instrument A Channel 1 Current Avg,File1 "
                                 "Instrument A Channel 2 Voltage Avg\r\n"
                                 "0.0000000E+00,1.50000E+00,3.80000E-02,2.50000E-01\r\n"
                                 "1.0240000E-04,2.00000E+00,1.98000E-01,-1.25000E-01\r\n") == 0);
    free(b);
}

/* --- truth ---------------------------------------------------------------- */

static void test_truth(void)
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

static void test_multirate(void)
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


static void test_linear(void)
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
static void test_as_built(void)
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

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "determinism";
    snprintf(root, sizeof root, "/tmp/smalab_test_samples.%s.%ld", part, (long)getpid());
    mkdir(root, 0777);
    if (!strcmp(part, "determinism"))
        test_determinism(argc > 2 ? argv[2] : "smalab");
    else if (!strcmp(part, "formats"))
        test_formats();
    else if (!strcmp(part, "truth"))
        test_truth();
    else if (!strcmp(part, "linear"))
        test_linear();
    else if (!strcmp(part, "multirate"))
        test_multirate();
    else if (!strcmp(part, "as_built"))
        test_as_built();
    else
        check_true("known test part", 0);
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
    if (system(cmd) != 0)
        printf("could not remove %s\n", root);
    return check_exit_status();
}
