/* smalab sensing train DIR... -o MODEL | smalab sensing predict MODEL DIR [-o OUT]:
 * voltage self-sensing regressors (interfaces.md §2, issue 9). */
#include "app.h"
#include "core.h"
#include "fit.h"
#include "sensing.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static void sensing_usage(FILE *out)
{
    fprintf(out,
            "usage: smalab sensing train DIR... -o MODEL [--algorithms LIST] [--seed N]\n"
            "                                            [--rate HZ] [--select worst|pooled|max]\n"
            "                                            [--physics on|off] [--actuator FILE]\n"
            "                                            [--fit on|off|NAME[=LO:HI],...]\n"
            "       smalab sensing predict MODEL DIR [-o OUT]\n"
            "       smalab sensing predict MODEL --stream [--channels SPEC] < samples.csv\n"
            "\n"
            "train: learns the actuator's configuration from its SMA voltages. Each DIR is a\n"
            "recording folder; its track and sync outputs (DIR/out/markers.csv, signals.csv)\n"
            "are made first when they are missing. Features per frame: current, every named\n"
            "voltage, resistances V/I, ratios to the total voltage, and their history (lags\n"
            "at -0.1/-0.2/-0.5/-1 s, dR/dt, a running energy input, R relative to its\n"
            "extremes since the last current change). Targets: tip x, y, angle and the whole\n"
            "marker configuration. Validation is leave-one-waveform-out: a recording's\n"
            "group is its manifest's group:, else step, sine or trapezoid when its name\n"
            "contains step, sin or trap (else the name itself); at least two groups.\n"
            "--physics on (default, beam actuators): the hybrid SMA + Cosserat model of\n"
            "--actuator FILE (default: the first recording's actuator.yaml) driven by the\n"
            "measured current adds its tip, temperature, stress, martensite fraction and\n"
            "resistance as features, and the regressors learn the tip residual.\n"
            "--fit on (or a parameter list as smalab fit -p takes it; default off): the\n"
            "actuator is fitted (smalab fit) to the training recordings of every fold, and\n"
            "to all of them for the saved model (MODEL/actuator.yaml, MODEL/fit.json); the\n"
            "model then carries the fabrication bend fitted to the training rest frames and\n"
            "the regressors learn its residual from the model's state alone.\n"
            "Algorithms (--algorithms, comma separated; default all): ols, ridge (degree-2\n"
            "polynomial), knn (k = 5, standardised), boosting and forest (XGBoost; forest =\n"
            "100 trees, 5-row leaves, 0.632 row subsample), and with the hybrid model the\n"
            "observer (an extended Kalman filter of the wire's temperature and convection\n"
            "from R_tot; the tip from the model's shape, tip_sigma_mm from its covariance;\n"
            "no regressor) and model (the hybrid model alone plus the mean training\n"
            "residual). Prints and writes the comparison\n"
            "table (MODEL/sensing_cv.csv: tip RMSE mm, tip angle RMSE deg, configuration\n"
            "RMSE mm, max tip error mm per algorithm and held-out waveform), the ranking by\n"
            "worst held-out waveform and pooled, and saves the algorithm with the lowest\n"
            "worst-case tip RMSE among those without outlier frames (a held-out waveform\n"
            "whose largest frame error exceeds 4x its RMSE ranks last) (--select pooled:\n"
            "pooled; max: the lowest largest held-out frame error), refitted on every\n"
            "recording, into\n"
            "the folder MODEL\n"
            "(sensing_model.json + regressor.ubj or regressor.json). --rate: training rows\n"
            "per second of recording (default 25; scoring uses every frame).\n"
            "\n"
            "predict: writes OUT/sensing.csv (frame,time_s,tip_x_mm,tip_y_mm,tip_angle_deg,\n"
            "tip_sigma_mm,out_of_range; OUT defaults to DIR/out) from OUT/signals.csv, running\n"
            "track and sync first when it is missing. A model whose features the recording\n"
            "lacks (a voltage, another actuator type) is refused with exit 2.\n"
            "--stream: reads a header line (time_s,current_A,<the model's voltage names>;\n"
            "other columns ignored), or a power-log export as the logger wrote it (N6705\n"
            "CSV \"Sample,\"Curr avg 1\",...\" or 14585A CSV \"Time,...\", with its preamble) whose\n"
            "channels --channels names: a recording folder or recording.yaml (its channels:)\n"
            "or current=1,total=1,tap1=2,... (output numbers or column names), and one log\n"
            "sample per line on stdin, writes one\n"
            "prediction per line (sample,time_s,tip_x_mm,tip_y_mm,tip_angle_deg,\n"
            "tip_sigma_mm,out_of_range,latency_us). A line that does not parse, or is longer\n"
            "than 8192 bytes, is reported with its line number on stderr and skipped; a NaN\n"
            "sample gives NaN, flagged.\n"
            "Hybrid models and the observer stream too: the model is stepped sample by\n"
            "sample (its current taken at each 25 ms step's start), so the rows equal the\n"
            "batch predict's on the same samples.\n"
            "\n"
            "Exit status: 0 success, 2 bad usage or manifest, 1 any other failure.\n");
}

