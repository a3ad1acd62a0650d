/* sync.h — power-analyzer logs, the LED onset and the log/video alignment.
 *
 * The sync stage answers one question: at which log time was each video
 * frame exposed, and what did the logger read during that exposure?
 *
 *   1. Power logs (Keysight N6705 `.dlog`, N6705 front-panel CSV export,
 *      14585A CSV export; interfaces.md §1). sync_log_open reads the header
 *      only; sync_log_stream then pushes the samples of chosen columns in
 *      chunks of bounded size, so a 2 GB log is never held in memory.
 *   2. The LED onset. The LED switches on at the waveform start; it is fed
 *      frame by frame from the frame the tracker decodes (one pass over the
 *      video) and placed between frames from the partly lit first frame.
 *   3. The log zero (waveform start fitted as the knee of a hinge, the
 *      trigger sample, or a number), the offset between the clocks, and the
 *      log averaged over each frame's exposure window (signals.csv).
 *
 * Time axes (interfaces.md §3):
 *   - log time t_log, s: the logger's own axis (N6705 CSV: (Sample − Trigger
 *     sample) × interval; 14585A: its Time column; .dlog: sample × <tint>).
 *   - video time t_video, s: frame k is exposed over one shutter time centred
 *     on t_video(k) (k / capture_fps per rate segment, given by the caller).
 *   - offset_s = t_log − t_video; time_s = t_video − t_video(led_on_frame),
 *     zero at the waveform start, negative before it.
 *
 * Units: current in A, voltage in V, time in s. Errors are returned through
 * core_error with a message naming the file and the line or sample index.
 * Memory: every *_create result is released with its *_destroy; arrays
 * passed in stay the caller's.
 */
#ifndef SMALAB_SYNC_H
#define SMALAB_SYNC_H

#include "core.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Power logs                                                               */
/* ------------------------------------------------------------------------ */

typedef enum sync_log_format {
    SYNC_LOG_DLOG = 1,       /* Keysight N6705 binary datalog (.dlog) */
    SYNC_LOG_N6705_CSV = 2,  /* N6705 front-panel CSV export */
    SYNC_LOG_14585A_CSV = 3  /* 14585A control software CSV export */
} sync_log_format;

typedef enum sync_quantity {
    SYNC_QUANTITY_OTHER = 0,   /* a column that is neither (power, ...) */
    SYNC_QUANTITY_CURRENT = 1, /* A */
    SYNC_QUANTITY_VOLTAGE = 2  /* V */
} sync_quantity;

typedef enum sync_statistic {
    SYNC_STAT_AVG = 0, /* the logger's average over the sample interval */
    SYNC_STAT_MIN = 1,
    SYNC_STAT_MAX = 2
} sync_statistic;

#define SYNC_LOG_MAX_COLUMNS 64

/* One value column of a log (time/sample columns are not listed). */
typedef struct sync_log_column {
    char name[128];          /* as in the file; .dlog columns are named like the
                                CSV export: "Curr avg 1", "Volt max 2" */
    int output;              /* logger output / channel number 1-4; 0 when unknown */
    sync_quantity quantity;
    sync_statistic statistic;
} sync_log_column;

/* What sync_log_open learnt from a log's header. Plain data: copy freely. */
typedef struct sync_log_info {
    char path[4096];
    sync_log_format format;
    double interval_s;        /* nominal sample interval, s (14585A without its
                                 header: the first two Time values) */
    double trigger_time_s;    /* log time of the logger's trigger sample, s: 0 by
                                 the definition of every format's axis (a .dlog
                                 counts from its first sample) */
    size_t n_columns;
    sync_log_column columns[SYNC_LOG_MAX_COLUMNS];
    long long n_samples;      /* .dlog: whole sample frames in the file; CSV: -1
                                 (known only after reading) */
    long long header_count;   /* .dlog: the 8 bytes after </dlog> read as a
                                 big-endian int64 (-1 for CSV) */
    long long trigger_sample; /* N6705 CSV: its "Trigger sample:"; 0 otherwise */
    long long data_offset;    /* .dlog: byte offset of the first sample; CSV:
                                 1-based line of the column header */
    int has_time_column;      /* 14585A: 1 (Time, s); N6705 CSV: 0 (Sample) */
    int time_column_index;    /* CSV field index of Time/Sample */
    int field_of_column[SYNC_LOG_MAX_COLUMNS]; /* CSV field index of columns[j] */
    size_t n_fields;          /* CSV fields per data row */
    int truncated_frame;      /* .dlog: 1 when the last frame is incomplete (dropped) */
    const void *buffer;       /* sync_log_open_buffer's bytes (borrowed; they must
                                 outlive every read), NULL for a file */
    size_t buffer_size;
} sync_log_info;

