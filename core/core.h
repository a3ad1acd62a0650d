/* core.h — smalab's shared plain data types, errors, manifests and atomic output.
 *
 * Every other stage talks to its neighbours through the types declared here
 * (architecture.md). Nothing in this header knows about video, SMA physics or
 * figures.
 *
 * Conventions used across smalab:
 *   - Quantities are SI unless the field name carries a unit (`offset_mm`,
 *     `time_s`); manifests are in the units the user writes (mm, °C, MPa) and
 *     are converted to SI by the loaders below.
 *   - Functions that can fail take a `core_error *err` last and return 0 on
 *     success, non-zero on failure; on failure `err` holds the exit status the
 *     program should end with (1 or 2) and a message naming the file, the
 *     line or frame, and what was expected.
 *   - Memory: a `*_create`/`*_load` result is owned by the caller and released
 *     with the matching `*_destroy`/`*_free`.
 */
#ifndef SMALAB_CORE_H
#define SMALAB_CORE_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Errors                                                                   */
/* ------------------------------------------------------------------------ */

enum {
    CORE_EXIT_OK = 0,      /* success */
    CORE_EXIT_FAILURE = 1, /* any failure that is not the user's usage */
    CORE_EXIT_USAGE = 2    /* bad command line, manifest or actuator file */
};

typedef struct core_error {
    int status;         /* CORE_EXIT_*; 0 while no error has been set */
    char message[1024]; /* "file:line: what was wrong, what was expected" */
} core_error;

/* Clears `err` (status 0, empty message). */
void core_error_clear(core_error *err);

/* Sets `err` (when non-NULL) to `status` and a printf-formatted message.
 * Always returns -1 so that callers can write `return core_error_set(...)`.
 * A message already set is kept: the first, most specific error wins. */
