/* samples.h — synthetic recordings in the real lab formats (`smalab sample`).
 *
 * samples_generate writes one recording folder exactly as it comes off the
 * bench (interfaces.md §1):
 *   slomo_<n>.mov      H.264, container 30 fps (a playback value)
 *   slomo_<n>.txt      Edgertronic sidecar: true `Frame Rate:` (or, with
 *                      post_fps, `Pre-trigger / Post-trigger 1 Frame Rate:` and
 *                      `... Duration:`), `Shutter:`, `Frame count:`,
 *                      `Horizontal:`, `Vertical:`
 *   power log          default.dlog | datalog.csv (N6705) | waveform.csv (14585A)
 *   recording.yaml, actuator.yaml
 *   truth.json         what the pipeline must recover; never read by it
 *
 * The scene: a dark wall under uneven light, the clamp (with stationary,
 * flickering glints), the steel strip seen edge-on with its SMA wire, round
 * reflective markers at `markers_mm`, an AprilTag 36h11 card in the beam's
 * plane, the sync LED (dark, then lit from the waveform start; the first
 * lit frame is partly lit), motion blur over the shutter time and sensor
 * read noise (sigma 2 DN).
 *
 * Motion: the project's model (model/model.h): model_unimorph_simulate
 * (dynamic Cosserat rod + hybrid SMA, with a 2.5° fabrication bend as rest
 * curvature) or model_linear_simulate, sampled on a 1 ms grid; its SMA
 * state (T, sigma, xi) gives the tap voltages through the resistivity law
 * (3.14)-(3.16) along the wire. Fallback (standin_motion = 1, or when the
 * model fails): a kinematic stand-in (samples/motion.c): the normalised
 * Joule drive u = (I² - I_floor²)/(I_peak² - I_floor²) through a
 * first-order lag a(t) (0.6 s heating, 1.5 s cooling); a unimorph is a
 * constant-curvature arc with kappa = kappa_fab + a kappa_act (tip angle
 * 80° at a = 1, 2.5° at rest), a linear wire shortens from martensite
 * under the bias load to austenite (about 12 mm); xi = 1 - a and T follows
 * T_E + (I/I_peak)² (95 °C - T_E) through the heating lag. truth.json names
 * the motion model used.
 *
 * Everything random comes from one seeded generator (samples/rng.c), so a
 * given seed gives byte-identical files from one run of the program to the
 * next. (libx264's AVX-512 macroblock-tree code reads a little of its own
 * uninitialised per-frame buffer, so its bitstream can follow recycled heap
 * contents. The `smalab` program pins glibc's mmap threshold (app/main.c)
 * so that those large buffers always come from fresh, zeroed pages; a
 * caller embedding this library in another program should do the same.
 * tests/samples checks byte identity across processes.)
 */
#ifndef SMALAB_SAMPLES_H
#define SMALAB_SAMPLES_H

#include "core.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum samples_log_format {
    SAMPLES_LOG_DLOG = 0,       /* Keysight N6705 .dlog binary */
    SAMPLES_LOG_N6705_CSV = 1,  /* N6705 front-panel CSV export */
    SAMPLES_LOG_14585A_CSV = 2  /* 14585A software CSV export (CRLF) */
} samples_log_format;

/* "dlog", "n6705-csv", "14585a-csv" -> format; -1 when unknown. */
int samples_log_format_parse(const char *text, samples_log_format *out);
const char *samples_log_format_name(samples_log_format f);