/* Reads the header of the log at `path` and detects its format from its
 * content (never the extension). Warnings (a .dlog count that does not
 * match the file size, a truncated last frame) go to stderr. Status 1 on
 * error, naming the file and line: a path that is not a regular file
 * (/dev/zero, a FIFO), a CSV line over 1 MiB, a CSV without its column
 * header in the first 20 lines, a .dlog header over 1 MiB. */
int sync_log_open(sync_log_info *info, const char *path, core_error *err);
/* The same for `size` bytes in memory, errors naming `name` (the fuzz
 * targets' entry: no file system). Every later read of `info` reads `data`. */
int sync_log_open_buffer(sync_log_info *info, const void *data, size_t size, const char *name,
                         core_error *err);

/* Index into info->columns of the channel `ref` (an output number or a
 * column name, core.h) carrying `quantity`; the average column is chosen for
 * an output number. A name matches a column exactly (case aside) or, failing
 * that, as part of exactly one column's name. -1 with `err` set (listing the
 * columns) when absent. */
int sync_log_find(const sync_log_info *info, const core_channel_ref *ref, sync_quantity quantity,
                  core_error *err);

/* A chunk of consecutive samples of the selected columns. */
typedef struct sync_log_chunk {
    size_t n;               /* samples in this chunk (<= 4096) */
    long long first_index;  /* 0-based index in the log of the first sample */
    const double *time_s;   /* n log times, s, strictly increasing across chunks */
    const double *values;   /* n * n_selected values: sample i, selected column j
                               at [i * n_selected + j]; A or V */
} sync_log_chunk;

/* Called once per chunk. Return 0 to go on, SYNC_STREAM_STOP to end the
 * read early without error, or -1 after setting `err`. */
typedef int (*sync_log_chunk_fn)(void *user, const sync_log_chunk *chunk, core_error *err);
#define SYNC_STREAM_STOP 1

/* Streams the samples of columns[0..n_selected) (indices into
 * info->columns) in constant memory, starting with the first sample at or
 * after `from_time_s` (-INFINITY: the whole log; a .dlog seeks straight
 * there with 64-bit offsets). A non-numeric cell, a NaN, a missing field or a
 * time that does not increase is an error naming the file and the line
 * (CSV) or the sample index (.dlog). */
int sync_log_stream(const sync_log_info *info, const int *columns, size_t n_selected,
                    double from_time_s, sync_log_chunk_fn fn, void *user, core_error *err);

/* The current decimated for locating the waveform start without holding
 * every sample: block means over `block` consecutive samples. */
typedef struct sync_current_scan {
    core_series *decimated;  /* block mean times and currents (A); owned */
    size_t block;            /* samples per block (1: every sample) */
    long long n_samples;     /* samples in the log */
    double first_time_s, last_time_s; /* span of the log, s */
} sync_current_scan;

/* One streamed pass over column `current` keeping at most ~`max_points`
 * block means. Free with sync_current_scan_free. */
int sync_current_scan_run(const sync_log_info *info, int current, size_t max_points,
                          sync_current_scan *scan, core_error *err);
void sync_current_scan_free(sync_current_scan *scan);

/* ------------------------------------------------------------------------ */
/* Waveform start                                                           */
/* ------------------------------------------------------------------------ */

/* The least-squares hinge: a flat floor `a` before the knee and, after it,
 * with x = t − knee,
 *   SYNC_HINGE_LINE      a + b x               (a ramp: trapezoid, fast step)
 *   SYNC_HINGE_PARABOLA  a + b x²
 *   SYNC_HINGE_SMOOTH    a + b x² + c x⁴       (a smooth start)
 *   SYNC_HINGE_COSINE    a + b (1 − cos(c x))  (a (1 − cos) sine, c in rad/s)
 */
typedef enum sync_hinge_shape {
    SYNC_HINGE_LINE = 1,
    SYNC_HINGE_PARABOLA = 2,
    SYNC_HINGE_SMOOTH = 3,
    SYNC_HINGE_COSINE = 4
} sync_hinge_shape;