/* --algorithms ols,knn,... into a bit mask; 0 on an unknown name. */
static unsigned parse_algorithms(const char *list)
{
    unsigned mask = 0;
    char buf[256];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        int a = sensing_algorithm_parse(tok);
        if (a < 0)
            return 0;
        mask |= 1u << a;
    }
    return mask;
}

static int own_options(const char *cmd, int argc, char **argv, sensing_train_options *o)
{
    for (int i = 1; i + 1 < argc; i++) {
        const char *v = argv[i + 1];
        char *end = NULL;
        if (!strcmp(argv[i], "--algorithms")) {
            o->algorithms = parse_algorithms(v);
            if (!o->algorithms)
                return app_usage_error(cmd, "--algorithms: expected a comma separated list of "
                                            "ols, ridge, knn, boosting, forest, observer; found '%s'", v);
        } else if (!strcmp(argv[i], "--seed")) {
            unsigned long s = strtoul(v, &end, 10);
            if (end == v || *end)
                return app_usage_error(cmd, "--seed: expected a non-negative integer, found '%s'", v);
            o->seed = (unsigned)s;
        } else if (!strcmp(argv[i], "--select")) {
            if (strcmp(v, "pooled") && strcmp(v, "worst") && strcmp(v, "max"))
                return app_usage_error(cmd, "--select: expected worst, pooled or max, found '%s'",
                                       v);
            o->select_pooled = !strcmp(v, "pooled");
            o->select_max = !strcmp(v, "max");
        } else if (!strcmp(argv[i], "--rate")) {
            double r = strtod(v, &end);
            if (end == v || *end || !(r > 0.0))
                return app_usage_error(cmd, "--rate: expected a positive number of rows per "
                                            "second, found '%s'", v);
            o->train_rate_hz = r;
        }
    }
    return 0;
}

/* The length theory on each linear recording with taps: the physics
 * baseline the regressors are compared with. */
static void print_linear_baselines(const core_recording *recs, const char (*outs)[4096], int n)
{
    for (int i = 0; i < n; i++) {
        const core_actuator *act = &recs[i].actuator;
        if (act->type != CORE_ACTUATOR_LINEAR || act->n_taps < 2)
            continue;
        sensing_scores s;
        core_error err;
        core_error_clear(&err);
        if (sensing_linear_baseline(outs[i], act->taps_mm, act->n_taps, &s, &err))
            printf("length theory on %s: not available (%s)\n", recs[i].name, err.message);
        else
            printf("length theory (physics baseline, probe spans from taps_mm) on %s: tip RMSE "
                   "%.3f mm over %zu frames\n", recs[i].name, s.tip_rmse_mm, s.frames);
    }
}

