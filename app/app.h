/* app.h — the `smalab` program's subcommands (interfaces.md §2).
 *
 * Each subcommand is `int app_cmd_NAME(int argc, char **argv)` with argv[0]
 * the subcommand name; it returns the process exit status (CORE_EXIT_*),
 * prints its errors to stderr and its progress to stderr.
 */
#ifndef SMALAB_APP_H
#define SMALAB_APP_H

#include "core.h"

#include <stddef.h>

int app_cmd_run(int argc, char **argv);
int app_cmd_track(int argc, char **argv);
int app_cmd_sync(int argc, char **argv);
int app_cmd_simulate(int argc, char **argv);
int app_cmd_sensing(int argc, char **argv);
int app_cmd_sample(int argc, char **argv);
int app_cmd_fit(int argc, char **argv);

struct fit_result;
struct fit_recording;
/* OUT/plots/fit_tip.png, fit_residuals.png, fit_correlation.png for a fit
 * (app/fit_plots.c). */
int app_fit_plots(const char *out_dir, const struct fit_recording *recs, size_t n_recs,
                  const struct fit_result *res, core_error *err);

/* `smalab simulate` for beam actuators (unimorph, series), argv as for
 * app_cmd_simulate; called by app_cmd_simulate (app/cmd_simulate_beam.c). */
int app_simulate_beam(int argc, char **argv);
/* OUT/model.csv of a dynamic beam run written on a second thread while the
 * model runs (app/simulate_stream.c): _start opens the file (temporary name)
 * and starts the writer for n samples of n_markers at the caller's times_s
 * (kept until _finish); app_model_csv_stream_sample is the model's
 * on_sample with the stream as its user; _finish(model_ok) waits for the
 * writer, which commits the file after the last sample, or discards it when
 * the model failed, and frees the stream. Both return -1 with `err` set. */
typedef struct app_model_csv_stream app_model_csv_stream;
app_model_csv_stream *app_model_csv_stream_start(const char *path, const double *times_s,
                                                 size_t n, size_t n_markers, core_error *err);
void app_model_csv_stream_sample(void *stream, size_t k, const double *x_mm, const double *y_mm,
                                 size_t n_markers);
int app_model_csv_stream_finish(app_model_csv_stream *s, int model_ok, core_error *err);
/* `simulate --static` (app/cmd_simulate_static.c): prints the static state of
 * any beam design and writes OUT/model.csv (one frame) and OUT/static.json. */
int app_simulate_static(const core_actuator *a, const char *out_dir, core_error *err);

/* Prints "smalab NAME: the STAGE stage is not built yet" and returns 1:
 * what a subcommand says until its stage exists. */
int app_not_built(const char *name, const char *stage);

/* Returns 1 when argv holds -h or --help. */
int app_wants_help(int argc, char **argv);

/* ---- Commands in the module (app/CMakeLists.txt) ----------------------- */

/* The subcommands that read video, draw figures or train forests live in
 * the module APP_COMMANDS_MODULE (smalab_commands.so, next to the program
 * in lib/), with every stage library and their heavy shared libraries
 * (FFmpeg, OSMesa/LLVM, XGBoost, OpenCV); the program itself holds main,
 * `simulate` and this plumbing, so `smalab --help` and `simulate` start in
 * milliseconds. app_run_module_command runs `symbol` (an app_cmd_NAME) from
 * it; a missing module is exit 1 with a message naming it. */
#define APP_COMMANDS_MODULE "smalab_commands"
int app_run_module_command(const char *symbol, int argc, char **argv);

/* One curve of the sweep figure. */
typedef struct app_sweep_curve {
    char label[192];
    size_t n_points;
    const double *x_mm, *y_mm; /* not owned */
} app_sweep_curve;

/* Writes the sweep figure (the designs' shapes at maximum deformation) to
 * `path` (app/sweep_plot.c, in the module; the program reaches it through
 * app_run_module_command's loader). */
int app_sweep_png(const char *path, const char *title, const app_sweep_curve *curves, size_t n,
                  core_error *err);

/* ---- Shared plumbing for the subcommands (app/common.c) ---------------- */