int core_error_set(core_error *err, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Prefixes an existing message with context ("while tracking x.mov: ..."). */
void core_error_prefix(core_error *err, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* ------------------------------------------------------------------------ */
/* Time series and marker tables                                            */
/* ------------------------------------------------------------------------ */

/* A sampled signal: `n` samples of `value` at strictly increasing `time_s`.
 * Both arrays are owned by the series. */
typedef struct core_series {
    size_t n;
    double *time_s; /* sample times, s */
    double *value;  /* sample values, in the unit the owner documents */
} core_series;

/* Allocates a series of `n` samples (values zeroed). NULL on allocation failure. */
core_series *core_series_create(size_t n);
void core_series_destroy(core_series *s);

/* Linear interpolation of `s` at `t_s`; the end values are held outside the
 * sampled span. NaN for an empty series. */
double core_series_interp(const core_series *s, double t_s);

/* Marker positions over frames. Entry (frame f, marker j) is at index
 * f * n_markers + j of every per-marker array. Missing values are NaN.
 * Every array is owned by the table. */
typedef struct core_marker_table {
    size_t n_frames;
    size_t n_markers;
    size_t capacity_frames; /* allocated rows; grows by core_marker_table_append */
    double *time_s;         /* per frame: time relative to the sync zero, s */
    double *x_px, *y_px;    /* image position, px (origin: centre of top-left pixel) */
    double *x_mm, *y_mm;    /* beam-frame position, mm */
    double *quality;        /* per detection: 1-sigma centroid uncertainty, px (NaN if none) */
} core_marker_table;

/* Creates an empty table for `n_markers` markers. NULL on allocation failure. */
core_marker_table *core_marker_table_create(size_t n_markers);
void core_marker_table_destroy(core_marker_table *t);

/* Appends one frame with every value NaN; returns its frame index, or
 * (size_t)-1 on allocation failure. */
size_t core_marker_table_append(core_marker_table *t, double time_s);

/* ------------------------------------------------------------------------ */
/* Atomic output files                                                      */
/* ------------------------------------------------------------------------ */

/* An output file written under a temporary name in the same folder and
 * renamed over `path` only by core_atomic_commit, so that a failed run
 * leaves no half-written file behind. */
typedef struct core_atomic_file {
    FILE *fp;           /* the stream to write to */
    char path[4096];    /* final name */
    char tmp_path[4096];/* temporary name ("<path>.tmp.<pid>") */
    int temp_slot;      /* its slot in the temporaries registry (-1: none) */
} core_atomic_file;

/* Opens `path` for writing through a temporary name. `mode` is "w" or "wb". */
int core_atomic_open(core_atomic_file *f, const char *path, const char *mode, core_error *err);
/* Flushes, closes and renames the temporary file over the final name. */
int core_atomic_commit(core_atomic_file *f, core_error *err);
/* Closes and removes the temporary file (safe to call after a commit: no-op). */
void core_atomic_abort(core_atomic_file *f);

/* The temporaries registry (core/output_guard.c): the temporary files this
 * process is writing, removed by its SIGINT/SIGTERM handler, which then lets
 * the signal end the process (exit status 128 + signal: 130, 143). The
 * handler is installed by the first registration (not for a signal that is
 * ignored). core_atomic_open registers its temporary itself; other writers
 * (capture_writer) call these. Returns the slot, or -1 when the path is too
 * long or 64 temporaries are live already (that file then is not removed on
 * a signal). Thread-safe and lock-free. */
int core_temp_register(const char *tmp_path);
/* Forgets slot `slot` (after the rename or the removal; -1 is a no-op). */
void core_temp_unregister(int slot);

/* Removes, from folder `dir` (not its subfolders), the temporary files
 * ("<name>.tmp.<pid>", ".<stem>.tmp.<pid>.<ext>") of processes that no
 * longer exist: what a SIGKILL or a crash left. Files of live processes
 * stay. `n_removed` (may be NULL) gets their count. A folder that does not
 * exist is fine. 0, or -1 with `err` set (status 1). */
int core_remove_stale_temporaries(const char *dir, int *n_removed, core_error *err);

/* The lock file in an output folder. */
#define CORE_OUTPUT_LOCK_NAME ".smalab.lock"

/* Takes an exclusive flock(2) on DIR/.smalab.lock (created) and writes this
 * process's pid in it; the lock lasts until the process ends (the kernel
 * releases it however it ends). When another process holds it: -1 with
 * `err` set (status 1) naming the holder's pid. Taking it again in the
 * same process succeeds. */
int core_output_lock(const char *dir, core_error *err);

/* Creates a folder and its parents (like `mkdir -p`). */
int core_mkdir_p(const char *path, core_error *err);

/* Writes `text` to `path` atomically. */
int core_write_text_atomic(const char *path, const char *text, core_error *err);

/* Formats a number for CSV/JSON output: "%.10g", and "NaN" for NaN. `buf`
 * must hold at least 32 bytes. Returns buf. The text is printf's byte for
 * byte, ~6x faster (format_number.c; tests/core/test_core_format_number). */
char *core_format_number(char *buf, double v);

/* ------------------------------------------------------------------------ */
/* CSV                                                                      */
/* ------------------------------------------------------------------------ */

/* Writing: a CSV file with a header line, written atomically. */
typedef struct core_csv_writer {
    core_atomic_file file;
    size_t n_columns;
    size_t column; /* columns written in the current row */
} core_csv_writer;

/* Opens `path` and writes the header of `n_columns` names. */
int core_csv_open(core_csv_writer *w, const char *path, const char *const *columns,
                  size_t n_columns, core_error *err);
/* Appends one field to the current row (numbers through core_format_number). */
void core_csv_number(core_csv_writer *w, double v);
void core_csv_integer(core_csv_writer *w, long long v);
void core_csv_text(core_csv_writer *w, const char *text); /* quoted when needed */
/* Ends the row; an error when the row does not have n_columns fields. */
int core_csv_end_row(core_csv_writer *w, core_error *err);
/* Commits (renames) the file; core_csv_abort discards it. */
int core_csv_close(core_csv_writer *w, core_error *err);
void core_csv_abort(core_csv_writer *w);

/* Reading, streamed through libcsv: `on_row` is called once per record with
 * its 1-based line number and its fields (NUL-terminated, owned by the
 * reader, valid during the call only). A non-zero return from `on_row` stops
 * reading and becomes the return value (set `err` in the callback). Handles
 * LF and CRLF, quoted fields, and files of any size in constant memory. */
typedef int (*core_csv_row_fn)(void *user, size_t line, size_t n_fields,
                               const char *const *fields, core_error *err);
int core_csv_read(const char *path, core_csv_row_fn on_row, void *user, core_error *err);
/* The same over an open stream (a file, or fmemopen'd bytes for the fuzz
 * targets), errors naming `name`; with `max_lines` > 0 reading ends, as at
 * the end of the file, once that many lines (and at most a few kB more) are
 * read: a header probe's bound. core_csv_read refuses what is not a
 * regular file (/dev/zero, a FIFO); both refuse a line longer than
 * CORE_CSV_MAX_LINE bytes, so no field grows without bound. */
#define CORE_CSV_MAX_LINE (1 << 20)
int core_csv_read_stream(FILE *fp, const char *name, size_t max_lines, core_csv_row_fn on_row,
                         void *user, core_error *err);
/* Opens `path` for reading when it is a regular file; else NULL with `err`
 * set (status 1) naming the file and `what` it should have been. */
FILE *core_open_regular(const char *path, const char *what, core_error *err);

/* Parses a whole field as a finite double ("8.87E-05", "-1", " 2.5 ").
 * Returns 0 on success; -1 for an empty, non-numeric or non-finite field. */
int core_parse_double(const char *text, double *out);

/* ------------------------------------------------------------------------ */
/* JSON (cJSON)                                                             */
/* ------------------------------------------------------------------------ */

struct cJSON;
/* Writes `root` pretty-printed to `path` atomically (the caller keeps `root`). */
int core_json_write(const char *path, const struct cJSON *root, core_error *err);
/* Reads and parses a JSON file; the caller frees the result with cJSON_Delete. */
struct cJSON *core_json_read(const char *path, core_error *err);
/* Adds a number, writing NaN as JSON null (JSON has no NaN). */
void core_json_add_number(struct cJSON *obj, const char *key, double v);

/* ------------------------------------------------------------------------ */
/* Actuator description (actuator.yaml)                                     */
/* ------------------------------------------------------------------------ */

typedef enum core_actuator_type {
    CORE_ACTUATOR_LINEAR = 0,   /* one straight wire lifting a bias mass (seed ch. 3) */
    CORE_ACTUATOR_UNIMORPH = 1, /* steel strip with offset SMA wire (seed ch. 2, 3) */
    CORE_ACTUATOR_SERIES = 2    /* unimorph segments in series (seed ch. 4) */
} core_actuator_type;

/* SMA material constants (model-equations.md Tables 3.1, 3.2, 2.1), SI.
 * Defaults are the seed's values; any can be overridden in actuator.yaml
 * under `sma:` by the key named in the comment. */
typedef struct core_sma_params {
    double diameter_m;          /* d0, initial wire diameter (diameter_mm: 0.1) */
    double prestrain;           /* eps_pre (prestrain: 0.0425) */
    int wires;                  /* n_w = q, wire runs along the beam (wires: 2) */
    double E_A_Pa, E_M_Pa;      /* austenite/martensite moduli (E_A_GPa 80.9, E_M_GPa 44.6) */
    double E_sma_ch2_Pa;        /* austenite modulus used by ch. 2 (E_sma_GPa 70) */
    double eps_tr;              /* max transformation strain (eps_tr: 0.044) */
    double C_A_Pa_per_C;        /* (C_A_MPa_per_C: 6.6) */
    double C_M_Pa_per_C;        /* (C_M_MPa_per_C: 8.5) */
    double C_As_Pa_per_C;       /* stress slope of A_s in (3.8) (C_As_MPa_per_C: = C_A) */
    double A_s_C, A_f_C;        /* austenite start/finish at 0 Pa (A_s_C 68, A_f_C 78) */
    double A_pk_C, M_pk_C;      /* DSC peaks at 0 Pa (A_pk_C 76.6, M_pk_C 50.1) */
    double nu_A, nu_M;          /* Richards skew (nu_A 16, nu_M 1) */
    double k_A0_per_C;          /* (k_A0_per_C: 0.15) */
    double k_M_per_C;           /* (k_M_per_C: 0.5) */
    double rho_kg_m3;           /* density (density_kg_m3: 6450) */
    double c_p_J_kgK;           /* specific heat (c_p_J_kgK: 836) */
    double latent_J_kg;         /* Delta H (latent_J_kg: 20800) */
    double nu_P;                /* Poisson ratio (poisson: 0.33) */
    double rho_eA0_Ohm_m;       /* (rho_eA0_uOhm_cm: 70.7) */
    double rho_eM0_Ohm_m;       /* (rho_eM0_uOhm_cm: 76.9) */
    double alpha_eA_Ohm_m_per_C;/* (alpha_eA_uOhm_cm_per_C: 0.034) */
    double alpha_eM_Ohm_m_per_C;/* (alpha_eM_uOhm_cm_per_C: 0.134) */
    double convection_scale;    /* factor on every convection law's h_c (convection_scale: 1);
                                   what a fit to recordings identifies (smalab fit) */
} core_sma_params;

/* One beam cross-section sample of a varying profile (profile_mm rows). */
typedef struct core_profile_point {
    double s_m, width_m, thickness_m;
} core_profile_point;

/* One series segment (segments: entries). */
typedef struct core_segment {
    double length_m;
    double offset_m; /* SMA offset magnitude from the midline */
    int side;        /* +1: SMA on the +y side, -1: opposite */
} core_segment;

/* How a series actuator's SMA is wired (wiring:, spec §4.3). */
typedef enum core_wiring {
    CORE_WIRING_CONTINUOUS = 0, /* one wire along all segments, one SMA state (default) */
    CORE_WIRING_PER_SEGMENT = 1 /* one wire group anchored per segment, its own SMA state;
                                   the groups in series electrically (same current) */
} core_wiring;

/* What the models can hold, checked when actuator.yaml is read. */
#define CORE_ACTUATOR_MAX_HOLDERS 64     /* holders_mm entries */
#define CORE_ACTUATOR_MAX_WIRE_GROUPS 16 /* segments with wiring: per_segment */

typedef struct core_actuator {
    core_actuator_type type;
    core_sma_params sma;
    /* beam (unimorph/series) */
    double length_m;          /* beam length l_b (beam.length_mm: 100) */
    double width_m;           /* (beam.width_mm: 12.7) */
    double thickness_m;       /* (beam.thickness_mm: 0.102) */
    double modulus_Pa;        /* E_b (beam.modulus_GPa: 200) */
    double shear_modulus_Pa;  /* G_b (beam.shear_modulus_GPa: 80) */
    double density_kg_m3;     /* rho_b (beam.density_kg_m3: 7850) */
    double damping_bend_Nm2s; /* B_k (beam.damping_bend: 1e-5) */
    double offset_m;          /* SMA offset h from the midline (offset_mm) */
    int has_holder_height;    /* 1 when holder_height_mm is given: the offset then follows
                                 the section, h(s) = t(s)/2 + holder_height_m (spec §4.2
                                 "Offset"), and offset_m / segments' offset_m are unused */
    double holder_height_m;   /* holders glued to the surface: their height (holder_height_mm) */
    size_t n_holders;         /* 0: the wire is held continuously along the beam */
    double *holders_mm;       /* discrete holders (holders_mm): arc lengths from the clamp, mm,
                                 increasing, in (0, length]; the wire is straight between them
                                 and anchored at the tip (spec §4.2 last bullet) */
    core_wiring wiring;       /* series: one continuous wire (default) or one per segment */
    size_t n_profile;         /* 0 for a uniform beam */
    core_profile_point *profile;
    size_t n_segments;        /* 0 unless type == SERIES */
    core_segment *segments;
    /* markers and taps */
    size_t n_markers;
    double *markers_mm;       /* arc-length position of each marker from the clamp, mm */
    size_t n_taps;
    double *taps_mm;          /* voltage-tap positions along the wire, mm */
    double payload_kg;        /* tip payload (payload_kg: 0) */
    int gravity;              /* 1: gravity on the beam (gravity: false) */
    /* linear actuator */
    double wire_length_m;     /* unstrained l0 (wire_length_mm: 272) */
    double bias_mass_kg;      /* m_d (bias_mass_kg: 0.057) */
    double damping_Ns_m;      /* B (damping_Ns_m: 0.1) */
    char source_path[4096];   /* the file it was loaded from ("" if built in code) */
} core_actuator;

/* Fills `a` with the seed's defaults for `type` (unimorph: the 100 mm,
 * h = 0.675 mm actuator with markers every 10 mm; linear: 272 mm, 57 g). */
void core_actuator_defaults(core_actuator *a, core_actuator_type type);
/* Loads an actuator.yaml; unknown keys, wrong types and missing required
 * keys are errors (status 2) naming file:line. */
int core_actuator_load(core_actuator *a, const char *path, core_error *err);
/* Frees the arrays inside `a` (not `a` itself). */
void core_actuator_free(core_actuator *a);
/* A deep copy of `src` into `dst` (free it with core_actuator_free); -1 when
 * out of memory (`dst` then holds no arrays). */
int core_actuator_copy(core_actuator *dst, const core_actuator *src);
/* Sets one number of a loaded actuator as if actuator.yaml had given it:
 * `key` is written as in the file with dots for nesting (offset_mm,
 * payload_kg, beam.thickness_mm, beam.modulus_GPa, sma.prestrain,
 * sma.C_As_MPa_per_C, sma.wires, segments.0.offset_mm; docs/manifest.md lists
 * them all), `value` in the file's units; the loader's conversion to SI and
 * range check apply. Values the loader derives from this one when they are
 * not given (C_As from C_A, segment offsets from offset_mm, the default
 * markers from beam.length_mm or wire_length_mm) follow it while they still
 * equal what they were derived from. holder_height_mm turns the glued offset
 * on (has_holder_height), as giving it in the file does. Unknown or non-numeric key, or a value
 * out of range: status 2 naming the key, `a` unchanged. */
int core_actuator_set_number(core_actuator *a, const char *key, double value, core_error *err);
/* The number core_actuator_set_number(a, key, ...) sets, in the file's
 * units (offset_mm -> mm). Unknown or non-numeric key: status 2 naming it. */
int core_actuator_get_number(const core_actuator *a, const char *key, double *value,
                             core_error *err);

/* ------------------------------------------------------------------------ */
/* Recording manifest (recording.yaml)                                      */
/* ------------------------------------------------------------------------ */

typedef enum core_led_mode { CORE_LED_AUTO = 0, CORE_LED_BOX = 1 } core_led_mode;
typedef enum core_log_zero_mode {
    CORE_LOG_ZERO_WAVEFORM = 0, /* first sustained rise of the current */
    CORE_LOG_ZERO_TRIGGER = 1,  /* the logger's trigger sample */
    CORE_LOG_ZERO_SECONDS = 2   /* a fixed time in log seconds */
} core_log_zero_mode;

/* A logger channel: an output number (1-4) or a column name. */
typedef struct core_channel_ref {
    int output;     /* > 0 when given as a number, else 0 (channels.current: 1 by default) */
    char name[128]; /* column name when given as text, else "" */
} core_channel_ref;

typedef struct core_named_channel {
    char label[64]; /* the user's name for this voltage ("tap1") */
    core_channel_ref ref;
} core_named_channel;

typedef struct core_recording {
    char manifest_path[4096]; /* absolute or as given */
    char dir[4096];           /* folder of the manifest; relative paths resolve here */
    char name[256];
    char video_path[4096];    /* resolved against dir */
    double capture_fps;       /* 0 when not given (the sidecar is then required) */
    char power_log_path[4096];/* resolved; "" when absent */
    core_channel_ref current;
    size_t n_voltages;
    core_named_channel voltages[16];
    core_led_mode led_mode;
    int led_box[4];           /* x, y, w, h in px when led_mode == CORE_LED_BOX */
    core_log_zero_mode log_zero_mode;
    double log_zero_s;        /* when log_zero_mode == CORE_LOG_ZERO_SECONDS */
    /* calibration */
    char tag_family[32];      /* "" when no AprilTag is given */
    int tag_id;
    double tag_size_mm;
    double mm_per_px;         /* fallback scale; 0 when not given */
    int has_rest_frames;      /* 1: calibration.rest_frames names the frames at rest */
    long rest_frames[2];      /* [first, last] frame index, inclusive (when has_rest_frames) */
    double ambient_C;         /* (ambient_C: 21) */
    char sensing_model_path[4096]; /* trained self-sensing model; "" when none */
    char group[64];           /* cross-validation group (waveform or condition) of sensing
                                 train; "" when not given (the name rule applies) */
    core_actuator actuator;   /* loaded from the actuator file or inline block */
} core_recording;

/* Loads DIR/recording.yaml (or the manifest file when `path` names a file)
 * and its actuator. Errors are status 2 and name file:line. */
int core_recording_load(core_recording *r, const char *path, core_error *err);
void core_recording_free(core_recording *r);

/* ------------------------------------------------------------------------ */
/* Progress                                                                 */
/* ------------------------------------------------------------------------ */

/* Progress reporting on stderr: a redrawn bar when stderr is a terminal,
 * plain lines (at most one per 10 %) otherwise. */
typedef struct core_progress {
    char label[64];
    double total;        /* units of work; 0 = unknown */
    int is_tty;
    int last_percent;
} core_progress;

void core_progress_start(core_progress *p, const char *label, double total);
void core_progress_update(core_progress *p, double done);
void core_progress_finish(core_progress *p);

/* ------------------------------------------------------------------------ */
/* Modules: code with heavy dependencies, loaded on first use               */
/* ------------------------------------------------------------------------ */

/* A function found in a module, to be cast to its real type. */
typedef void (*core_module_fn)(void);

/* The function `symbol` of module `name` (a CMake MODULE library of our
 * own, file "<name>.so"), loading it on first use (dlopen, kept loaded for
 * the life of the process; thread-safe). The file is looked for in
 * $SMALAB_MODULE_DIR when set, then in "lib/" next to the running
 * executable, then in the build tree's lib/ (tests and benchmarks). NULL
 * with `err` (status 1) naming the module, the places searched and the
 * loader's reason when it is missing or lacks `symbol`. */
core_module_fn core_module_function(const char *name, const char *symbol, core_error *err);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_CORE_H */