/* The value of option `name`, or NULL. */
static const char *option_value(int argc, char **argv, const char *name)
{
    const char *v = NULL;
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], name))
            v = argv[i + 1];
    return v;
}

/* The hybrid model's actuator: --actuator FILE (a fitted one), else the
 * first recording's own actuator file; none (plain regressors) with
 * --physics off, for a linear actuator or an inline actuator block. */
static int physics_actuator(const char *cmd, int argc, char **argv, const core_recording *recs,
                            core_actuator *fitted, sensing_train_options *o)
{
    const char *physics = option_value(argc, argv, "--physics");
    if (physics && !strcmp(physics, "off"))
        return 0;
    if (physics && strcmp(physics, "on"))
        return app_usage_error(cmd, "--physics: expected on or off, found '%s'", physics);
    const char *file = option_value(argc, argv, "--actuator");
    o->ambient_C = recs[0].ambient_C;
    if (file) {
        core_error err;
        core_error_clear(&err);
        if (core_actuator_load(fitted, file, &err))
            return app_fail(cmd, &err);
        o->actuator = fitted;
        o->actuator_file = file;
    } else if (strcmp(recs[0].actuator.source_path, recs[0].manifest_path)) {
        o->actuator = &recs[0].actuator;
        o->actuator_file = recs[0].actuator.source_path;
    }
    if (o->actuator && o->actuator->type == CORE_ACTUATOR_LINEAR)
        o->actuator = NULL, o->actuator_file = NULL;
    return 0;
}

/* --fit: the physics actuator fitted (`smalab fit`'s least squares) to the
 * training recordings of every cross-validation fold, and to all of them
 * for the saved model, so that no held-out waveform informs its own fold's
 * model. */
typedef struct fold_fits {
    size_t n;                            /* folds fitted (one per group) */
    char groups[APP_MAX_INPUTS][64];
    core_actuator fold[APP_MAX_INPUTS];  /* fold i: fitted without group i */
    const char *group_names[APP_MAX_INPUTS];
    const core_actuator *fold_ptr[APP_MAX_INPUTS];
    core_actuator all;                   /* fitted on every recording */
    int have_all;
    fit_result res_all;                  /* its fit (MODEL/fit.json) */
    const char *names[APP_MAX_INPUTS];   /* the recordings fitted */
    size_t n_names;
    char tmp_dir[64], tmp_yaml[128];     /* the fitted actuator.yaml until the model is saved */
} fold_fits;

/* An empty fold_fits (heap: the fold actuators are large), NULL when out
 * of memory; fold_fits_destroy frees it, its actuators and its temporary
 * folder (NULL is fine). */
static fold_fits *fold_fits_create(void)
{
    return calloc(1, sizeof(fold_fits));
}

static void fold_fits_destroy(fold_fits *ff)
{
    if (!ff)
        return;
    for (size_t i = 0; i < ff->n; i++)
        core_actuator_free(&ff->fold[i]);
    if (ff->have_all)
        core_actuator_free(&ff->all);
    if (ff->tmp_dir[0]) {
        remove(ff->tmp_yaml);
        rmdir(ff->tmp_dir);
    }
    free(ff);
}

/* One fit of `params` on the recordings fr[i] with use[i]: `base` with the
 * fitted values into `out`; its result in `res`. */
static int fit_one(const char *cmd, const char *what, const fit_recording *fr, int n,
                   const int *use, const fit_param *params, size_t np, const core_actuator *base,
                   double ambient_C, core_actuator *out, fit_result *res)
{
    const fit_recording *set[APP_MAX_INPUTS];
    size_t k = 0;
    for (int i = 0; i < n; i++)
        if (use[i])
            set[k++] = &fr[i];
    fit_options fo;
    fit_options_default(&fo);
    core_error err;
    core_error_clear(&err);
    if (fit_run(set, k, params, np, &fo, res, &err))
        return app_fail(cmd, &err);
    if (!res->converged)
        fprintf(stderr, "smalab %s: the fit %s did not converge (%s): its best point is used\n",
                cmd, what, res->reason);
    double ambient = ambient_C;
    if (core_actuator_copy(out, base) ||
        fit_apply(params, np, res->value, out, &ambient, &err))
        return app_fail(cmd, &err);
    printf("fit %s:", what);
    for (size_t i = 0; i < np; i++)
        printf(" %s %.6g %s", params[i].def->name, res->value[i], params[i].def->unit);
    printf(" (%d iterations)\n", res->iterations);
    return 0;
}