/* The options most subcommands share. `positional` points into argv. */
enum { APP_MAX_INPUTS = 256 };
typedef struct app_args {
    const char *positional[APP_MAX_INPUTS]; /* arguments that are not options, in order */
    int n_positional;
    const char *out; /* -o OUT / --output OUT, NULL when not given */
    int jobs;        /* -j N / --jobs N, >= 1; 1 when not given */
} app_args;

/* Parses argv[1..] into `a`: -o/--output, -j/--jobs and positional
 * arguments. Options named in `own_flags` (a NULL-terminated list, may be
 * NULL) are left to the caller: they and the argument after them
 * (`own_flags_take_value`) are skipped. Any other "-x" is a usage error.
 * Returns 0, or prints "smalab CMD: ..." and returns CORE_EXIT_USAGE. */
int app_parse_args(const char *cmd, int argc, char **argv, const char *const *own_flags,
                   int own_flags_take_value, app_args *a);

/* Prints "smalab CMD: <err->message>" on stderr and returns the exit status
 * the error carries (CORE_EXIT_FAILURE when none was set). */
int app_fail(const char *cmd, const core_error *err);

/* Prints "smalab CMD: <message>" and returns CORE_EXIT_USAGE. */
int app_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* Loads the recording in folder (or manifest file) `dir`. On failure prints
 * "smalab CMD: FILE:LINE: message" and returns the exit status (2 for a bad
 * manifest); 0 on success (free with core_recording_free). */
int app_load_recording(const char *cmd, const char *dir, core_recording *rec);

/* The output folder: `out_opt` when given, else REC_DIR/out; created (with
 * parents), locked for this process (core_output_lock: a second smalab
 * writing there fails, status 1, naming the holder's pid), and cleared of
 * the temporary files of dead processes (in it and in its plots/). Writes
 * it to `out` (capacity `cap`). 0, or prints the error and returns the exit
 * status. */
int app_output_dir(const char *cmd, const char *rec_dir, const char *out_opt, char *out, size_t cap);

/* Joins `dir` and `name` into `out`; -1 (and sets err, status 1) when it
 * does not fit. */
int app_path(char *out, size_t cap, const char *dir, const char *name, core_error *err);

/* ---- Measurement: track + sync (app/pipeline_track.c) ------------------ */

enum { APP_MAX_WARNINGS = 8 }; /* warnings kept for report.md; more go to stderr only */

/* What the track and sync stages measured for one recording. Owned arrays;
 * release with app_measured_free. */
typedef struct app_measured {
    core_marker_table *markers; /* tracked markers; time_s relative to the sync zero
                                   (NaN until app_measure_sync succeeded) */
    size_t n_frames;            /* decoded frames = markers->n_frames */
    int width_px, height_px;    /* frame size */
    double *current_A;          /* per frame: the log averaged over the exposure, A
                                   (NaN outside the log); NULL until synced */
    size_t n_voltages;          /* the manifest's named voltages, in its order */
    double *voltages_V;         /* n_frames x n_voltages, V */
    double led_on_frame;        /* fractional frame of the LED switch-on */
    double capture_fps;         /* capture rate at the switch-on, fps */
    double log_zero_s;          /* log time of the sync zero, s */
    double offset_s;            /* t_log - t_video, s */
    double confidence;          /* LED onset confidence, 0-1 */
    size_t frames_covered;      /* frames whose exposure lies inside the log */
    long frames_indexed;        /* frames the video's container lists (-1: unknown) */
    char video_note[1200];      /* how the video ended: "" (after all its frames), or
                                   the decoding failure that cut it (--allow-truncated) */
    size_t n_warnings;          /* what the track stage warned about (also on stderr):
                                   a truncated video, the sidecar's frame count or
                                   size against the video's */
    char warnings[APP_MAX_WARNINGS][1200];
    /* Internal, between the two stages. */
    struct capture_clock *clock;
    struct tracking_calibration *calibration;
    struct sync_led_detector *led;
} app_measured;

/* How the video is read (run/track options). */
typedef struct app_video_options {
    int decoder_threads; /* FFmpeg decoder threads; 0: FFmpeg's choice */
    int allow_truncated; /* --allow-truncated: a decoding failure at frame N ends the
                            video there (a warning) instead of failing the run */
} app_video_options;

