/* common.c — the plumbing the subcommands share (declared in app.h). */
#include "app.h"
#include "core.h"
#include "tracking.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int app_not_built(const char *name, const char *stage)
{
    fprintf(stderr, "smalab %s: the %s stage is not built yet\n", name, stage);
    return CORE_EXIT_FAILURE;
}

int app_wants_help(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help"))
            return 1;
    return 0;
}

int app_fail(const char *cmd, const core_error *err)
{
    fprintf(stderr, "smalab %s: %s\n", cmd, err->message[0] ? err->message : "failed");
    return err->status ? err->status : CORE_EXIT_FAILURE;
}

int app_usage_error(const char *cmd, const char *fmt, ...)
{
    fprintf(stderr, "smalab %s: ", cmd);
    va_list ap;
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, " (see smalab %s --help)\n", cmd);
    return CORE_EXIT_USAGE;
}

static int is_own_flag(const char *arg, const char *const *own_flags)
{
    for (size_t i = 0; own_flags && own_flags[i]; i++)
        if (!strcmp(arg, own_flags[i]))
            return 1;
    return 0;
}

int app_parse_args(const char *cmd, int argc, char **argv, const char *const *own_flags,
                   int own_flags_take_value, app_args *a)
{
    memset(a, 0, sizeof *a);
    a->jobs = 1;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        int is_out = !strcmp(arg, "-o") || !strcmp(arg, "--output");
        int is_jobs = !strcmp(arg, "-j") || !strcmp(arg, "--jobs");
        if (is_out || is_jobs) {
            if (i + 1 >= argc)
                return app_usage_error(cmd, "%s needs a value", arg);
            const char *value = argv[++i];
            if (is_out) {
                a->out = value;
                continue;
            }
            char *end = NULL;
            long n = strtol(value, &end, 10);
            if (end == value || *end || n < 1 || n > 64)
                return app_usage_error(cmd, "%s: expected a number of jobs from 1 to 64, found '%s'",
                                       arg, value);
            a->jobs = (int)n;
        } else if (is_own_flag(arg, own_flags)) {
            if (own_flags_take_value && ++i >= argc)
                return app_usage_error(cmd, "%s needs a value", arg);
        } else if (arg[0] == '-' && arg[1] != '\0') {
            return app_usage_error(cmd, "unknown option '%s'", arg);
        } else {
            if (a->n_positional >= APP_MAX_INPUTS)
                return app_usage_error(cmd, "more than %d arguments", APP_MAX_INPUTS);
            a->positional[a->n_positional++] = arg;
        }
    }
    return 0;
}

int app_load_recording(const char *cmd, const char *dir, core_recording *rec)
{
    core_error err;
    core_error_clear(&err);
    if (core_recording_load(rec, dir, &err) == 0)
        return 0;
    return app_fail(cmd, &err);
}

int app_path(char *out, size_t cap, const char *dir, const char *name, core_error *err)
{
    int n = snprintf(out, cap, "%s/%s", dir, name);
    if (n < 0 || (size_t)n >= cap)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s/%s: path too long", dir, name);
    return 0;
}

int app_output_dir(const char *cmd, const char *rec_dir, const char *out_opt, char *out, size_t cap)
{
    core_error err;
    core_error_clear(&err);
    int n = out_opt ? snprintf(out, cap, "%s", out_opt) : snprintf(out, cap, "%s/out", rec_dir);
    if (n < 0 || (size_t)n >= cap) {
        core_error_set(&err, CORE_EXIT_USAGE, "%s: output path too long", out_opt ? out_opt : rec_dir);
        return app_fail(cmd, &err);
    }
    if (core_mkdir_p(out, &err))
        return app_fail(cmd, &err);
    return 0;
}

void app_warn_self_check(const char *cmd, const tracking_calibration *cal)
{
    if (cal->self_check_ok)
        return;
    fprintf(stderr,
            "%s: warning: the rest shape (frames %ld-%ld) fails the self-check: chord error "
            "%.3g mm (tolerance %g), fit residual %.3g mm (tolerance %g); every beam-frame "
            "coordinate is suspect (check markers_mm, the calibration, calibration.rest_frames)\n",
            cmd, cal->rest_first_frame, cal->rest_last_frame, cal->rest_chord_error_mm,
            TRACKING_CHORD_TOL_MM, cal->rest_fit_residual_mm, TRACKING_RESIDUAL_TOL_MM);
}
