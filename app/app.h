/* app.h — the `smalab` program's subcommands (interfaces.md §2).
 *
 * Each subcommand is `int app_cmd_NAME(int argc, char **argv)` with argv[0]
 * the subcommand name; it returns the process exit status (CORE_EXIT_*),
 * prints its errors to stderr and its progress to stderr.
 */
#ifndef SMALAB_APP_H
#define SMALAB_APP_H

int app_cmd_run(int argc, char **argv);
int app_cmd_track(int argc, char **argv);
int app_cmd_sync(int argc, char **argv);
int app_cmd_simulate(int argc, char **argv);
int app_cmd_sensing(int argc, char **argv);
int app_cmd_sample(int argc, char **argv);

/* `smalab simulate` for beam actuators (unimorph, series), argv as for
 * app_cmd_simulate; called by app_cmd_simulate (app/cmd_simulate_beam.c). */
int app_simulate_beam(int argc, char **argv);

/* Prints "smalab NAME: the STAGE stage is not built yet" and returns 1:
 * what a subcommand says until its stage exists. */
int app_not_built(const char *name, const char *stage);

/* Returns 1 when argv holds -h or --help. */
int app_wants_help(int argc, char **argv);

/* ---- Shared plumbing for the subcommands (app/common.c) ---------------- */

#include "core.h"

#include <stddef.h>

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
 * parents). Writes it to `out` (capacity `cap`). 0, or prints the error and
 * returns the exit status. */
int app_output_dir(const char *cmd, const char *rec_dir, const char *out_opt, char *out, size_t cap);

/* Joins `dir` and `name` into `out`; -1 (and sets err, status 1) when it
 * does not fit. */
int app_path(char *out, size_t cap, const char *dir, const char *name, core_error *err);

#endif
