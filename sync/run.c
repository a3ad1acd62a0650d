/* The sync stage for one recording: log zero, offset, signals at frames. */
#include "sync.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const char *zero_method(core_log_zero_mode m)
{
    return m == CORE_LOG_ZERO_WAVEFORM ? "waveform" : m == CORE_LOG_ZERO_TRIGGER ? "trigger" : "seconds";
}

/* The current column, then one per named voltage. */
static int pick_columns(const core_recording *rec, const sync_log_info *log, int *cols,
                        core_error *err)
{
    cols[0] = sync_log_find(log, &rec->current, SYNC_QUANTITY_CURRENT, err);
    for (size_t j = 0; cols[0] >= 0 && j < rec->n_voltages; j++) {
        cols[1 + j] = sync_log_find(log, &rec->voltages[j].ref, SYNC_QUANTITY_VOLTAGE, err);
        if (cols[1 + j] < 0)
            core_error_prefix(err, "channels.voltages.%s: ", rec->voltages[j].label);
        if (cols[1 + j] < 0)
            return -1;
    }
    if (cols[0] < 0) {
        core_error_prefix(err, "channels.current: ");
        return -1;
    }
    return 0;
}

/* A current beyond this density through the wire's section is no current
 * this actuator carries (Flexinol's 1 s contraction current is ~20 A/mm^2):
 * most often channels.current names a voltage column, or the log is in mA. */
#define SYNC_MAX_CURRENT_DENSITY_A_MM2 100.0

static int check_current(const core_recording *rec, const sync_outputs *out, core_error *err)
{
    const core_sma_params *sma = &rec->actuator.sma;
    double d_mm = sma->diameter_m * 1e3;
    int wires = sma->wires > 1 ? sma->wires : 1;
    double limit = SYNC_MAX_CURRENT_DENSITY_A_MM2 * M_PI * d_mm * d_mm / 4 * wires;
    double peak = 0;
    size_t at = 0, width = 1 + out->n_voltages;
    for (size_t k = 0; k < out->n_frames; k++) {
        double i = fabs(out->values[k * width]);
        if (i > peak)
            peak = i, at = k;
    }
    if (!(limit > 0) || peak <= limit)
        return 0;
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "%s: channels.current (column \"%s\") reads %.4g A at frame %zu, more "
                          "than %.4g A (%g A/mm^2 through %d wire(s) of %.3g mm): not a current "
                          "for this actuator; is it a voltage column, or a log in mA?",
                          out->log.path, out->log.columns[out->current_column].name, peak, at,
                          limit, SYNC_MAX_CURRENT_DENSITY_A_MM2, wires, d_mm);
}

int sync_align(const core_recording *rec, const sync_led_onset *led, sync_frame_time_fn frame_time,
               void *user, double capture_fps, double shutter_s, size_t n_frames,
               sync_outputs *out, core_error *err)
{
    memset(out, 0, sizeof *out);
    if (!rec->power_log_path[0])
        return core_error_set(err, CORE_EXIT_USAGE, "%s: no power_log: sync needs one",
                              rec->manifest_path);
    if (!(capture_fps > 0))
        return core_error_set(err, CORE_EXIT_FAILURE, "capture rate %.3g fps: expected > 0",
                              capture_fps);
    if (sync_log_open(&out->log, rec->power_log_path, err))
        return -1;
    int cols[17];
    if (pick_columns(rec, &out->log, cols, err)) {
        err->status = CORE_EXIT_USAGE;
        return -1;
    }
    sync_result *r = &out->result;
    r->log_zero_method = zero_method(rec->log_zero_mode);
    if (sync_log_zero(&out->log, cols[0], rec->log_zero_mode, rec->log_zero_s, &r->log_zero_s,
                      &out->waveform, &r->log_first_s, &r->log_last_s, err))
        return -1;
    r->led_on_frame = led->led_on_frame;
    r->capture_fps = capture_fps;
    r->confidence = led->confidence;
    r->offset_s = r->log_zero_s - frame_time(user, led->led_on_frame);
    r->shutter_s = shutter_s > 0 ? shutter_s : 1.0 / capture_fps;
    r->frames = (long)n_frames;
    out->n_frames = n_frames;
    out->n_voltages = rec->n_voltages;
    size_t width = 1 + rec->n_voltages;
    out->time_s = malloc((n_frames ? n_frames : 1) * sizeof *out->time_s);
    out->values = malloc((n_frames ? n_frames : 1) * width * sizeof *out->values);
    if (!out->time_s || !out->values)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (%zu frames)", n_frames);
    sync_frame_times(frame_time, user, led->led_on_frame, n_frames, out->time_s);
    size_t covered = 0;
    if (sync_signals_at_frames(&out->log, cols, width, frame_time, user, r->offset_s,
                               r->shutter_s, n_frames, out->values, &covered, &r->gaps, err))
        return -1;
    r->frames_covered = (long)covered;
    out->current_column = cols[0];
    return check_current(rec, out, err);
}

int sync_write_outputs(const char *out_dir, const core_recording *rec, const sync_outputs *o,
                       const sync_led_onset *led, core_error *err)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/sync.json", out_dir);
    const sync_waveform_start *ws = rec->log_zero_mode == CORE_LOG_ZERO_WAVEFORM ? &o->waveform : NULL;
    if (sync_write_json(path, &o->result, ws, led, &o->log, err))
        return -1;
    const char *labels[16];
    for (size_t j = 0; j < o->n_voltages && j < 16; j++)
        labels[j] = rec->voltages[j].label;
    snprintf(path, sizeof path, "%s/signals.csv", out_dir);
    return sync_write_signals(path, o->n_frames, o->time_s, o->values, labels, o->n_voltages, err);
}

void sync_outputs_free(sync_outputs *o)
{
    free(o->time_s);
    free(o->values);
    o->time_s = o->values = NULL;
}
