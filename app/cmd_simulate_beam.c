/* cmd_simulate_beam.c — `smalab simulate ACTUATOR.yaml` for beam actuators
 * (interfaces.md §2): the dynamic Cosserat unimorph driven by a waveform or
 * a current series, or with --static the ch. 2 static configuration. */
#include "app.h"
#include "core.h"
#include "model.h"

#include <cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "simulate";

static void usage(FILE *out)
{
    fprintf(out,
            "usage: smalab simulate ACTUATOR.yaml (--current FILE.csv | --waveform SPEC)\n"
            "                       [--duration S] [--static] [-o OUT]\n"
            "                       [--nodes N] [--dt S] [--ambient C]\n"
            "\n"
            "Beam actuators (type unimorph or series, uniform or with beam.profile_mm): the\n"
            "dynamic Cosserat rod coupled to the hybrid SMA model (seed ch. 3, spec §4). Writes OUT/model.csv (frame,time_s,marker,x_mm,y_mm at 100 Hz,\n"
            "beam frame) and OUT/sma_state.csv. OUT defaults to the actuator file's folder/out.\n"
            "  --waveform SPEC  step:floor=0.038,peak=0.198,start=2,width=10 (also sine:, trapezoid:)\n"
            "  --current FILE   a CSV with columns time_s,current_A\n"
            "  --duration S     simulated time (default: the waveform's end + 30 s)\n"
            "  --static         the static (ch. 2) maximum-deformation configuration instead,\n"
            "                   for every design: the closed form (2.24)-(2.25) for a uniform\n"
            "                   unimorph, else the static BVP (profile_mm, holder_height_mm,\n"
            "                   holders_mm, series, payload under gravity); prints it and which\n"
            "                   method, writes model.csv (one frame) and static.json; with\n"
            "                   --sweep, every design's static state\n"
            "  --nodes N        spatial nodes (default 101); --dt S time step (default 0.025)\n"
            "  --ambient C      environment temperature (default 21)\n"
            "  --sweep KEY=LO:HI:STEP  design sweep (once or twice: a grid): simulates every\n"
            "                   design and writes OUT/sweep.csv (tip position, tip angle and\n"
            "                   maximum curvature at the maximum deformation) and\n"
            "                   OUT/sweep.png (the swept configurations). KEY is any numeric\n"
            "                   key of actuator.yaml, in its units, nested keys with dots:\n"
            "                   offset_mm, payload_kg, beam.thickness_mm, beam.modulus_GPa,\n"
            "                   sma.prestrain, sma.wires, segments.0.offset_mm, ... (all are\n"
            "                   listed in docs/manifest.md); offset_mm also sets the offset\n"
            "                   of every segment. The short names width_mm thickness_mm\n"
            "                   modulus_GPa density_kg_m3 damping_bend (beam.) and prestrain\n"
            "                   diameter_mm wires (sma.) are kept.\n");
}

/* One swept key: values lo, lo + step, ... <= hi. */
typedef struct sweep_axis {
    char key[64]; /* as the user wrote it */
    double lo, hi, step;
    size_t n;
} sweep_axis;

typedef struct options {
    const char *actuator, *current, *waveform, *out;
    double duration_s, dt_s, ambient_C;
    long nodes;
    int is_static;
    sweep_axis sweep[2];
    int n_sweep;
} options;

/* The short names --sweep took before it took any key of actuator.yaml. */
static const char *const SHORT_KEYS[][2] = {
    {"width_mm", "beam.width_mm"},       {"thickness_mm", "beam.thickness_mm"},
    {"modulus_GPa", "beam.modulus_GPa"}, {"density_kg_m3", "beam.density_kg_m3"},
    {"damping_bend", "beam.damping_bend"}, {"prestrain", "sma.prestrain"},
    {"diameter_mm", "sma.diameter_mm"},  {"wires", "sma.wires"},
};

/* The actuator.yaml key `key` stands for. */
static const char *full_key(const char *key)
{
    for (size_t i = 0; i < sizeof SHORT_KEYS / sizeof *SHORT_KEYS; i++)
        if (!strcmp(key, SHORT_KEYS[i][0]))
            return SHORT_KEYS[i][1];
    return key;
}