typedef struct samples_options {
    char name[64];              /* a name from samples_names() */
    uint64_t seed;              /* every random choice; default 1 */
    samples_log_format log;     /* default dlog */
    double fps;                 /* capture rate, frames/s (default 100) */
    double post_fps;            /* > 0: a second rate from 40 % of the video on, written in the
                                   newer sidecar schema (Pre-trigger / Post-trigger 1); 0: one rate */
    double duration_s;          /* video length, s (default 12) */
    int width, height;          /* px (default 640 x 512) */
    double shutter_s;           /* exposure (default 1/500 s) */
    int standin_motion;         /* 1: the kinematic stand-in instead of the model */
    int crf;                    /* x264 quality of the video: 0 lossless .. 51 (default
                                   CAPTURE_DEFAULT_CRF, 23; <= 12 is "high quality") */
    char preset[16];            /* x264 preset (default "medium") */
    int progress;               /* 1: progress lines on stderr */
    char as_built[512];         /* "KEY=VALUE,...": the motion and voltages come from the nominal
                                   actuator with these keys changed (actuator keys as in
                                   core_actuator_set_number, plus fabrication_bend_deg, the rest
                                   bend's tip angle, nominal 2.5, and ambient_C, the room, nominal
                                   21); VALUE a number or xF (F times the nominal). actuator.yaml
                                   and recording.yaml stay nominal; truth.json's "as_built" names
                                   both values. "" (default): nominal. */
    /* A real rig's disturbances (samples/disturb.c; all 0 = off, the default).
     * With any of them truth.json's frames carry `visible` per marker. */
    double glint_s;             /* > 0: a glint flickers beside the clamp marker for the
                                   first glint_s seconds of the video */
    int probe;                  /* 1: a probe rod hides marker probe_marker for the first
                                   0.5 s (withdrawn by 0.6 s) */
    size_t probe_marker;        /* the hidden marker, 0 = the clamp's */
    size_t probe_last_marker;   /* > probe_marker: a wider probe hides markers probe_marker
                                   to probe_last_marker (0: just probe_marker) */
    int second_object;          /* 1: a marker-like reflective disc beside the beam */
    int leave_frame;            /* 1 (unimorph): the tip marker leaves the top edge of the
                                   view at the largest bend */
    int start_outside;          /* 1 (unimorph): the tip marker lies past the right edge of
                                   the view at rest and comes into view as the beam bends */
    double camera_lead_s;       /* > 0: the LED (and the waveform) starts this long after the
                                   camera; 0: the default (0.15 x duration, at most 1 s) */
} samples_options;

/* Fills the defaults for sample `name` (not checked here). */
void samples_options_default(samples_options *o, const char *name);

/* The sample names, NULL-terminated: unimorph-step (the default),
 * unimorph-sine, unimorph-trapezoid, linear-step, linear-sine,
 * linear-trapezoid. */
const char *const *samples_names(void);

/* One line describing sample `name`, NULL when unknown. */
const char *samples_describe(const char *name);

/* Writes the recording folder `dir` (created with its parents). Files are
 * written atomically; on failure `err` names the file. Unknown name or bad
 * options: status 2. */
int samples_generate(const samples_options *o, const char *dir, core_error *err);

/* ------------------------------------------------------------------------ */
/* Power-log writers (also useful to other stages' tests)                   */
/* ------------------------------------------------------------------------ */

/* One logged quantity: output `output` (1-4) voltage or current. */
typedef struct samples_log_column {
    int output;     /* logger output / 14585A channel, 1-4 */
    int is_current; /* 1: current (A), 0: voltage (V) */
} samples_log_column;

/* Writes `n_samples` rows of `n_columns` values (row-major `values`,
 * n_samples * n_columns) sampled every `interval_s` (a multiple of
 * 20.48 us for real loggers) in `format` to `path`, atomically.
 *   dlog:       XML-like header (<channel id=N> with <sense_volt>, <sense_curr>,
 *               <sense_minmax>0, <tint>), the line "</dlog>", 8 bytes of
 *               big-endian int64 sample count, big-endian float32 samples
 *               interleaved per channel in id order, voltage before current.
 *               Columns must be given in that order.
 *   n6705-csv:  "N6705B exported datalog", "Sample interval", "Trigger sample",
 *               "Date" lines, then Sample,"Curr avg N"/"Volt avg N" columns (LF).
 *   14585a-csv: "14585A Exported Waveform" header, then Time,"File1 Instrument A
 *               Channel N Current Avg"/"... Voltage Avg" columns, exponent
 *               numbers, CRLF. */
int samples_log_write(const char *path, samples_log_format format, double interval_s,
                      size_t n_samples, size_t n_columns, const samples_log_column *columns,
                      const double *values, core_error *err);

/* The column name a format gives a column ("Curr avg 1",
 * "File1 Instrument A Channel 1 Current Avg"; dlog: the N6705 CSV name). */
void samples_log_column_name(samples_log_format format, const samples_log_column *c, char *out,
                             size_t out_size);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_SAMPLES_H */
