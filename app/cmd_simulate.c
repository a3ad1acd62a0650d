/* cmd_simulate.c — `smalab simulate ACTUATOR.yaml (--current FILE.csv |
 * --waveform SPEC) [--duration S] [--static] [-o OUT]` (interfaces.md §2).
 * Linear actuators are simulated here; unimorph and series actuators are
 * handed to app_simulate_beam (cmd_simulate_beam.c). */
#include "app.h"
#include "core.h"
#include "model.h"

#include <libgen.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "simulate";

static void print_help(void)
{
    printf("usage: smalab simulate ACTUATOR.yaml (--current FILE.csv | --waveform SPEC)\n"
           "                       [--duration S] [--static] [-o OUT]\n"
           "\n"
           "Runs the actuator model alone and writes, sampled at 100 Hz (frame = sample index):\n"
           "  OUT/model.csv      linear: frame,time_s,strain; beams: frame,time_s,marker,x_mm,y_mm\n"
           "  OUT/sma_state.csv  time_s,temperature_C,stress_MPa,martensite_fraction,mode (MA/AM)\n"
           "\n"
           "  --current FILE.csv  drive current from a CSV with columns time_s,current_A\n"
           "                      (piecewise linear between samples; the run spans its samples)\n"
           "  --waveform SPEC     a synthetic drive, currents in A and times in s:\n"
           "                        step:floor=0.038,peak=0.198,start=2,width=10\n"
           "                        sine:floor=0.038,peak=0.198,start=2,period=40,cycles=0.8\n"
           "                        trapezoid:floor=0.038,peak=0.198,start=2,rise=8,hold=10,fall=8\n"
           "                      (the run starts at t = 0 s)\n"
           "  --duration S        length of the run (default: linear, the waveform's end + 20 s\n"
           "                      or the span of the current file; beams, the waveform's end\n"
           "                      or the current file's last time + 30 s)\n"
           "  --ambient C         environment temperature (default 21)\n"
           "  --static            beams only: the static (chapter 2) maximum deformation\n"
           "  --nodes N, --dt S   beams only: spatial nodes (default 101), time step (0.025 s)\n"

           "  --sweep KEY=LO:HI:STEP  beams only: design sweep, once or twice (a grid);\n"
           "                      writes sweep.csv and sweep.png (smalab simulate BEAM.yaml --help)\n"
           "  -o OUT              output folder (default: the actuator file's folder/out)\n"
           "\n"
           "The wire starts martensitic at the ambient temperature with the bias mass hanging\n"
           "(model-equations.md §3.3). Exit status: 0 ok, 2 usage or actuator file, 1 otherwise.\n");
}

typedef struct sim_args {
    const char *actuator, *current, *waveform, *out;
    double duration_s;
    double ambient_C;
    int is_static;
} sim_args;

/* The first argument that is neither an option nor an option's value. */
static const char *actuator_argument(int argc, char **argv)
{
    static const char *const with_value[] = {"--current", "--waveform", "--duration", "-o",
                                             "--output", "--sweep", "--dt", "--nodes",
                                             "--ambient"};
    for (int i = 1; i < argc; i++) {
        if (argv[i][0] != '-')
            return argv[i];
        for (size_t k = 0; k < sizeof with_value / sizeof with_value[0]; k++)
            if (!strcmp(argv[i], with_value[k]))
                i++;
    }
    return NULL;
}

static int parse_args(int argc, char **argv, sim_args *a)
{
    memset(a, 0, sizeof *a);
    a->duration_s = NAN;
    a->ambient_C = 21.0;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        int takes = !strcmp(arg, "--current") || !strcmp(arg, "--waveform")
                    || !strcmp(arg, "--duration") || !strcmp(arg, "-o") || !strcmp(arg, "--output")
                    || !strcmp(arg, "--ambient");
        if (takes && i + 1 >= argc)
            return app_usage_error(CMD, "%s needs a value", arg);
        if (!strcmp(arg, "--current"))
            a->current = argv[++i];
        else if (!strcmp(arg, "--waveform"))
            a->waveform = argv[++i];
        else if (!strcmp(arg, "-o") || !strcmp(arg, "--output"))
            a->out = argv[++i];
        else if (!strcmp(arg, "--duration")) {
            if (core_parse_double(argv[++i], &a->duration_s) || !(a->duration_s > 0.0))
                return app_usage_error(CMD, "--duration: expected a positive number of seconds, got '%s'", argv[i]);
        } else if (!strcmp(arg, "--ambient")) {
            if (core_parse_double(argv[++i], &a->ambient_C) || a->ambient_C < -50.0
                || a->ambient_C > 60.0)
                return app_usage_error(CMD, "--ambient: expected a temperature in C (-50..60), got '%s'", argv[i]);
        } else if (!strcmp(arg, "--static"))
            a->is_static = 1;
        else if (arg[0] == '-')
            return app_usage_error(CMD, "unknown option '%s'", arg);
        else if (a->actuator)
            return app_usage_error(CMD, "one ACTUATOR.yaml expected, got '%s' and '%s'", a->actuator, arg);
        else
            a->actuator = arg;
    }
    if (!a->actuator)
        return app_usage_error(CMD, "expected ACTUATOR.yaml");
    return 0;
}