/* "KEY=LO:HI:STEP"; KEY is checked against the actuator once it is loaded. */
static int parse_sweep(const char *text, sweep_axis *ax)
{
    const char *eq = strchr(text, '=');
    size_t klen = eq ? (size_t)(eq - text) : 0;
    if (!klen || klen >= sizeof ax->key)
        return app_usage_error(CMD, "--sweep '%s': expected KEY=LO:HI:STEP with KEY a numeric "
                               "key of actuator.yaml (docs/manifest.md)", text);
    memcpy(ax->key, text, klen);
    ax->key[klen] = 0;
    char tail[128];
    snprintf(tail, sizeof tail, "%s", eq + 1);
    char *c1 = strchr(tail, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c2)
        return app_usage_error(CMD, "--sweep '%s': expected LO:HI:STEP after '='", text);
    *c1 = *c2 = 0;
    if (core_parse_double(tail, &ax->lo) || core_parse_double(c1 + 1, &ax->hi) ||
        core_parse_double(c2 + 1, &ax->step) || !(ax->step > 0) || ax->hi < ax->lo)
        return app_usage_error(CMD, "--sweep '%s': expected numbers LO <= HI and STEP > 0", text);
    double n = floor((ax->hi - ax->lo) / ax->step + 1e-9) + 1;
    if (n > 200)
        return app_usage_error(CMD, "--sweep '%s': %g designs, at most 200 per key", text, n);
    ax->n = (size_t)n;
    return 0;
}

static int parse_number(const char *flag, const char *text, double *v)
{
    if (core_parse_double(text, v))
        return app_usage_error(CMD, "%s: expected a number, found '%s'", flag, text);
    return 0;
}

static int parse_options(int argc, char **argv, options *o)
{
    memset(o, 0, sizeof *o);
    o->duration_s = NAN;
    o->dt_s = 0.025;
    o->ambient_C = 21.0;
    o->nodes = 101;
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        int has_value = i + 1 < argc;
        double v;
        if (!strcmp(arg, "--static")) {
            o->is_static = 1;
        } else if (!strcmp(arg, "--sweep")) {
            if (!has_value)
                return app_usage_error(CMD, "%s needs a value", arg);
            if (o->n_sweep == 2)
                return app_usage_error(CMD, "--sweep: at most two keys at a time");
            if (parse_sweep(argv[++i], &o->sweep[o->n_sweep]))
                return CORE_EXIT_USAGE;
            o->n_sweep++;
        } else if (!strcmp(arg, "--waveform") || !strcmp(arg, "--current") ||
                   !strcmp(arg, "-o") || !strcmp(arg, "--output") ||
                   !strcmp(arg, "--duration") || !strcmp(arg, "--dt") ||
                   !strcmp(arg, "--nodes") || !strcmp(arg, "--ambient")) {
            if (!has_value)
                return app_usage_error(CMD, "%s needs a value", arg);
            const char *val = argv[++i];
            if (!strcmp(arg, "--waveform"))
                o->waveform = val;
            else if (!strcmp(arg, "--current"))
                o->current = val;
            else if (arg[1] == 'o' || !strcmp(arg, "--output"))
                o->out = val;
            else if (parse_number(arg, val, &v))
                return CORE_EXIT_USAGE;
            else if (!strcmp(arg, "--duration"))
                o->duration_s = v;
            else if (!strcmp(arg, "--dt"))
                o->dt_s = v;
            else if (!strcmp(arg, "--ambient"))
                o->ambient_C = v;
            else
                o->nodes = (long)v;
        } else if (arg[0] == '-' && arg[1]) {
            return app_usage_error(CMD, "unknown option '%s' (see smalab simulate --help)", arg);
        } else if (!o->actuator) {
            o->actuator = arg;
        } else {
            return app_usage_error(CMD, "one actuator file expected, found also '%s'", arg);
        }
    }
    if (!o->actuator)
        return app_usage_error(CMD, "missing ACTUATOR.yaml (see smalab simulate --help)");
    if (!o->is_static && !o->waveform == !o->current)
        return app_usage_error(CMD, "give exactly one of --waveform SPEC or --current FILE.csv");
    if (!(o->dt_s > 0 && o->dt_s <= 1))
        return app_usage_error(CMD, "--dt: expected a step in (0, 1] s, found %g", o->dt_s);
    if (o->nodes < 3 || o->nodes > 10000)
        return app_usage_error(CMD, "--nodes: expected 3 to 10000, found %ld", o->nodes);
    if (isfinite(o->duration_s) && !(o->duration_s > 0 && o->duration_s <= 1e5))
        return app_usage_error(CMD, "--duration: expected (0, 1e5] s, found %g", o->duration_s);
    return 0;
}