/* The fitted actuator of every fold and of all recordings; the latter's
 * actuator.yaml goes to a temporary folder, from which the saved model
 * copies it (nothing is written into MODEL before the model is). */
static int fit_folds(const char *cmd, const char *params_text, const core_recording *recs,
                     const sensing_recording_ref *refs, const char (*outs)[4096], int n,
                     sensing_train_options *o, fold_fits *ff)
{
    fit_param params[FIT_MAX_PARAMS];
    fit_result res;
    size_t np = 0;
    int use[APP_MAX_INPUTS], loaded = 0, rc = 0;
    core_error err;
    core_error_clear(&err);
    const char *list = strcmp(params_text, "on") ? params_text
                                                 : fit_default_params(o->actuator->type);
    if (n > APP_MAX_INPUTS)
        return app_usage_error(cmd, "--fit: more than %d recordings", APP_MAX_INPUTS);
    if (fit_params_parse(list, o->actuator, o->ambient_C, params, &np, FIT_MAX_PARAMS, &err)) {
        core_error_prefix(&err, "--fit: ");
        return app_fail(cmd, &err);
    }
    fit_recording *fr = calloc((size_t)n, sizeof *fr);
    if (!fr) {
        core_error_set(&err, CORE_EXIT_FAILURE, "--fit: out of memory for %d recordings", n);
        return app_fail(cmd, &err);
    }
    for (; loaded < n && !rc; loaded++)
        if (fit_recording_load(&fr[loaded], &recs[loaded], outs[loaded], &err))
            rc = app_fail(cmd, &err);
    char label[APP_MAX_INPUTS][64];
    for (int i = 0; i < n; i++)
        sensing_recording_group(&refs[i], label[i], sizeof label[i]);
    for (int i = 0; !rc && i < n; i++) {
        int seen = 0;
        for (size_t g = 0; g < ff->n; g++)
            seen |= !strcmp(ff->groups[g], label[i]);
        if (seen)
            continue;
        char what[160];
        snprintf(what, sizeof what, "without %.63s", label[i]);
        for (int j = 0; j < n; j++)
            use[j] = strcmp(label[j], label[i]) != 0;
        snprintf(ff->groups[ff->n], sizeof ff->groups[0], "%.63s", label[i]);
        rc = fit_one(cmd, what, fr, n, use, params, np, o->actuator, o->ambient_C,
                     &ff->fold[ff->n], &res);
        if (!rc) {
            ff->group_names[ff->n] = ff->groups[ff->n];
            ff->fold_ptr[ff->n] = &ff->fold[ff->n];
            ff->n++;
        }
    }
    for (int j = 0; j < n; j++)
        use[j] = 1;
    if (!rc && !(rc = fit_one(cmd, "on every recording", fr, n, use, params, np, o->actuator,
                              o->ambient_C, &ff->all, &ff->res_all)))
        ff->have_all = 1;
    for (int i = 0; i < n; i++)
        ff->names[i] = recs[i].name;
    ff->n_names = (size_t)n;
    snprintf(ff->tmp_dir, sizeof ff->tmp_dir, "/tmp/smalab-sensing-fit-XXXXXX");
    if (!rc && !mkdtemp(ff->tmp_dir)) {
        ff->tmp_dir[0] = '\0';
        core_error_set(&err, CORE_EXIT_FAILURE, "--fit: cannot make a temporary folder in /tmp");
        rc = app_fail(cmd, &err);
    }
    snprintf(ff->tmp_yaml, sizeof ff->tmp_yaml, "%s/actuator.yaml", ff->tmp_dir);
    char comment[1024];
    int used = snprintf(comment, sizeof comment, "fitted by smalab sensing train --fit on every "
                        "training recording (%s):", ff->res_all.reason);
    for (size_t i = 0; i < np && used < (int)sizeof comment - 100; i++)
        used += snprintf(comment + used, sizeof comment - (size_t)used, " %s %.6g %s",
                         params[i].def->name, ff->res_all.value[i], params[i].def->unit);
    if (!rc && fit_write_actuator_yaml(o->actuator_file, o->actuator, &ff->res_all, ff->tmp_yaml,
                                       comment, &err))
        rc = app_fail(cmd, &err);
    for (int i = 0; i < loaded; i++)
        fit_recording_free(&fr[i]);
    free(fr);
    if (rc)
        return rc;
    o->actuator = &ff->all;
    o->actuator_file = ff->tmp_yaml;
    o->n_fold_actuators = ff->n;
    o->fold_groups = ff->group_names;
    o->fold_actuators = ff->fold_ptr;
    o->physics_fitted = 1;
    return 0;
}