typedef struct sync_hinge {
    double knee_s;  /* where the floor ends, s (between samples) */
    double floor;   /* a */
    double b, c;    /* LINE: slope b; PARABOLA, SMOOTH: b of x², c of x⁴;
                       COSINE: amplitude b, angular rate c (rad/s) */
    sync_hinge_shape shape;
    double rms;     /* residual RMS */
} sync_hinge;

/* Fits the hinge of `shape` to n samples (t strictly increasing, n >= 6) by
 * least squares over the knee position: for LINE and PARABOLA every split
 * between samples (O(1) each from running sums), for SMOOTH a grid around
 * the parabola's knee, for COSINE a search over the knee with the rate
 * refitted at each (started from the SMOOTH fit; windows over 4000 samples
 * are block-averaged first); then golden-section refinements. Returns 0, or -1
 * with `err` set. */
int sync_hinge_fit(const double *t_s, const double *y, size_t n, sync_hinge_shape shape,
                   sync_hinge *fit, core_error *err);

/* How the waveform start was found. */
typedef struct sync_waveform_start {
    double start_s;        /* log time of the start, s */
    double floor_A;        /* current before the start (median), A */
    double noise_A;        /* robust standard deviation of the floor, A */
    double peak_A;         /* highest current (block mean), A */
    int is_step;           /* 1 when the rise takes <= 2 samples (no ramp to fit) */
    sync_hinge_shape shape;/* the hinge that fitted best (0 for a step) */
    size_t fit_samples;    /* samples in the hinge window */
} sync_waveform_start;

/* Finds the first sustained rise of the current above its floor (the floor
 * is not zero: ~38 mA on the bench): a coarse location from `scan` (the
 * first crossing of half the range that holds, then back to where the
 * current leaves the floor), then the knee of a hinge fitted over the
 * full-rate samples around it (a second streamed pass from just before the
 * rise, bounded memory): a LINE and a COSINE hinge are fitted up to 30 % of
 * the rise and the closer kept (the cosine then refitted up to 90 %). A rise
 * within two samples (a step) is placed from the one sample straddling it,
 * taken as an average over its interval, or at the boundary between the
 * last floor and first lit samples. Error when the current never rises
 * clearly above its noise. */
int sync_find_waveform_start(const sync_log_info *info, int current, const sync_current_scan *scan,
                             sync_waveform_start *ws, core_error *err);

/* ------------------------------------------------------------------------ */
/* LED onset                                                                */
/* ------------------------------------------------------------------------ */

typedef struct sync_led_options {
    int use_box;        /* 1: look only inside box; 0: find the LED (led: auto) */
    int box[4];         /* x, y, w, h in px when use_box */
    double shutter_s;   /* exposure time from the sidecar, s; <= 0 or NaN when
                           unknown (one frame period is then assumed) */
    double capture_fps; /* capture rate around the switch-on, frames/s (> 0) */
} sync_led_options;

typedef struct sync_led_detector sync_led_detector;

/* NULL with `err` set on bad options or allocation failure. */
sync_led_detector *sync_led_create(const sync_led_options *opt, core_error *err);
void sync_led_destroy(sync_led_detector *det);

/* Feeds one decoded 8-bit gray frame (rows `stride` bytes apart), in order
 * of frame_index (0, 1, 2, ...). Memory stays bounded: the detector keeps
 * per-block statistics (8 x 8 px blocks) and a few frames of history per
 * block, never whole frames. Returns 0, or -1 when the frame does not match
 * the first one's size or comes out of order (the error is then reported
 * by sync_led_finish). */
int sync_led_feed(sync_led_detector *det, const uint8_t *gray, int width, int height,
                  size_t stride, long frame_index);

typedef struct sync_led_onset {
    double led_on_frame;   /* switch-on on the frame axis: frame k's exposure is
                              centred on k; fractional */
    long first_lit_frame;  /* the first frame brighter than the dark level */
    int box[4];            /* x, y, w, h of the LED (the found blocks in auto) */
    double dark_level;     /* mean gray of the box before the switch-on */
    double lit_level;      /* mean gray of the box after it */
    double noise;          /* frame-to-frame standard deviation of the box mean */
    double exposure_frames;/* shutter time in frames used for the placement */
    double uncertainty_frames; /* standard deviation of led_on_frame, frames: large
                              when the switch-on fell between two exposures */
    double confidence;     /* 0-1: the product of the step-to-noise ratio
                              snr/(snr+10), the fit of the step model
                              (1 − 5 × RMS misfit), 1/(1 + (uncertainty/0.05)²),
                              and 0.5 when the shutter time was unknown */
    long frames_seen;
} sync_led_onset;