/* The folder that holds `path` ("." for a bare file name). */
static void folder_of(const char *path, char *out, size_t cap)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(out, cap, ".");
    else
        snprintf(out, cap, "%.*s", (int)(slash - path) ? (int)(slash - path) : 1, path);
}

/* The drive, the 100 Hz sample times and the model options of a run. */
typedef struct dynamic_setup {
    model_drive drive;
    core_series *series; /* --current: owned */
    double duration_s;
    size_t n;
    double *times;
    model_unimorph_options mo;
} dynamic_setup;

static void setup_free(dynamic_setup *d)
{
    core_series_destroy(d->series);
    free(d->times);
}

static int setup_dynamic(const options *o, dynamic_setup *d, core_error *err)
{
    memset(d, 0, sizeof *d);
    if (o->waveform) {
        if (model_drive_parse(&d->drive, o->waveform, err))
            return -1;
    } else {
        if (!(d->series = model_drive_read_csv(o->current, err)))
            return -1;
        model_drive_from_series(&d->drive, d->series);
    }
    d->duration_s = isfinite(o->duration_s) ? o->duration_s : model_drive_end_s(&d->drive) + 30.0;
    d->n = (size_t)floor(d->duration_s * 100.0 + 1e-9) + 1; /* 100 Hz, frame = sample index */
    if (!(d->times = malloc(d->n * sizeof *d->times)))
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t k = 0; k < d->n; k++)
        d->times[k] = (double)k / 100.0;
    model_unimorph_options_default(&d->mo);
    d->mo.nodes = (size_t)o->nodes;
    d->mo.dt_s = o->dt_s;
    d->mo.ambient_C = o->ambient_C;
    return 0;
}

static int run_dynamic(const core_actuator *a, const options *o, const char *out_dir,
                       core_error *err)
{
    dynamic_setup ds;
    int rc = -1;
    model_unimorph_result *res = NULL;
    if (setup_dynamic(o, &ds, err))
        goto done;
    model_drive drive = ds.drive;
    size_t n = ds.n;
    double *times = ds.times, duration = ds.duration_s;
    model_unimorph_options mo = ds.mo;
    fprintf(stderr, "smalab simulate: %s, %.1f s at dt %g s, %zu nodes\n", o->actuator,
            duration, mo.dt_s, mo.nodes);
    char path[4096];
    app_model_csv_stream *csv = NULL; /* model.csv, written while the model runs */
    if (app_path(path, sizeof path, out_dir, "model.csv", err) ||
        !(csv = app_model_csv_stream_start(path, times, n, a->n_markers, err)))
        goto done;
    mo.on_sample = app_model_csv_stream_sample;
    mo.on_sample_user = csv;
    if (model_unimorph_simulate(a, &drive, times, n, &mo, &res, err)) {
        app_model_csv_stream_finish(csv, 0, err);
        core_error_prefix(err, "%s: ", o->actuator);
        goto done;
    }
    int csv_rc = app_path(path, sizeof path, out_dir, "sma_state.csv", err) ||
                 model_sma_traces_write_csv(res->group_sma, res->n_groups, path, err);
    if (app_model_csv_stream_finish(csv, 1, err) || csv_rc)
        goto done;
    size_t last = n - 1;
    fprintf(stderr, "smalab simulate: %ld steps (%ld Newton iterations, %ld mode switches, "
            "%ld retried); final tip (%.2f, %.2f) mm, %.2f deg\n", res->steps,
            res->newton_iterations, res->mode_switches, res->retries, res->tip_x_mm[last],
            res->tip_y_mm[last], res->tip_angle_rad[last] * 180 / M_PI);
    rc = 0;
done:
    model_unimorph_result_destroy(res);
    setup_free(&ds);
    return rc;
}