static int train(int argc, char **argv)
{
    const char *cmd = "sensing train";
    static const char *const OWN[] = {"--algorithms", "--seed", "--rate", "--select",
                                      "--actuator", "--physics", "--fit", NULL};
    app_args a;
    int rc = app_parse_args(cmd, argc, argv, OWN, 1, &a);
    if (rc)
        return rc;
    sensing_train_options o;
    sensing_train_defaults(&o);
    if ((rc = own_options(cmd, argc, argv, &o)))
        return rc;
    if (!a.out)
        return app_usage_error(cmd, "-o MODEL is required (the folder to save the model in)");
    if (a.n_positional < 2)
        return app_usage_error(cmd, "expected at least two recording folders (different "
                                    "waveforms), found %d", a.n_positional);
    int n = a.n_positional;
    core_recording *recs = calloc((size_t)n, sizeof *recs);
    sensing_recording_ref *refs = calloc((size_t)n, sizeof *refs);
    char (*outs)[4096] = calloc((size_t)n, sizeof *outs);
    if (!recs || !refs || !outs) {
        free(recs), free(refs), free(outs);
        fprintf(stderr, "smalab %s: out of memory\n", cmd);
        return CORE_EXIT_FAILURE;
    }
    int loaded = 0;
    for (; loaded < n && rc == 0; loaded++) {
        if ((rc = app_load_recording(cmd, a.positional[loaded], &recs[loaded])))
            break;
        rc = app_output_dir(cmd, recs[loaded].dir, NULL, outs[loaded], sizeof outs[loaded]);
        if (rc == 0)
            rc = app_ensure_measured(cmd, &recs[loaded], outs[loaded], 1);
        refs[loaded].name = recs[loaded].name;
        refs[loaded].out_dir = outs[loaded];
        refs[loaded].group = recs[loaded].group;
    }
    sensing_cv_row *rows = NULL;
    size_t n_rows = 0;
    sensing_model *m = NULL;
    core_error err;
    core_error_clear(&err);
    core_actuator fitted;
    memset(&fitted, 0, sizeof fitted);
    if (rc == 0)
        rc = physics_actuator(cmd, argc, argv, recs, &fitted, &o);
    fold_fits *ff = NULL;
    const char *fit = option_value(argc, argv, "--fit");
    if (rc == 0 && fit && strcmp(fit, "off")) {
        if (!o.actuator)
            rc = app_usage_error(cmd, "--fit needs the hybrid model (--physics on, a beam "
                                      "actuator given as a file)");
        else if ((ff = fold_fits_create()))
            rc = fit_folds(cmd, fit, recs, refs, (const char(*)[4096])outs, n, &o, ff);
        else {
            core_error_set(&err, CORE_EXIT_FAILURE, "--fit: out of memory");
            rc = app_fail(cmd, &err);
        }
    }
    if (rc == 0) {
        m = sensing_train(refs, (size_t)n, &o, &rows, &n_rows, &err);
        if (!m)
            rc = app_fail(cmd, &err);
    }
    if (rc == 0) {
        sensing_cv_table_print(stdout, rows, n_rows);
        printf("\nranking (saved: %s; --select worst|pooled|max):\n",
               o.select_max      ? "lowest largest held-out frame error"
               : o.select_pooled ? "lowest pooled held-out tip RMSE"
                                 : "lowest worst-case held-out tip RMSE");
        sensing_cv_ranking_print(stdout, rows, n_rows, sensing_model_algorithm(m));
        print_linear_baselines(recs, outs, n);
        char table[8200];
        snprintf(table, sizeof table, "%s/sensing_cv.csv", a.out);
        char fit_json[8200];
        snprintf(fit_json, sizeof fit_json, "%s/fit.json", a.out);
        if (sensing_model_save(m, a.out, &err) || sensing_cv_table_write(table, rows, n_rows, &err) ||
            (ff && ff->have_all && fit_write_json(fit_json, &ff->res_all, ff->names,
                                                  ff->n_names, NULL, 0, &err)))
            rc = app_fail(cmd, &err);
        else
            printf("saved %s model to %s (table: %s)\n",
                   sensing_algorithm_name(sensing_model_algorithm(m)), a.out, table);
    }
    sensing_model_destroy(m);
    core_actuator_free(&fitted);
    fold_fits_destroy(ff);
    free(rows);
    for (int i = 0; i < loaded && i < n; i++)
        core_recording_free(&recs[i]);
    free(recs), free(refs), free(outs);
    return rc;
}