/* Changes the capture rate used to turn the shutter time into frames; for a
 * multi-rate clock call it with the rate at the onset found by a first
 * sync_led_finish, then finish again (finishing only reads the state). */
void sync_led_set_capture_fps(sync_led_detector *det, double capture_fps);

/* Locates the switch-on from everything fed. In auto mode the LED is the
 * earliest clean step (dark, then at least 80 % lit one frame later) that
 * stays lit to the end, in a connected group of at most 64 blocks (5 % of
 * the image) with no other such step within 2 frames: markers that pass
 * through leave a block dark again, a change of the lighting lights too
 * many, a probe or a hand withdrawn reveals bright things over several
 * frames in several groups (taken for the LED before; not alone). Errors (status 1) say clearly when no LED
 * lights, when it lights twice (frames named), or when a frame could not be
 * used. */
int sync_led_finish(sync_led_detector *det, sync_led_onset *onset, core_error *err);

/* The placement itself, exposed for tests and re-use: brightness[i] is the
 * box mean of frame first_frame + i for frames straddling one dark→lit step
 * (the partly lit frame inside, fully dark before, fully lit after); `dark`
 * and `lit` are the levels, `noise` the per-frame standard deviation of a
 * box mean, `exposure_frames` = shutter × fps (<= 1). Each frame records the
 * step integrated over its exposure; the switch-on is the posterior mean
 * over the frame axis under that model with Gaussian noise, so that a
 * switch-on in the gap between two exposures (which no frame sees) lands in
 * the gap's middle. Returns it on the frame axis; `sd_frames` (may be NULL)
 * receives the posterior standard deviation, frames. */
double sync_led_place_step(const double *brightness, size_t n, long first_frame, double dark,
                           double lit, double noise, double exposure_frames, double *sd_frames);

/* ------------------------------------------------------------------------ */
/* Alignment and outputs                                                    */
/* ------------------------------------------------------------------------ */

/* Maps a (fractional) frame index to video time, s: the frame clock that
 * lives in capture/ (per rate segment). */
typedef double (*sync_frame_time_fn)(void *user, double frame);

/* Gaps in a power log: two consecutive samples more than SYNC_GAP_INTERVALS
 * sample intervals apart (the line through them is no measurement of what
 * happened inside). */
#define SYNC_GAP_INTERVALS 5
typedef struct sync_log_gaps {
    size_t count;              /* gaps over the span the frames' windows read */
    double limit_s;            /* SYNC_GAP_INTERVALS sample intervals, s */
    double longest_s;          /* the longest gap, s (0 when none) */
    double longest_from_s, longest_to_s; /* its ends, log time, s */
    size_t frames;             /* frames whose exposure touches a gap (NaN) */
} sync_log_gaps;

typedef struct sync_result {
    double led_on_frame;   /* fractional frame of the LED switch-on */
    double capture_fps;    /* capture rate at the switch-on, frames/s */
    double log_zero_s;     /* log time of the sync zero, s */
    double offset_s;       /* t_log − t_video, s */
    double confidence;     /* the LED onset's confidence */
    double shutter_s;      /* exposure window used for the averages, s */
    const char *log_zero_method; /* "waveform", "trigger" or "seconds" */
    double log_first_s, log_last_s; /* span of the log, s */
    long frames;           /* frames in the video */
    long frames_covered;   /* frames whose whole exposure lies inside the log
                              and touches no gap */
    sync_log_gaps gaps;    /* the log's gaps under the frames */
} sync_result;

/* Averages columns[0..n_selected) over each frame's exposure window in one
 * streamed pass. The log is taken as the line through its samples, so the
 * average is exact for any shutter length (a window much shorter than a
 * sample interval tends to the interpolated value). Window k is [win_start_s[k],
 * win_end_s[k]] in log time, non-decreasing in k. out[k * n_selected + j]
 * receives the average, NaN where the window is not inside the log or
 * touches a gap (two samples more than 5 sample intervals apart: a warning on
 * stderr gives the gaps, the longest and the limit; docs/checks.md); windows
 * must be longer than zero (use one frame period when the shutter is unknown).
 * `covered` (may be NULL) receives the number of frames inside the log and
 * outside its gaps, `gaps` (may be NULL) what the gaps were. */
