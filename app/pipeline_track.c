/* pipeline_track.c — the measurement half of `smalab run`: ONE decoding
 * pass over the video feeding the tracker and the LED detector with the
 * same frame, then the alignment with the power log.
 *
 * Outputs (interfaces.md §3): xypts.csv, calibration.json (track stage);
 * sync.json, signals.csv, markers.csv (sync stage: markers.csv carries
 * time_s relative to the sync zero, so it is written once that is known).
 */
#include "app.h"
#include "capture.h"
#include "core.h"
#include "sync.h"
#include "tracking.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void app_measured_free(app_measured *m)
{
    core_marker_table_destroy(m->markers);
    sync_led_destroy(m->led);
    free(m->clock);
    free(m->calibration);
    free(m->current_A);
    free(m->voltages_V);
    memset(m, 0, sizeof *m);
}

static int open_led_detector(const core_recording *rec, const capture_clock *clk,
                             sync_led_detector **det, core_error *err)
{
    sync_led_options opt;
    memset(&opt, 0, sizeof opt);
    opt.use_box = rec->led_mode == CORE_LED_BOX;
    memcpy(opt.box, rec->led_box, sizeof opt.box);
    opt.shutter_s = clk->shutter_s;
    opt.capture_fps = capture_clock_fps(clk, 0);
    *det = sync_led_create(&opt, err);
    return *det ? 0 : -1;
}

static tracking_session *open_tracker(const core_recording *rec, core_error *err)
{
    tracking_config cfg;
    tracking_config_defaults(&cfg);
    cfg.n_markers = rec->actuator.n_markers;
    cfg.markers_mm = rec->actuator.markers_mm;
    cfg.stretching_wire = rec->actuator.type == CORE_ACTUATOR_LINEAR;
    cfg.tag_family = rec->tag_family;
    cfg.tag_id = rec->tag_id;
    cfg.tag_size_mm = rec->tag_size_mm;
    cfg.mm_per_px = rec->mm_per_px;
    return tracking_create(&cfg, err);
}

int app_track_frame(tracking_session *trk, const capture_frame *f, core_error *err)
{
    if (f->gray)
        return tracking_feed(trk, f->gray, f->width, f->height, f->stride, f->index, err);
    return tracking_feed_pixels(trk, f->width, f->height, capture_frame_pixels, (void *)f,
                                f->index, err);
}

/* The decoding loop: every frame goes to the tracker and the LED detector
 * (whose `led: auto` reads the whole frame: the video is read whole). */
static int decode_pass(capture_reader *rd, const capture_clock *clk, tracking_session *trk,
                       sync_led_detector *led, const char *name, const char *video,
                       core_error *err)
{
    char label[64]; /* recordings in parallel each say which they are */
    snprintf(label, sizeof label, "track %.50s", name);
    long expected = clk->frame_count > 0 ? clk->frame_count : capture_container_frame_count(rd);
    core_progress prog;
    core_progress_start(&prog, label, expected > 0 ? (double)expected : 0);
    capture_frame f;
    int rc;
    while ((rc = capture_read(rd, &f, err)) == 1) {
        if (app_track_frame(trk, &f, err)) {
            core_error_prefix(err, "%s: frame %ld: ", video, f.index);
            return -1;
        }
        /* A frame the LED detector refuses is reported by sync_led_finish. */
        sync_led_feed(led, f.gray, f.width, f.height, f.stride, f.index);
        core_progress_update(&prog, (double)(f.index + 1));
    }
    core_progress_finish(&prog);
    if (rc < 0)
        app_hint_truncated(err);
    return rc < 0 ? -1 : 0;
}

static int led_onset(app_measured *m, const char *video, sync_led_onset *led, core_error *err);

/* The rest shape comes from the frames the recording names, else from the
 * still frames before the LED's switch-on (found from the same decoding
 * pass; without an onset, the sync stage reports why and the rest shape
 * comes from the stillest early window). Warns when it fails its check. */
static void choose_rest_frames(const core_recording *rec, app_measured *m,
                               tracking_session *trk)
{
    long before = 0;
    sync_led_onset led;
    core_error led_err;
    core_error_clear(&led_err);
    if (!rec->has_rest_frames && led_onset(m, rec->video_path, &led, &led_err) == 0)
        before = (long)floor(led.led_on_frame);
    tracking_set_rest_window(trk, rec->has_rest_frames ? rec->rest_frames[0] : -1,
                             rec->rest_frames[1], before);
}