static double now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e6 + (double)ts.tv_nsec * 1e-3;
}

/* predict MODEL --stream [--channels SPEC]: a header (signals.csv-style
 * names, or a power-log export's header and preamble), then one sample per
 * line on stdin; one prediction per line on stdout with its latency. */
static int predict_stream(const char *cmd, const char *model_path, const char *channels)
{
    core_error err;
    core_error_clear(&err);
    app_stream_channels ch;
    memset(&ch, 0, sizeof ch);
    if (channels && app_stream_channels_parse(channels, &ch, &err))
        return app_fail(cmd, &err);
    sensing_model *m = sensing_model_load(model_path, &err);
    if (!m)
        return app_fail(cmd, &err);
    app_stream_input in;
    if (app_stream_input_open(&in, stdin, &ch, &err)) {
        sensing_model_destroy(m);
        return app_fail(cmd, &err);
    }
    const char *names[APP_STREAM_MAX_COLUMNS];
    for (size_t i = 0; i < in.n_columns; i++)
        names[i] = in.names[i];
    sensing_stream *st = sensing_stream_create(m, names, in.n_columns, &err);
    if (!st) {
        if (in.raw) /* the columns are the ones --channels names */
            core_error_prefix(&err, "--channels %s: ", channels);
        sensing_model_destroy(m);
        return app_fail(cmd, &err);
    }
    printf("sample,time_s,tip_x_mm,tip_y_mm,tip_angle_deg,tip_sigma_mm,out_of_range,latency_us\n");
    fflush(stdout);
    double row[SENSING_PREDICTION_COLUMNS], v[APP_STREAM_MAX_COLUMNS];
    char line[APP_STREAM_LINE_MAX + 1];
    size_t line_no = in.header_lines;
    int got;
    core_error_clear(&err);
    while ((got = app_stream_read_line(stdin, line, &err)) != 0) {
        line_no++;
        if (got > 0 && line[strspn(line, " \r\n")] == '\0')
            continue; /* blank (an export's trailing line) */
        double t0 = now_us();
        if (got < 0 || app_stream_input_values(&in, line, v, &err) ||
            sensing_stream_push(st, v, row, &err)) {
            fprintf(stderr, "smalab %s: stdin:%zu: %s (line skipped)\n", cmd, line_no, err.message);
            core_error_clear(&err);
            continue;
        }
        double latency = now_us() - t0;
        printf("%.0f,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%.1f\n", row[0], row[1], row[2], row[3],
               row[4], row[5], (int)row[6], latency);
        fflush(stdout);
    }
    sensing_stream_destroy(st);
    sensing_model_destroy(m);
    return CORE_EXIT_OK;
}