int sync_average_windows(const sync_log_info *info, const int *columns, size_t n_selected,
                         const double *win_start_s, const double *win_end_s, size_t n_frames,
                         double *out, size_t *covered, sync_log_gaps *gaps, core_error *err);

/* The log zero (log time, s) by the manifest's `log_zero` mode: the waveform
 * start (a streamed scan of column `current`, then the hinge; `ws` filled),
 * the trigger sample, or `seconds`. `ws` may be NULL unless the mode is
 * CORE_LOG_ZERO_WAVEFORM; the log's span goes to first_s/last_s (may be NULL). */
int sync_log_zero(const sync_log_info *info, int current, core_log_zero_mode mode,
                  double seconds, double *log_zero_s, sync_waveform_start *ws, double *first_s,
                  double *last_s, core_error *err);

/* The log averaged over every frame's exposure: frame k covers
 * [t, t + window_s] centred on t = frame_time(k) + offset_s in log time
 * (window_s: the shutter time, or one frame period when it is unknown).
 * out[k * n_selected + j] as for sync_average_windows. When the log ends
 * before the video (or starts after it) a warning with the covered span goes
 * to stderr. `covered` and `gaps` (may be NULL) as for sync_average_windows. */
int sync_signals_at_frames(const sync_log_info *info, const int *columns, size_t n_selected,
                           sync_frame_time_fn frame_time, void *user, double offset_s,
                           double window_s, size_t n_frames, double *out, size_t *covered,
                           sync_log_gaps *gaps, core_error *err);

/* Frame times: time_s[k] = t_video(k) − t_video(led_on_frame) for k < n. */
void sync_frame_times(sync_frame_time_fn frame_time, void *user, double led_on_frame, size_t n,
                      double *time_s);

/* Writes sync.json (led_on_frame, capture_fps, log_zero_s, offset_s,
 * confidence, and the fields of sync_result that explain them; a
 * `log_gaps` object only when the log has gaps under the frames). */
int sync_write_json(const char *path, const sync_result *r, const sync_waveform_start *ws,
                    const sync_led_onset *led, const sync_log_info *log, core_error *err);

/* Writes signals.csv: frame,time_s,current_A,<labels...>; values[k * (1 +
 * n_labels) + j] holds the current (j = 0) and the named voltages. */
int sync_write_signals(const char *path, size_t n_frames, const double *time_s,
                       const double *values, const char *const *labels, size_t n_labels,
                       core_error *err);

/* ------------------------------------------------------------------------ */
/* The whole stage for one recording                                        */
/* ------------------------------------------------------------------------ */

/* Everything sync measured for a recording. Arrays owned; sync_outputs_free. */
typedef struct sync_outputs {
    sync_result result;
    sync_waveform_start waveform;   /* filled when log_zero is `waveform` */
    sync_log_info log;
    size_t n_frames;
    size_t n_voltages;              /* the manifest's named voltages, in its order */
    double *time_s;                 /* n_frames: time from the sync zero, s */
    double *values;                 /* n_frames x (1 + n_voltages): the current (A),
                                       then each voltage (V), averaged over the
                                       frame's exposure; NaN outside the log */
    int current_column;             /* index into log.columns of the current */
} sync_outputs;

/* Aligns rec's power log with a video whose LED onset is `led`: opens the
 * log, picks rec->current and rec->voltages, finds the log zero by
 * rec->log_zero_mode, sets offset_s = log_zero_s − t_video(led_on_frame),
 * and averages the log over every frame's exposure (`shutter_s`; one frame
 * period at `capture_fps` when <= 0). Errors name the log file (status 2 for
 * a manifest without a power log or with a channel the log lacks; status 1
 * when the current exceeds 100 A/mm^2 through the actuator's wires, which is
 * no current for it: a voltage column, or a log in mA). */
int sync_align(const core_recording *rec, const sync_led_onset *led, sync_frame_time_fn frame_time,
               void *user, double capture_fps, double shutter_s, size_t n_frames,
               sync_outputs *out, core_error *err);

/* Writes OUT/sync.json and OUT/signals.csv (columns named by the manifest's
 * voltage labels). */
int sync_write_outputs(const char *out_dir, const core_recording *rec, const sync_outputs *o,
                       const sync_led_onset *led, core_error *err);

void sync_outputs_free(sync_outputs *o);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_SYNC_H */