/* Sets swept key `key` to `v` (actuator.yaml's units) in `a`. As documented
 * (docs/simulate.md), offset_mm sets the offset of every segment and wires
 * is rounded. */
static int apply_key(core_actuator *a, const char *key, double v, core_error *err)
{
    const char *full = full_key(key);
    if (!strcmp(full, "sma.wires"))
        v = round(v);
    if (core_actuator_set_number(a, full, v, err))
        return -1;
    for (size_t i = 0; !strcmp(full, "offset_mm") && i < a->n_segments; i++) {
        char seg[64];
        snprintf(seg, sizeof seg, "segments.%zu.offset_mm", i);
        if (core_actuator_set_number(a, seg, v, err))
            return -1;
    }
    return 0;
}

/* The actuator of one design: loaded afresh (so that keys whose derived
 * values follow them, such as beam.length_mm's markers, own their arrays)
 * with the swept keys set. */
static int design_actuator(const options *o, const double *value, core_actuator *a,
                           core_error *err)
{
    if (core_actuator_load(a, o->actuator, err))
        return -1;
    for (int k = 0; k < o->n_sweep; k++) {
        if (apply_key(a, o->sweep[k].key, value[k], err)) {
            core_error_prefix(err, "%s: --sweep: ", o->actuator);
            core_actuator_free(a);
            return -1;
        }
    }
    return 0;
}

/* One design's row of sweep.csv and its configuration at the maximum
 * deformation (the largest tip displacement from the rest frame). */
typedef struct design {
    double value[2], tip_x_mm, tip_y_mm, tip_angle_deg, max_curvature_per_m, time_s;
    double tension_N; /* --static: total wire tension */
    int closed_form;  /* --static: 1 for the closed form, 0 for the BVP */
    size_t n_markers;
    double *xy_mm; /* x of the n_markers, then y; owned */
} design;

/* One design's static state (--static --sweep): the closed form or the BVP. */
static int static_design(const options *o, core_actuator *a, design *d, core_error *err)
{
    size_t nm = a->n_markers;
    model_static_design_options so;
    model_static_design_options_default(&so);
    model_static_design st;
    d->xy_mm = malloc(2 * (nm ? nm : 1) * sizeof *d->xy_mm);
    d->n_markers = d->xy_mm ? nm : 0;
    int rc = !d->xy_mm ? core_error_set(err, CORE_EXIT_FAILURE, "out of memory")
                       : model_static_design_solve(a, &so, d->xy_mm, d->xy_mm + nm, &st, err);
    core_actuator_free(a);
    if (rc) {
        core_error_prefix(err, "%s with %s = %g: ", o->actuator, o->sweep[0].key, d->value[0]);
        return -1;
    }
    d->tip_x_mm = st.tip_x_m * 1e3;
    d->tip_y_mm = st.tip_y_m * 1e3;
    d->tip_angle_deg = st.tip_theta_rad * 180 / M_PI;
    d->tension_N = st.tension_N;
    d->closed_form = st.closed_form;
    return 0;
}