/* The decoder threads of one of `jobs` recordings decoded at once: the
 * cores shared out, at least 1 (0, FFmpeg's choice, for a single job). */
int app_decoder_threads(int jobs);

/* Track stage: one decoding pass over rec's video, every frame fed to the
 * tracker and to the LED detector. Writes OUT/markers.csv (time_s NaN),
 * xypts.csv and calibration.json. `m` is filled (free it even on failure).
 * A decoding failure is an error naming the video and the frame, unless
 * `vo->allow_truncated` (then m->video_note says where it was cut). */
int app_measure_video(const core_recording *rec, const char *out_dir, app_measured *m,
                      core_error *err);
int app_measure_video_with(const core_recording *rec, const char *out_dir,
                           const app_video_options *vo, app_measured *m, core_error *err);

/* Feeds frame `f` to the tracker: its whole gray, or, for a video read
 * with gray_on_demand, the parts the tracker reads (tracking_feed_pixels). */
struct tracking_session;
struct capture_frame;
int app_track_frame(struct tracking_session *trk, const struct capture_frame *f,
                    core_error *err);

/* When capture_read failed on a damaged video: adds the --allow-truncated
 * hint to `err`. */
void app_hint_truncated(core_error *err);

/* Sync stage, after app_measure_video: LED onset, log zero, offset; the
 * log averaged over each frame's exposure. Writes OUT/sync.json,
 * signals.csv and markers.csv (now with time_s from the sync zero). */
int app_measure_sync(const core_recording *rec, const char *out_dir, app_measured *m,
                     core_error *err);

void app_measured_free(app_measured *m);

/* Both stages on a recording whose track/sync outputs are missing (for
 * `smalab sensing` and others): writes markers.csv, xypts.csv,
 * calibration.json, sync.json and signals.csv into `out_dir` (which must
 * exist). 0, or -1 with `err` set (status 1 or 2). */
int app_track_and_sync(const core_recording *rec, const char *out_dir, core_error *err);

/* OUT/signals.csv (and markers.csv when `need_markers`) made by track and
 * sync (app_track_and_sync) when missing, with a line on stderr saying so
 * (`smalab sensing`, `smalab fit`). 0, or prints the error and returns the
 * exit status. */
int app_ensure_measured(const char *cmd, const core_recording *rec, const char *out,
                        int need_markers);

/* ---- Model, score, plots (app/pipeline_model.c, app/pipeline_plot.c) --- */

/* The model at the frames of one recording, and its scores. Owned arrays;
 * release with app_modelled_free. */
typedef struct app_modelled {
    size_t n_frames, n_markers;
    int is_linear;             /* 1: strain model (linear actuator); 0: beam */
    double *x_mm, *y_mm;       /* beam: n_frames x n_markers, beam frame, NaN where not
                                  modelled (frames outside the power log) */
    double *strain;            /* linear: model strain per frame (NaN where not modelled) */
    double *measured_strain;   /* linear: tracked strain per frame */
    double *temperature_C;     /* the (first) wire group's model temperature per frame, °C
                                  (NaN where not modelled) */
    double *martensite_fraction; /* its martensite fraction xi per frame (NaN: not modelled) */
    double wire_length_mm;     /* linear: l0 */
    double moment_fab_Nm;      /* beam: fabrication bend fitted to the rest frame (2.26) */
    size_t rest_frame;         /* last complete frame before the sync zero ((size_t)-1: none) */
    size_t max_frame;          /* frame of maximum deformation (score_max_deformation_frame) */
    size_t n_samples;          /* frames the model ran at */
    size_t *frame_of_sample;   /* their frame indices */
    struct score_result *score;/* after app_score_run */
    char note[512];            /* one line on what the last stage did */
} app_modelled;

/* Model stage: the actuator model (linear or unimorph, by type) at the
 * frame times, driven by the synced current. Writes OUT/model.csv and
 * sma_state.csv. */
int app_model_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                  app_modelled *md, core_error *err);

/* Score stage: errors.csv and scores.json (with the Table 2.2 static
 * comparison for beams). */
int app_score_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                  app_modelled *md, core_error *err);

/* Plot stage: OUT/plots/ *.png for what exists (md may be NULL: tracking
 * only). */
