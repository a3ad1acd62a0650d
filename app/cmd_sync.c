/* smalab sync DIR [-o OUT]: LED + power-log alignment only (sync.json,
 * signals.csv), interfaces.md §2-3. */
#include "app.h"
#include "capture.h"
#include "core.h"
#include "sync.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void sync_usage(FILE *out)
{
    fprintf(out,
            "usage: smalab sync DIR [-o OUT]\n"
            "\n"
            "Aligns the power log of the recording in DIR (DIR/recording.yaml) with its\n"
            "video and writes, in OUT (default DIR/out):\n"
            "  sync.json    led_on_frame (fractional), capture_fps, log_zero_s, offset_s\n"
            "               (log time minus video time), confidence (0-1), and how they were\n"
            "               found (LED box and levels, waveform floor and fit, log format)\n"
            "  signals.csv  frame,time_s,current_A,<one column per named voltage>: the log\n"
            "               averaged over each frame's exposure; NaN outside the log\n"
            "\n"
            "The LED (sync.led: auto, or a box {x, y, w, h} in px) is dark, then lit from\n"
            "the waveform start; its switch-on is placed between frames from the partly\n"
            "lit first frame and the shutter time of the sidecar. The log zero\n"
            "(sync.log_zero) is the waveform start (the knee of the current's first\n"
            "rise above its floor), the logger's trigger sample, or a number of seconds.\n"
            "time_s is 0 at the sync zero; frame k is exposed around k / capture_fps per\n"
            "rate segment (the sidecar's rates, never the container's).\n"
            "\n"
            "Power logs: Keysight N6705 .dlog, N6705 CSV export, 14585A CSV export,\n"
            "recognised from their content. Exit status: 0 success, 2 bad usage or\n"
            "manifest, 1 any other failure (unreadable video or log, no LED found).\n");
}

static double clock_time(void *user, double frame)
{
    return capture_clock_time(user, frame);
}

/* One decoding pass feeding the LED detector. */
static int find_led(const core_recording *rec, const capture_clock *clk, sync_led_onset *led,
                    long *n_frames, core_error *err)
{
    sync_led_options opt = {.use_box = rec->led_mode == CORE_LED_BOX,
                            .shutter_s = clk->shutter_s,
                            .capture_fps = capture_clock_fps(clk, 0)};
    memcpy(opt.box, rec->led_box, sizeof opt.box);
    sync_led_detector *det = sync_led_create(&opt, err);
    if (!det)
        return -1;
    capture_reader *r = capture_open(rec->video_path, err);
    if (!r) {
        sync_led_destroy(det);
        return -1;
    }
    core_progress prog;
    long expected = clk->frame_count > 0 ? clk->frame_count : capture_container_frame_count(r);
    core_progress_start(&prog, "sync: LED", expected > 0 ? (double)expected : 0);
    capture_frame f;
    int rc;
    while ((rc = capture_read(r, &f, err)) == 1) {
        sync_led_feed(det, f.gray, f.width, f.height, f.stride, f.index);
        if (f.index % 64 == 0)
            core_progress_update(&prog, (double)f.index);
    }
    core_progress_finish(&prog);
    *n_frames = capture_frames_read(r);
    capture_close(r);
    char warning[512];
    if (rc == 0 && capture_clock_check_count(clk, *n_frames, rec->video_path, warning,
                                             sizeof warning))
        fprintf(stderr, "warning: %s\n", warning);
    if (rc == 0)
        rc = sync_led_finish(det, led, err);
    /* multi-rate: the shutter in frames at the rate where the LED switched on */
    double fps_on = rc == 0 ? capture_clock_fps(clk, led->led_on_frame) : opt.capture_fps;
    if (rc == 0 && fps_on != opt.capture_fps) {
        sync_led_set_capture_fps(det, fps_on);
        rc = sync_led_finish(det, led, err);
    }
    sync_led_destroy(det);
    if (rc)
        core_error_prefix(err, "%s: ", rec->video_path);
    return rc ? -1 : 0;
}

/* This run owns what it writes: the earlier run's sync.json and
 * signals.csv go first (a failed sync leaves none), and so do the products
 * made from them (the model, scores, figures and report: named on stderr).
 * 0, or the exit status with the error printed. */
static int remove_earlier_outputs(const char *out_dir, core_error *err)
{
    char removed[2048];
    if (app_remove_outputs(out_dir, 1u << APP_STAGE_SYNC, NULL, 0, err) ||
        app_remove_outputs(out_dir, APP_STAGES_PRODUCTS, removed, sizeof removed, err))
        return app_fail("sync", err);
    if (removed[0])
        fprintf(stderr, "smalab sync: removed the earlier run's %s from %s (made from the sync "
                        "this run replaces)\n", removed, out_dir);
    return 0;
}

int app_cmd_sync(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        sync_usage(stdout);
        return CORE_EXIT_OK;
    }
    app_args a;
    if (app_parse_args("sync", argc, argv, NULL, 0, &a))
        return CORE_EXIT_USAGE;
    if (a.n_positional != 1)
        return app_usage_error("sync", "expected one recording folder, got %zu",
                               (size_t)a.n_positional);
    core_recording rec;
    memset(&rec, 0, sizeof rec);
    int loaded = app_load_recording("sync", a.positional[0], &rec);
    if (loaded) {
        core_recording_free(&rec);
        return loaded;
    }
    char out_dir[4096];
    int status = app_output_dir("sync", rec.dir, a.out, out_dir, sizeof out_dir);
    core_error err;
    core_error_clear(&err);
    if (!status)
        status = remove_earlier_outputs(out_dir, &err);
    capture_clock clk;
    sync_led_onset led;
    sync_outputs o;
    memset(&o, 0, sizeof o);
    long n_frames = 0;
    /* A log that cannot be read fails before the video is decoded. */
    sync_log_info log;
    if (!status && !rec.power_log_path[0])
        core_error_set(&err, CORE_EXIT_USAGE, "%s: no power_log: sync needs one",
                       rec.manifest_path);
    if (!status && !err.status && sync_log_open(&log, rec.power_log_path, &err) == 0 &&
        sync_log_find(&log, &rec.current, SYNC_QUANTITY_CURRENT, &err) < 0)
        err.status = CORE_EXIT_USAGE; /* the manifest names a channel the log lacks */
    if (!status && err.status)
        status = app_fail("sync", &err);
    if (!status &&
        (capture_clock_for_video(rec.video_path, rec.capture_fps, &clk, &err) ||
         find_led(&rec, &clk, &led, &n_frames, &err) ||
         sync_align(&rec, &led, clock_time, &clk, capture_clock_fps(&clk, led.led_on_frame),
                    clk.shutter_s, (size_t)n_frames, &o, &err) ||
         sync_write_outputs(out_dir, &rec, &o, &led, &err)))
        status = app_fail("sync", &err);
    if (!status)
        fprintf(stderr,
                "smalab sync: LED on at frame %.3f (confidence %.2f), log zero %.6f s (%s), "
                "offset %.6f s; %ld of %ld frames inside the log\n",
                led.led_on_frame, led.confidence, o.result.log_zero_s, o.result.log_zero_method,
                o.result.offset_s, o.result.frames_covered, o.result.frames);
    sync_outputs_free(&o);
    core_recording_free(&rec);
    return status;
}