static int simulate_design(const options *o, const dynamic_setup *ds, design *d, core_error *err)
{
    core_actuator a;
    if (design_actuator(o, d->value, &a, err))
        return -1;
    if (o->is_static)
        return static_design(o, &a, d, err);
    model_unimorph_result *res = NULL;
    if (model_unimorph_simulate(&a, &ds->drive, ds->times, ds->n, &ds->mo, &res, err)) {
        core_error_prefix(err, "%s with %s = %g%s%s: ", o->actuator, o->sweep[0].key, d->value[0],
                          o->n_sweep > 1 ? ", " : "", o->n_sweep > 1 ? o->sweep[1].key : "");
        core_actuator_free(&a);
        return -1;
    }
    core_actuator_free(&a);
    size_t best = 0, nm = res->n_markers;
    double far = -1;
    for (size_t k = 0; k < res->n_times; k++) {
        double e = hypot(res->tip_x_mm[k] - res->tip_x_mm[0], res->tip_y_mm[k] - res->tip_y_mm[0]);
        if (e > far)
            far = e, best = k;
    }
    d->tip_x_mm = res->tip_x_mm[best];
    d->tip_y_mm = res->tip_y_mm[best];
    d->tip_angle_deg = res->tip_angle_rad[best] * 180 / M_PI;
    d->max_curvature_per_m = res->max_curvature_per_m[best];
    d->time_s = res->time_s[best];
    d->xy_mm = malloc(2 * (nm ? nm : 1) * sizeof *d->xy_mm);
    d->n_markers = d->xy_mm ? nm : 0;
    for (size_t j = 0; j < d->n_markers; j++) {
        d->xy_mm[j] = res->x_mm[best * nm + j];
        d->xy_mm[nm + j] = res->y_mm[best * nm + j];
    }
    model_unimorph_result_destroy(res);
    return d->xy_mm ? 0 : core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
}

static int write_sweep(const options *o, const design *d, size_t n, const char *out_dir,
                       core_error *err)
{
    const char *cols[7];
    size_t nc = 0;
    for (int k = 0; k < o->n_sweep; k++)
        cols[nc++] = o->sweep[k].key;
    static const char *const rest[] = {"tip_x_mm", "tip_y_mm", "tip_angle_deg",
                                       "max_curvature_per_m", "time_s"};
    static const char *const rest_static[] = {"tip_x_mm", "tip_y_mm", "tip_angle_deg",
                                              "force_total_N", "method"};
    for (size_t i = 0; i < 5; i++)
        cols[nc++] = o->is_static ? rest_static[i] : rest[i];
    char path[4096];
    core_csv_writer w;
    if (app_path(path, sizeof path, out_dir, "sweep.csv", err) ||
        core_csv_open(&w, path, cols, nc, err))
        return -1;
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < o->n_sweep; k++)
            core_csv_number(&w, d[i].value[k]);
        core_csv_number(&w, d[i].tip_x_mm);
        core_csv_number(&w, d[i].tip_y_mm);
        core_csv_number(&w, d[i].tip_angle_deg);
        if (o->is_static) {
            core_csv_number(&w, d[i].tension_N);
            core_csv_text(&w, d[i].closed_form ? "closed_form" : "bvp");
        } else {
            core_csv_number(&w, d[i].max_curvature_per_m);
            core_csv_number(&w, d[i].time_s);
        }
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

static int plot_sweep(const options *o, const design *d, size_t n, const char *out_dir,
                      core_error *err)
{
    char title[256], path[4096];
    snprintf(title, sizeof title, "%s per design (%s%s%s)",
             o->is_static ? "Static (ch. 2) state" : "Maximum deformation", o->sweep[0].key,
             o->n_sweep > 1 ? " x " : "", o->n_sweep > 1 ? o->sweep[1].key : "");
    app_sweep_curve *c = calloc(n + 1, sizeof *c);
    if (!c)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t i = 0; i < n; i++) {
        if (o->n_sweep > 1)
            snprintf(c[i].label, sizeof c[i].label, "%s %g, %s %g", o->sweep[0].key,
                     d[i].value[0], o->sweep[1].key, d[i].value[1]);
        else
            snprintf(c[i].label, sizeof c[i].label, "%s %g", o->sweep[0].key, d[i].value[0]);
        c[i].n_points = d[i].n_markers;
        c[i].x_mm = d[i].xy_mm;
        c[i].y_mm = d[i].xy_mm + d[i].n_markers;
    }
    int rc = app_path(path, sizeof path, out_dir, "sweep.png", err) ||
             app_sweep_png(path, title, c, n, err);
    free(c);
    return rc ? -1 : 0;
}