int app_plot_run(const core_recording *rec, const char *out_dir, const app_measured *m,
                 const app_modelled *md, core_error *err);

/* The caption of figure plots/`png_name` ("strain.png"): what it plots, by
 * file and column; NULL for a file the plot stage does not write. */
const char *app_plot_caption(const char *png_name);

void app_modelled_free(app_modelled *md);

/* Sensing stage (app/pipeline_sensing.c): the trained model named by the
 * manifest's sensing_model applied to OUT/signals.csv -> OUT/sensing.csv;
 * *flagged_share gets the share of frames flagged out_of_range. */
int app_sensing_run(const core_recording *rec, const char *out_dir, double *flagged_share,
                    core_error *err);

/* A hybrid model runs its own actuator's physics: a recording of another
 * actuator type is refused (status 2, naming both types) before anything is
 * run or written; a model that does not load fails with its own error. */
int app_sensing_check(const char *model_path, const core_recording *rec, core_error *err);

/* The input of `sensing predict --stream` (app/stream_input.c). A line
 * holds at most APP_STREAM_LINE_MAX bytes, its line end included. */
enum { APP_STREAM_MAX_COLUMNS = 64, APP_STREAM_MAX_VOLTAGES = 16, APP_STREAM_LINE_MAX = 8192 };

/* --channels: the logger channels of the current and of each named voltage,
 * as recording.yaml's channels: (output number or column name). */
typedef struct app_stream_channels {
    int given; /* 0: no --channels (a logger export header is then refused) */
    core_channel_ref current;
    size_t n_voltages;
    core_named_channel voltages[APP_STREAM_MAX_VOLTAGES];
} app_stream_channels;

/* SPEC is a recording folder or manifest (its channels:) or an inline list
 * "current=1,total=1,tap1=Volt avg 2" (KEY=output number or column name).
 * Status 2 on a bad list or manifest. */
int app_stream_channels_parse(const char *spec, app_stream_channels *c, core_error *err);

/* How stdin's lines become the predictor's samples. */
typedef struct app_stream_input {
    int raw;                  /* 1: a power-log export header (N6705 / 14585A CSV) */
    size_t header_lines;      /* lines read by app_stream_input_open */
    size_t n_fields;          /* fields per data line */
    size_t n_columns;         /* predictor columns: names[i] from field field_of[i] */
    char names[APP_STREAM_MAX_COLUMNS][64]; /* raw: time_s, current_A, voltage labels */
    int field_of[APP_STREAM_MAX_COLUMNS];
    int sample_time;          /* N6705: time_s = (Sample - trigger_sample) x interval_s */
    double interval_s;
    long long trigger_sample;
} app_stream_input;

/* One line of `fp` into line[APP_STREAM_LINE_MAX + 1] (its '\n' kept):
 * 1, or 0 at the end of the input, or -1 (status 1, `err` saying so) when
 * the line is longer than APP_STREAM_LINE_MAX bytes: its rest is read and
 * dropped, so the next call reads the next line and line numbers stay
 * right. No memory beyond the caller's buffer, whatever the input. */
int app_stream_read_line(FILE *fp, char *line, core_error *err);

/* Reads the header from `fp`: a first line naming time_s passes every
 * column through by name; else, within 20 lines, an export's column header
 * ("Sample,..." or "Time,...") read with the preamble as sync reads the log,
 * its channels mapped by `c` (status 2 without --channels or when a channel
 * is not in the header, naming it, or when a header line is longer than
 * APP_STREAM_LINE_MAX bytes, naming its line). */
int app_stream_input_open(app_stream_input *in, FILE *fp, const app_stream_channels *c,
                          core_error *err);
/* One data line (modified) -> values[n_columns]; -1 (status 1) with the
 * reason when a field count or number does not parse. */
int app_stream_input_values(const app_stream_input *in, char *line, double *values,
                            core_error *err);
/* Splits a CSV line of numbers or plain names in place at commas (quotes and
 * spaces around a field and the line end dropped); returns the field count. */
size_t app_split_fields(char *line, char **fields, size_t max);

/* OUT/plots/sensing.png: the prediction in OUT/sensing.csv vs the tracked tip. */
int app_plot_sensing(const core_recording *rec, const char *out_dir, const app_measured *m,
                     core_error *err);