/* A warning on stderr, kept in m->warnings for report.md. */
static void warn(app_measured *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void warn(app_measured *m, const char *fmt, ...)
{
    char text[sizeof m->warnings[0]];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    fprintf(stderr, "smalab run: warning: %s\n", text);
    if (m->n_warnings < APP_MAX_WARNINGS)
        snprintf(m->warnings[m->n_warnings++], sizeof m->warnings[0], "%s", text);
}

int app_measure_video(const core_recording *rec, const char *out_dir, app_measured *m,
                      core_error *err)
{
    return app_measure_video_with(rec, out_dir, NULL, m, err);
}

int app_measure_video_with(const core_recording *rec, const char *out_dir,
                           const app_video_options *vo, app_measured *m, core_error *err)
{
    memset(m, 0, sizeof *m);
    capture_read_options ro;
    capture_read_options_defaults(&ro);
    if (vo) {
        ro.decoder_threads = vo->decoder_threads;
        ro.allow_truncated = vo->allow_truncated;
    }
    capture_reader *rd = capture_open_with(rec->video_path, &ro, err);
    if (!rd)
        return -1;
    m->frames_indexed = capture_container_frame_count(rd);
    m->clock = malloc(sizeof *m->clock);
    m->calibration = malloc(sizeof *m->calibration);
    tracking_session *trk = NULL;
    int rc = -1;
    if (!m->clock || !m->calibration) {
        core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        goto done;
    }
    if (capture_clock_for_video(rec->video_path, rec->capture_fps, m->clock, err) ||
        open_led_detector(rec, m->clock, &m->led, err) || !(trk = open_tracker(rec, err)))
        goto done;
    if (decode_pass(rd, m->clock, trk, m->led, rec->name, rec->video_path, err))
        goto done;
    snprintf(m->video_note, sizeof m->video_note, "%s", capture_truncation(rd));
    if (m->video_note[0])
        warn(m, "%.1000s; the video is used up to there (--allow-truncated)", m->video_note);
    char warning[1024];
    if (capture_clock_check_count(m->clock, capture_frames_read(rd), rec->video_path, warning,
                                  sizeof warning))
        warn(m, "%s", warning);
    m->width_px = capture_width(rd);
    m->height_px = capture_height(rd);
    if (capture_clock_check_size(m->clock, m->width_px, m->height_px, rec->video_path, warning,
                                 sizeof warning))
        warn(m, "%s", warning);
    choose_rest_frames(rec, m, trk);
    if (tracking_finish(trk, &m->markers, m->calibration, err))
        goto done;
    app_warn_self_check("smalab run", m->calibration);
    m->n_frames = m->markers->n_frames;
    for (size_t k = 0; k < m->n_frames; k++) /* until sync: NaN, never a guess */
        m->markers->time_s[k] = NAN;
    /* markers.csv now with NaN times (so a failed sync still leaves the
     * tracks); the sync stage rewrites it with times from the sync zero. */
    char path[4200];
    rc = app_path(path, sizeof path, out_dir, "markers.csv", err) ||
                 tracking_write_markers_csv(path, m->markers, err) ||
                 app_path(path, sizeof path, out_dir, "xypts.csv", err) ||
                 tracking_write_xypts_csv(path, m->markers, m->height_px, err) ||
                 app_path(path, sizeof path, out_dir, "calibration.json", err) ||
                 tracking_write_calibration_json(path, m->calibration, err)
             ? -1
             : 0;
done:
    tracking_destroy(trk);
    capture_close(rd);
    return rc;
}

/* ------------------------------------------------------------------------ */
/* Sync                                                                     */
/* ------------------------------------------------------------------------ */

static double clock_time(void *user, double frame)
{
    return capture_clock_time(user, frame);
}

/* The LED onset from everything fed; placed again at the capture rate in
 * effect at the switch-on when the video has several rates. */
static int led_onset(app_measured *m, const char *video, sync_led_onset *led, core_error *err)
{
    double fps0 = capture_clock_fps(m->clock, 0);
    int rc = sync_led_finish(m->led, led, err);
    double fps_on = rc == 0 ? capture_clock_fps(m->clock, led->led_on_frame) : fps0;
    if (rc == 0 && fps_on != fps0) {
        sync_led_set_capture_fps(m->led, fps_on);
        rc = sync_led_finish(m->led, led, err);
    }
    if (rc)
        core_error_prefix(err, "%s: ", video);
    return rc;
}

/* Keeps the frame times and the per-frame signals of `o` in `m`. */
static int keep_signals(app_measured *m, const sync_outputs *o, core_error *err)
{
    size_t n = m->n_frames, nv = o->n_voltages, stride = 1 + nv;
    m->current_A = malloc((n + 1) * sizeof *m->current_A);
    m->voltages_V = malloc((n * nv + 1) * sizeof *m->voltages_V);
    if (!m->current_A || !m->voltages_V)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    m->n_voltages = nv;
    for (size_t k = 0; k < n; k++) {
        m->markers->time_s[k] = o->time_s[k];
        m->current_A[k] = o->values[k * stride];
        for (size_t j = 0; j < nv; j++)
            m->voltages_V[k * nv + j] = o->values[k * stride + 1 + j];
    }
    const sync_result *r = &o->result;
    m->led_on_frame = r->led_on_frame;
    m->capture_fps = r->capture_fps;
    m->log_zero_s = r->log_zero_s;
    m->offset_s = r->offset_s;
    m->confidence = r->confidence;
    m->frames_covered = (size_t)r->frames_covered;
    return 0;
}

int app_measure_sync(const core_recording *rec, const char *out_dir, app_measured *m,
                     core_error *err)
{
    sync_led_onset led;
    if (led_onset(m, rec->video_path, &led, err))
        return -1;
    sync_outputs *o = calloc(1, sizeof *o); /* large (the log header): not on the stack */
    if (!o)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    char path[4200];
    int rc = sync_align(rec, &led, clock_time, m->clock,
                        capture_clock_fps(m->clock, led.led_on_frame), m->clock->shutter_s,
                        m->n_frames, o, err) ||
                     sync_write_outputs(out_dir, rec, o, &led, err) ||
                     keep_signals(m, o, err) ||
                     app_path(path, sizeof path, out_dir, "markers.csv", err) ||
                     tracking_write_markers_csv(path, m->markers, err)
                 ? -1
                 : 0;
    sync_outputs_free(o);
    free(o);
    return rc;
}

int app_track_and_sync(const core_recording *rec, const char *out_dir, core_error *err)
{
    app_measured m;
    int rc = app_measure_video(rec, out_dir, &m, err);
    if (rc == 0)
        rc = app_measure_sync(rec, out_dir, &m, err);
    app_measured_free(&m);
    return rc;
}

static int file_exists(const char *dir, const char *name)
{
    char path[8200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return access(path, R_OK) == 0;
}

/* OUT/signals.csv (and markers.csv when `need_markers`), made by track and
 * sync when missing. */
int app_ensure_measured(const char *cmd, const core_recording *rec, const char *out,
                        int need_markers)
{
    if (file_exists(out, "signals.csv") && (!need_markers || file_exists(out, "markers.csv")))
        return 0;
    fprintf(stderr, "smalab %s: %s: no track/sync outputs in %s yet, running track and sync\n",
            cmd, rec->name, out);
    core_error err;
    core_error_clear(&err);
    if (app_track_and_sync(rec, out, &err))
        return app_fail(cmd, &err);
    return 0;
}

void app_warn_self_check(const char *cmd, const tracking_calibration *cal)
{
    if (cal->self_check_ok)
        return;
    if (cal->rest_chord_error_mm > TRACKING_CHORD_TOL_MM ||
        !(cal->rest_fit_residual_mm <= TRACKING_RESIDUAL_TOL_MM))
        fprintf(stderr,
            "%s: warning: the rest shape (frames %ld-%ld) fails the self-check: chord error "
            "%.3g mm (tolerance %g), fit residual %.3g mm (tolerance %g); every beam-frame "
            "coordinate is suspect (check markers_mm, the calibration, calibration.rest_frames)\n",
            cmd, cal->rest_first_frame, cal->rest_last_frame, cal->rest_chord_error_mm,
            TRACKING_CHORD_TOL_MM, cal->rest_fit_residual_mm, TRACKING_RESIDUAL_TOL_MM);
    if (cal->chain_candidates > cal->markers_declared || cal->markers_never_seen)
        fprintf(stderr,
                "%s: warning: marker count: %zu bright candidates on the marker chain's line "
                "(frame %ld) and %zu of the markers never seen, where markers_mm declares %zu "
                "markers (check markers_mm against the markers in the video)\n",
                cmd, cal->chain_candidates, cal->chain_frame, cal->markers_never_seen,
                cal->markers_declared);
}