/* Every key at its first and last value before any run: a bad key or value
 * is a usage error (status 2) up front, not after minutes of designs. */
static int check_sweep_keys(const options *o, core_error *err)
{
    for (int k = 0; k < o->n_sweep; k++) {
        const sweep_axis *ax = &o->sweep[k];
        double ends[2] = {ax->lo, ax->lo + (double)(ax->n - 1) * ax->step};
        for (int e = 0; e < 2; e++) {
            double value[2] = {o->sweep[0].lo, o->n_sweep > 1 ? o->sweep[1].lo : 0};
            value[k] = ends[e];
            core_actuator a;
            if (design_actuator(o, value, &a, err))
                return -1;
            core_actuator_free(&a);
        }
    }
    return 0;
}

static int run_sweep(const options *o, const char *out_dir, core_error *err)
{
    dynamic_setup ds;
    size_t n1 = o->sweep[0].n, n2 = o->n_sweep > 1 ? o->sweep[1].n : 1, n = n1 * n2;
    design *d = calloc(n, sizeof *d);
    int rc = -1;
    memset(&ds, 0, sizeof ds);
    if (!o->is_static && setup_dynamic(o, &ds, err))
        goto done;
    if (!d) {
        core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        goto done;
    }
    core_progress prog;
    core_progress_start(&prog, "sweep", (double)n);
    for (size_t i = 0; i < n; i++) {
        d[i].value[0] = o->sweep[0].lo + (double)(i / n2) * o->sweep[0].step;
        if (o->n_sweep > 1)
            d[i].value[1] = o->sweep[1].lo + (double)(i % n2) * o->sweep[1].step;
        if (simulate_design(o, &ds, &d[i], err))
            goto done;
        core_progress_update(&prog, (double)(i + 1));
    }
    core_progress_finish(&prog);
    if (write_sweep(o, d, n, out_dir, err) || plot_sweep(o, d, n, out_dir, err))
        goto done;
    size_t n_closed = 0;
    for (size_t i = 0; o->is_static && i < n; i++)
        n_closed += (size_t)d[i].closed_form;
    if (o->is_static)
        fprintf(stderr, "smalab simulate: static: %zu designs by the closed form (2.24)-(2.25), "
                "%zu by the static BVP\n", n_closed, n - n_closed);
    fprintf(stderr, "smalab simulate: %zu designs -> sweep.csv, sweep.png\n", n);
    rc = 0;
done:
    setup_free(&ds);
    for (size_t i = 0; d && i < n; i++)
        free(d[i].xy_mm);
    free(d);
    return rc;
}

int app_simulate_beam(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        usage(stdout);
        return CORE_EXIT_OK;
    }
    options o;
    int status = parse_options(argc, argv, &o);
    if (status)
        return status;
    core_error err;
    core_error_clear(&err);
    core_actuator a;
    if (core_actuator_load(&a, o.actuator, &err))
        return app_fail(CMD, &err);
    char dir[4096], out_dir[4096];
    folder_of(o.actuator, dir, sizeof dir);
    int rc = -1;
    if (a.type != CORE_ACTUATOR_UNIMORPH && a.type != CORE_ACTUATOR_SERIES) {
        core_error_set(&err, CORE_EXIT_USAGE, "%s: the beam model needs type unimorph or series",
                       o.actuator);
    } else if (o.n_sweep && check_sweep_keys(&o, &err)) {
        /* reported below, before any output folder is made */
    } else if ((status = app_output_dir(CMD, dir, o.out, out_dir, sizeof out_dir))) {
        core_actuator_free(&a);
        return status;
    } else {
        rc = o.n_sweep     ? run_sweep(&o, out_dir, &err)
             : o.is_static ? app_simulate_static(&a, out_dir, &err)
                         : run_dynamic(&a, &o, out_dir, &err);
    }
    core_actuator_free(&a);
    return rc ? app_fail(CMD, &err) : CORE_EXIT_OK;
}