/* ---- The `run` pipeline (app/pipeline*.c, app/report.c) ---------------- */

/* The stages of `smalab run`, in the order they run. */
typedef enum app_stage {
    APP_STAGE_TRACK = 0, /* one decoding pass: markers + LED brightness */
    APP_STAGE_SYNC,      /* LED onset + power log -> sync.json, signals.csv */
    APP_STAGE_MODEL,     /* the actuator model driven by the synced current */
    APP_STAGE_SENSING,   /* voltage self-sensing (when sensing_model is set) */
    APP_STAGE_SCORE,     /* errors.csv, scores.json */
    APP_STAGE_PLOT,      /* plots/ *.png */
    APP_STAGE_REPORT,    /* report.md */
    APP_STAGE_COUNT
} app_stage;

typedef enum app_stage_state {
    APP_STATE_PENDING = 0, /* not reached (an earlier stage failed) */
    APP_STATE_DONE,        /* ran and wrote its outputs */
    APP_STATE_SKIPPED,     /* not asked for by this recording (e.g. no sensing_model) */
    APP_STATE_FAILED       /* ran and failed: the run fails */
} app_stage_state;

typedef struct app_stage_record {
    app_stage_state state;
    double seconds;  /* wall time spent in the stage, s */
    char note[1024]; /* why it was skipped or failed, or a one-line result */
} app_stage_record;

/* What one recording's run did; the report is written from it and from the
 * files in the output folder. */
typedef struct app_run_summary {
    char recording[4096]; /* the folder or manifest given on the command line */
    char out_dir[4096];
    app_stage_record stages[APP_STAGE_COUNT];
    size_t n_warnings;    /* the stages' warnings (app_measured), for the report's
                             Warnings section (with the log's gaps from sync.json) */
    char warnings[APP_MAX_WARNINGS][1200];
    int status; /* exit status of the first failed stage (2: a usage/manifest error); 0: none */
} app_run_summary;

/* "track", "sync", ... */
const char *app_stage_name(app_stage s);
/* "done", "skipped", ... */
const char *app_stage_state_name(app_stage_state s);

/* Stage masks for app_remove_outputs: bit 1u << s for stage s. */
#define APP_STAGES_ALL ((1u << APP_STAGE_COUNT) - 1u)
/* What `smalab track` or `sync` alone replaces besides its own files: the
 * products of a whole run, computed from the measurements (model, sensing,
 * scores, figures, report). */
#define APP_STAGES_PRODUCTS                                                                \
    ((1u << APP_STAGE_MODEL) | (1u << APP_STAGE_SENSING) | (1u << APP_STAGE_SCORE) |        \
     (1u << APP_STAGE_PLOT) | (1u << APP_STAGE_REPORT))

/* A command owns what it writes: removes from `out_dir` every file an
 * earlier run wrote there for the stages in the mask `stages` (only the
 * names smalab writes, and plots/ *.png for the plot stage; OUT may hold
 * other files), so that a stage that fails or is not reached this time
 * leaves none of an earlier run's beside this run's. `removed` (capacity
 * `removed_cap`; may be NULL) receives the names removed, ", "-separated.
 * Call it holding the folder's lock. 0, or -1 with `err` set (status 1). */
int app_remove_outputs(const char *out_dir, unsigned stages, char *removed, size_t removed_cap,
                       core_error *err);

/* Runs every stage on the loaded recording `rec`, writing into `out_dir`
 * (which exists). Fills `sum` and returns the exit status: 0 when every
 * needed stage ran; else the status of the first failure (2 for a
 * manifest-level error such as a missing capture_fps, else 1). */
int app_pipeline_run(const core_recording *rec, const char *out_dir, app_run_summary *sum);

/* Writes OUT/report.md: the inputs, the stages and what they said, the sync
 * result (from sync.json), the scores (from scores.json) and the figures in
 * OUT/plots (embedded as ![](plots/x.png)). */
int app_report_write(const core_recording *rec, const app_run_summary *sum, core_error *err);

/* Warns on stderr when the rest shape of `cal` fails its self-check. */
struct tracking_calibration;
void app_warn_self_check(const char *cmd, const struct tracking_calibration *cal);

#endif
