/* The sync stage on recordings written by `smalab sample` (samples/), in
 * the three log formats: LED onset, waveform start and offset against the
 * truth.json the generator wrote. */
#include "capture.h"
#include "check.h"
#include "samples.h"
#include "sync.h"
#include "util.h"

#include <cjson/cJSON.h>

static double clock_time(void *user, double frame)
{
    return capture_clock_time(user, frame);
}

static double truth_number(const cJSON *t, const char *key)
{
    const cJSON *v = cJSON_GetObjectItem(t, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* `shutter_s` 0: the sample's default (1/500 s); `crf` 0: the default 23. */
static void run_one_with(const char *name, samples_log_format log, double fps, double shutter_s,
                         int crf, const char *label)
{
    samples_options o;
    samples_options_default(&o, name);
    o.log = log;
    o.fps = fps;
    if (shutter_s > 0)
        o.shutter_s = shutter_s;
    if (crf > 0)
        o.crf = crf;
    o.duration_s = 1.6;
    o.width = 240;
    o.height = 192;
    o.standin_motion = 1;
    o.seed = 7;
    char dir[600];
    snprintf(dir, sizeof dir, "%s", test_path(label));
    core_error err;
    core_error_clear(&err);
    if (samples_generate(&o, dir, &err)) {
        printf("     %s\n", err.message);
        check_true(label, 0);
        return;
    }
    core_recording rec;
    memset(&rec, 0, sizeof rec);
    capture_clock clk;
    sync_led_detector *det = NULL;
    capture_reader *r = NULL;
    sync_led_onset led;
    sync_outputs out;
    memset(&out, 0, sizeof out);
    int rc = core_recording_load(&rec, dir, &err) ||
             capture_clock_for_video(rec.video_path, rec.capture_fps, &clk, &err);
    if (!rc) {
        sync_led_options opt = {.use_box = rec.led_mode == CORE_LED_BOX,
                                .shutter_s = clk.shutter_s,
                                .capture_fps = capture_clock_fps(&clk, 0)};
        det = sync_led_create(&opt, &err);
        r = det ? capture_open(rec.video_path, &err) : NULL;
        rc = !r;
    }
    capture_frame f;
    int got = 0;
    while (!rc && (got = capture_read(r, &f, &err)) == 1)
        sync_led_feed(det, f.gray, f.width, f.height, f.stride, f.index);
    long n = r ? capture_frames_read(r) : 0;
    rc = rc || got < 0 || sync_led_finish(det, &led, &err) ||
         sync_align(&rec, &led, clock_time, &clk, capture_clock_fps(&clk, led.led_on_frame),
                    clk.shutter_s, (size_t)n, &out, &err);
    char truth_path[700];
    snprintf(truth_path, sizeof truth_path, "%s/truth.json", dir);
    cJSON *t = rc ? NULL : core_json_read(truth_path, &err);
    if (rc || !t) {
        printf("     %s\n", err.message);
        check_true(label, 0);
    } else {
        char buf[200];
        snprintf(buf, sizeof buf, "%s: LED onset error (frames)", label);
        check_below(buf, fabs(led.led_on_frame - truth_number(t, "led_on_frame")), 0.1);
        snprintf(buf, sizeof buf, "%s: waveform start error (ms)", label);
        check_below(buf, 1e3 * fabs(out.result.log_zero_s - truth_number(t, "waveform_start_log_s")),
                    1.0);
        snprintf(buf, sizeof buf, "%s: alignment (offset) error (ms)", label);
        check_below(buf, 1e3 * fabs(out.result.offset_s - truth_number(t, "offset_s")), 1.0);
        snprintf(buf, sizeof buf, "%s: every frame inside the log", label);
        check_true(buf, out.result.frames_covered == n && n > 0);
    }
    cJSON_Delete(t);
    sync_outputs_free(&out);
    if (r)
        capture_close(r);
    sync_led_destroy(det);
    core_recording_free(&rec);
}

static void run_one(const char *name, samples_log_format log, double fps, const char *label)
{
    run_one_with(name, log, fps, 0, 0, label);
}

int main(void)
{
    run_one("unimorph-step", SAMPLES_LOG_DLOG, 100, "step-dlog-100fps");
    if (getenv("SMALAB_SANITIZED"))
        return check_exit_status(); /* one recording is enough under ASan */
    run_one("unimorph-trapezoid", SAMPLES_LOG_N6705_CSV, 200, "trapezoid-n6705-200fps");
    run_one("linear-sine", SAMPLES_LOG_14585A_CSV, 150, "sine-14585a-150fps");
    /* The shutter open the whole frame: the LED's partly lit first frame
     * decides the onset; at the high quality CRF 12 it reads within 0.1
     * frame (issue 17; CRF 23 read it 1.15 ms off through OpenCV). */
    run_one_with("linear-sine", SAMPLES_LOG_N6705_CSV, 100, 1.0 / 100, 12,
                 "sine-n6705-100fps-whole-frame-shutter-crf12");
    return check_exit_status();
}