static int simulate_linear(const sim_args *a, const core_actuator *act)
{
    if (a->is_static)
        return app_usage_error(CMD, "--static applies to unimorph and series actuators, not to %s (type linear)",
                               a->actuator);
    if (!a->current == !a->waveform)
        return app_usage_error(CMD, "give exactly one of --current FILE.csv and --waveform SPEC");
    core_error err;
    core_error_clear(&err);
    model_drive drive;
    core_series *series = NULL;
    double t0 = 0.0, t_end;
    if (a->waveform) {
        if (model_drive_parse(&drive, a->waveform, &err))
            return app_fail(CMD, &err);
        t_end = isfinite(a->duration_s) ? a->duration_s : model_drive_end_s(&drive) + 20.0;
    } else {
        if (!(series = model_drive_read_csv(a->current, &err)))
            return app_fail(CMD, &err);
        model_drive_from_series(&drive, series);
        t0 = series->time_s[0];
        t_end = isfinite(a->duration_s) ? t0 + a->duration_s : series->time_s[series->n - 1];
    }
    int status = CORE_EXIT_FAILURE;
    size_t n = (size_t)floor((t_end - t0) * 100.0 + 1e-9) + 1;
    double *times = malloc(n * sizeof *times);
    model_linear_result *res = NULL;
    char actuator_copy[4096], out_dir[4096], path[4096];
    snprintf(actuator_copy, sizeof actuator_copy, "%s", a->actuator);
    if (!times) {
        core_error_set(&err, CORE_EXIT_FAILURE, "out of memory for %zu samples", n);
        goto done;
    }
    for (size_t k = 0; k < n; k++)
        times[k] = t0 + (double)k * 0.01;
    if ((status = app_output_dir(CMD, dirname(actuator_copy), a->out, out_dir, sizeof out_dir)))
        goto done_quiet;
    status = CORE_EXIT_FAILURE;
    model_linear_params p;
    model_linear_params_init(&p, act, a->ambient_C);
    model_linear_options o;
    model_linear_options_default(&o);
    core_progress prog;
    core_progress_start(&prog, "simulate", 1.0);
    if (model_linear_simulate(&p, &drive, times, n, &o, &res, &err))
        goto done;
    core_progress_finish(&prog);
    if (app_path(path, sizeof path, out_dir, "model.csv", &err) || model_linear_write_csv(res, path, &err)
        || app_path(path, sizeof path, out_dir, "sma_state.csv", &err)
        || model_sma_trace_write_csv(res->sma, path, &err))
        goto done;
    fprintf(stderr, "smalab simulate: %zu samples over %.2f s (%ld CVODE steps, %ld mode switches) -> %s\n",
            n, t_end - t0, res->cvode_steps, res->mode_switches, out_dir);
    status = CORE_EXIT_OK;
done:
    if (status != CORE_EXIT_OK)
        status = app_fail(CMD, &err);
done_quiet:
    model_linear_result_destroy(res);
    free(times);
    core_series_destroy(series);
    return status;
}

int app_cmd_simulate(int argc, char **argv)
{
    /* The actuator's type decides whose options (and help) apply: beams
     * have more. Without a loadable actuator the general help is shown. */
    const char *path = actuator_argument(argc, argv);
    core_actuator act;
    core_error err;
    core_error_clear(&err);
    int loaded = path && core_actuator_load(&act, path, &err) == 0;
    if (app_wants_help(argc, argv) && !(loaded && act.type != CORE_ACTUATOR_LINEAR)) {
        if (loaded)
            core_actuator_free(&act);
        print_help();
        return CORE_EXIT_OK;
    }
    if (!path)
        return app_usage_error(CMD, "expected ACTUATOR.yaml");
    if (!loaded)
        return app_fail(CMD, &err);
    if (act.type != CORE_ACTUATOR_LINEAR) {
        core_actuator_free(&act);
        return app_simulate_beam(argc, argv);
    }
    sim_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc == 0)
        rc = simulate_linear(&a, &act);
    core_actuator_free(&act);
    return rc;
}