static int predict(int argc, char **argv)
{
    const char *cmd = "sensing predict";
    /* --stream (a flag) and --channels SPEC are ours; the rest is the common
     * parser's. */
    int stream = 0;
    const char *channels = NULL;
    char *rest[APP_MAX_INPUTS + 8];
    int n_rest = 0;
    for (int i = 0; i < argc; i++) {
        if (i > 0 && !strcmp(argv[i], "--stream")) {
            stream = 1;
        } else if (i > 0 && !strcmp(argv[i], "--channels")) {
            if (++i >= argc)
                return app_usage_error(cmd, "--channels needs a value");
            channels = argv[i];
        } else if (n_rest < (int)(sizeof rest / sizeof rest[0])) {
            rest[n_rest++] = argv[i];
        } else {
            return app_usage_error(cmd, "too many arguments");
        }
    }
    app_args a;
    int rc = app_parse_args(cmd, n_rest, rest, NULL, 0, &a);
    if (rc)
        return rc;
    if (channels && !stream)
        return app_usage_error(cmd, "--channels goes with --stream (a recording's own "
                                    "channels: are used otherwise)");
    if (stream) {
        if (a.n_positional != 1)
            return app_usage_error(cmd, "--stream: expected MODEL only, found %d argument(s)",
                                   a.n_positional);
        return predict_stream(cmd, a.positional[0], channels);
    }
    if (a.n_positional != 2)
        return app_usage_error(cmd, "expected MODEL DIR, found %d argument(s)", a.n_positional);
    core_recording rec;
    if ((rc = app_load_recording(cmd, a.positional[1], &rec)))
        return rc;
    char out[4096], signals[8200], sensing_csv[8200];
    rc = app_output_dir(cmd, rec.dir, a.out, out, sizeof out);
    if (rc == 0)
        rc = app_ensure_measured(cmd, &rec, out, 0);
    if (rc == 0) {
        core_error err;
        core_error_clear(&err);
        snprintf(signals, sizeof signals, "%s/signals.csv", out);
        snprintf(sensing_csv, sizeof sensing_csv, "%s/sensing.csv", out);
        double flagged = NAN;
        if (app_sensing_check(a.positional[0], &rec, &err) ||
            sensing_predict_file(a.positional[0], signals, sensing_csv, &flagged, &err))
            rc = app_fail(cmd, &err);
        else
            fprintf(stderr, "smalab %s: wrote %s (%.1f %% of frames outside the training "
                    "range: out_of_range = 1)\n", cmd, sensing_csv, 100.0 * flagged);
    }
    core_recording_free(&rec);
    return rc;
}

int app_cmd_sensing(int argc, char **argv)
{
    if (argc < 2 || app_wants_help(argc, argv)) {
        sensing_usage(argc < 2 ? stderr : stdout);
        return argc < 2 ? CORE_EXIT_USAGE : CORE_EXIT_OK;
    }
    if (!strcmp(argv[1], "train"))
        return train(argc - 1, argv + 1);
    if (!strcmp(argv[1], "predict"))
        return predict(argc - 1, argv + 1);
    fprintf(stderr, "smalab sensing: unknown action '%s' (expected train or predict)\n", argv[1]);
    sensing_usage(stderr);
    return CORE_EXIT_USAGE;
}
