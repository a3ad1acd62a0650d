/* cmd_fit.c — `smalab fit DIR... [-p NAME,...] [--holdout DIR...] [-o OUT]`:
 * the as-built actuator from its recordings (fit/fit.h, docs/fit.md). */
#include "app.h"
#include "core.h"
#include "fit.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const CMD = "fit";

static void print_help(void)
{
    printf("usage: smalab fit DIR... [-p NAME[=LO:HI],...] [--holdout DIR...] [-o OUT]\n"
           "                 [--max-iter N] [--threads N]\n"
           "Fits parameters of the recordings' actuator to what was tracked: every marker of\n"
           "every modelled frame in the beam frame, weighted by quality (a linear actuator:\n"
           "the tracked strain), with the model driven by each recording's synced current\n"
           "exactly as `smalab run` drives it (M_fab stays fitted to the rest frame).\n"
           "A recording without DIR/out/markers.csv and signals.csv is tracked and synced first.\n"
           "Optimiser: GSL's trust-region Levenberg-Marquardt; the Jacobian's simulations run\n"
           "in parallel (--threads, default 2). A parameter the data cannot determine (95 %%\n"
           "interval wider than its bounds, |correlation| > 0.95, or at a bound) is reported so.\n"
           "\n"
           "  -p LIST        parameters (default: unimorph %s; linear %s):\n",
           fit_default_params(CORE_ACTUATOR_UNIMORPH), fit_default_params(CORE_ACTUATOR_LINEAR));
    for (const fit_param_def *d = fit_param_defs(); d->name; d++)
        printf("                   %-17s %-5s default bounds %g:%g  %s\n", d->name, d->unit, d->lo,
               d->hi, d->what);
    printf("  --holdout DIR...  recordings never fitted on, scored with the fitted actuator;\n"
           "                 without it and with 3 or more recordings: leave-one-recording-out\n"
           "  -o OUT         output folder (default FIRST_DIR/out/fit): actuator.yaml, fit.json,\n"
           "                 fit_cv.csv, plots/fit_tip.png, plots/fit_residuals.png,\n"
           "                 plots/fit_correlation.png\n"
           "  --max-iter N   trust-region iterations (default 40)\n"
           "Exit status: 0 converged; 1 no convergence (fit.json has \"converged\": false and\n"
           "the best point; no actuator.yaml) or any other failure; 2 bad usage, an unknown\n"
           "parameter, a bound outside its physical range, a start outside its bounds.\n");
}

typedef struct inputs {
    const char *dirs[APP_MAX_INPUTS];
    int n_fit, n_holdout; /* dirs[0..n_fit) fitted, then n_holdout held out */
    const char *params, *out;
    fit_options opt;
    fit_param p[FIT_MAX_PARAMS]; /* -p (or the default set) parsed against recording 0 */
    size_t np;
} inputs;

static int out_of_memory(void)
{
    fprintf(stderr, "smalab %s: out of memory\n", CMD);
    return CORE_EXIT_FAILURE;
}

static int parse_int(const char *flag, const char *v, int lo, int hi, int *out)
{
    char *end;
    long x = strtol(v, &end, 10);
    if (end == v || *end || x < lo || x > hi)
        return app_usage_error(CMD, "%s: expected a whole number %d..%d, found '%s'", flag, lo, hi, v);
    *out = (int)x;
    return 0;
}

static int parse_inputs(int argc, char **argv, inputs *in)
{
    memset(in, 0, sizeof *in);
    fit_options_default(&in->opt);
    in->opt.progress = 1;
    int holdout = 0, rc;
    const char *fit_dirs[APP_MAX_INPUTS], *hold_dirs[APP_MAX_INPUTS];
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int has_value = i + 1 < argc;
        if (!strcmp(a, "--holdout")) {
            holdout = 1;
        } else if (!strcmp(a, "-p") || !strcmp(a, "-o") || !strcmp(a, "--output") ||
                   !strcmp(a, "--max-iter") || !strcmp(a, "--threads")) {
            if (!has_value)
                return app_usage_error(CMD, "%s needs a value", a);
            const char *v = argv[++i];
            if (!strcmp(a, "-p"))
                in->params = v;
            else if (!strcmp(a, "--max-iter") && (rc = parse_int(a, v, 1, 10000, &in->opt.max_iterations)))
                return rc;
            else if (!strcmp(a, "--threads") && (rc = parse_int(a, v, 1, 16, &in->opt.threads)))
                return rc;
            else if (a[1] == 'o' || !strcmp(a, "--output"))
                in->out = v;
            holdout = 0;
        } else if (a[0] == '-') {
            return app_usage_error(CMD, "unknown option '%s' (smalab fit --help)", a);
        } else if (in->n_fit + in->n_holdout >= APP_MAX_INPUTS) {
            return app_usage_error(CMD, "more than %d recordings", APP_MAX_INPUTS);
        } else if (holdout) {
            hold_dirs[in->n_holdout++] = a;
        } else {
            fit_dirs[in->n_fit++] = a;
        }
    }
    if (in->n_fit == 0)
        return app_usage_error(CMD, "expected at least one recording folder to fit");
    for (int i = 0; i < in->n_fit; i++)
        in->dirs[i] = fit_dirs[i];
    for (int i = 0; i < in->n_holdout; i++)
        in->dirs[in->n_fit + i] = hold_dirs[i];
    return 0;
}

/* The parameters (-p, else the default set) against the first recording's
 * actuator: checked before any recording is tracked, so a bad name or
 * bound costs no decoding pass. */
static int parse_params(inputs *in, const core_recording *rec)
{
    const char *list = in->params ? in->params : fit_default_params(rec->actuator.type);
    core_error err;
    core_error_clear(&err);
    if (fit_params_parse(list, &rec->actuator, rec->ambient_C, in->p, &in->np, FIT_MAX_PARAMS,
                         &err))
        return app_fail(CMD, &err);
    return 0;
}

/* Loads every recording, tracking and syncing those without outputs. */
static int load_all(inputs *in, core_recording *recs, fit_recording *fr, int *loaded)
{
    int n = in->n_fit + in->n_holdout;
    for (*loaded = 0; *loaded < n; (*loaded)++) {
        int i = *loaded, rc;
        if ((rc = app_load_recording(CMD, in->dirs[i], &recs[i])))
            return rc;
        if (i == 0 && (rc = parse_params(in, &recs[0]))) {
            core_recording_free(&recs[0]);
            return rc;
        }
        char out[4096];
        if ((rc = app_output_dir(CMD, recs[i].dir, NULL, out, sizeof out)) ||
            (rc = app_ensure_measured(CMD, &recs[i], out, 1))) {
            core_recording_free(&recs[i]);
            return rc;
        }
        core_error err;
        core_error_clear(&err);
        if (fit_recording_load(&fr[i], &recs[i], out, &err)) {
            fit_recording_free(&fr[i]);
            core_recording_free(&recs[i]);
            return app_fail(CMD, &err);
        }
        if (recs[i].actuator.type != recs[0].actuator.type) {
            fit_recording_free(&fr[i]);
            core_recording_free(&recs[i]);
            return app_usage_error(CMD, "%s: a different actuator type from %s: one fit is one "
                                   "actuator", in->dirs[i], in->dirs[0]);
        }
    }
    return 0;
}

static void score_row(const fit_recording *r, const char *role, const fit_param *p, size_t n,
                      const double *values, fit_score_row *row)
{
    snprintf(row->recording, sizeof row->recording, "%s", r->name);
    snprintf(row->role, sizeof row->role, "%s", role);
    core_error err;
    core_error_clear(&err);
    if (fit_score(r, p, n, NULL, &row->nominal, &err))
        fprintf(stderr, "smalab fit: %s: nominal score: %s\n", r->name, err.message);
    core_error_clear(&err);
    if (fit_score(r, p, n, values, &row->fitted, &err))
        fprintf(stderr, "smalab fit: %s: fitted score: %s\n", r->name, err.message);
}

/* Leave-one-recording-out over the fitted set: fit on the others, score
 * the one left out. */
static void leave_one_out(const fit_recording *const *fr, int n, const fit_param *p, size_t np,
                          const fit_options *o, fit_score_row *rows, size_t *n_rows)
{
    const fit_recording *others[APP_MAX_INPUTS];
    fit_options quiet = *o;
    quiet.progress = 0;
    for (int i = 0; i < n; i++) {
        int k = 0;
        for (int j = 0; j < n; j++)
            if (j != i)
                others[k++] = fr[j];
        fit_result r;
        core_error err;
        core_error_clear(&err);
        fprintf(stderr, "smalab fit: leave-one-out: fitting without %s\n", fr[i]->name);
        if (fit_run(others, (size_t)k, p, np, &quiet, &r, &err)) {
            fprintf(stderr, "smalab fit: leave-one-out without %s: %s\n", fr[i]->name, err.message);
            continue;
        }
        score_row(fr[i], "left_out", p, np, r.value, &rows[(*n_rows)++]);
    }
}

static int write_outputs(const inputs *in, const core_recording *recs, const fit_recording *fr,
                         const fit_result *res, const fit_score_row *rows, size_t n_rows)
{
    core_error err;
    core_error_clear(&err);
    char path[4200];
    const char *names[APP_MAX_INPUTS];
    for (int i = 0; i < in->n_fit; i++)
        names[i] = fr[i].name;
    if (core_mkdir_p(in->out, &err))
        return app_fail(CMD, &err);
    snprintf(path, sizeof path, "%s/fit.json", in->out);
    if (fit_write_json(path, res, names, (size_t)in->n_fit, rows, n_rows, &err))
        return app_fail(CMD, &err);
    snprintf(path, sizeof path, "%s/fit_cv.csv", in->out);
    if (fit_write_scores_csv(path, rows, n_rows, &err))
        return app_fail(CMD, &err);
    if (app_fit_plots(in->out, fr, (size_t)in->n_fit, res, &err))
        return app_fail(CMD, &err);
    snprintf(path, sizeof path, "%s/actuator.yaml", in->out);
    if (!res->converged) {
        remove(path); /* an earlier fit's file must not pass for this one's */
        return 0;
    }
    if (!strcmp(recs[0].actuator.source_path, recs[0].manifest_path)) {
        fprintf(stderr, "smalab fit: %s gives its actuator inline: no actuator.yaml written (the "
                "fitted values are in fit.json)\n", recs[0].manifest_path);
        return 0;
    }
    char comment[2048];
    int used = snprintf(comment, sizeof comment, "fitted by smalab fit (%s) from", res->reason);
    for (int i = 0; i < in->n_fit && used < (int)sizeof comment - 300; i++)
        used += snprintf(comment + used, sizeof comment - (size_t)used, " %s", fr[i].name);
    for (size_t i = 0; i < res->n_params && used < (int)sizeof comment - 100; i++)
        used += snprintf(comment + used, sizeof comment - (size_t)used, "; %s %.6g +- %.2g %s%s",
                         res->params[i].def->name, res->value[i], 1.96 * res->std_error[i],
                         res->params[i].def->unit, res->determined[i] ? "" : " (NOT determined)");
    if (fit_write_actuator_yaml(recs[0].actuator.source_path, &fr[0].actuator, res, path, comment,
                                &err))
        return app_fail(CMD, &err);
    return 0;
}

static int fit_main(const inputs *in, const core_recording *recs, const fit_recording *fr)
{
    const fit_param *p = in->p;
    size_t np = in->np;
    core_error err;
    core_error_clear(&err);
    const fit_recording *fitted[APP_MAX_INPUTS];
    for (int i = 0; i < in->n_fit; i++)
        fitted[i] = &fr[i];
    size_t n_all = (size_t)(in->n_fit + in->n_holdout), n_rows = 0;
    fit_result *res = calloc(1, sizeof *res); /* large (its correlation matrix): not on the stack */
    fit_score_row *rows = calloc(2 * n_all + 1, sizeof *rows);
    int rc = !res || !rows ? out_of_memory() : 0;
    if (!rc && fit_run(fitted, (size_t)in->n_fit, p, np, &in->opt, res, &err))
        rc = app_fail(CMD, &err);
    if (!rc) {
        fit_print_result(stdout, res);
        for (int i = 0; i < in->n_fit; i++)
            score_row(&fr[i], "fitted", p, np, res->value, &rows[n_rows++]);
        for (int i = 0; i < in->n_holdout; i++)
            score_row(&fr[in->n_fit + i], "holdout", p, np, res->value, &rows[n_rows++]);
        if (in->n_holdout == 0 && in->n_fit >= 3)
            leave_one_out(fitted, in->n_fit, p, np, &in->opt, rows, &n_rows);
        fit_print_scores(stdout, rows, n_rows);
        rc = write_outputs(in, recs, fr, res, rows, n_rows);
    }
    if (!rc && !res->converged) {
        fprintf(stderr, "smalab fit: %s; the best point is in %s/fit.json (\"converged\": false)\n",
                res->reason, in->out);
        rc = CORE_EXIT_FAILURE;
    } else if (!rc) {
        fprintf(stderr, "smalab fit: wrote %s/actuator.yaml, fit.json, fit_cv.csv, plots/\n",
                in->out);
    }
    free(rows);
    free(res);
    return rc;
}

int app_cmd_fit(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        print_help();
        return CORE_EXIT_OK;
    }
    inputs *in = calloc(1, sizeof *in);
    if (!in)
        return out_of_memory();
    int rc = parse_inputs(argc, argv, in);
    if (rc) {
        free(in);
        return rc;
    }
    int n = in->n_fit + in->n_holdout, loaded = 0;
    core_recording *recs = calloc((size_t)n, sizeof *recs);
    fit_recording *fr = calloc((size_t)n, sizeof *fr);
    char default_out[4200];
    rc = !recs || !fr ? out_of_memory() : load_all(in, recs, fr, &loaded);
    if (!rc && !in->out) {
        snprintf(default_out, sizeof default_out, "%s/out/fit", recs[0].dir);
        in->out = default_out;
    }
    if (!rc)
        rc = fit_main(in, recs, fr);
    for (int i = 0; i < loaded; i++) {
        fit_recording_free(&fr[i]);
        core_recording_free(&recs[i]);
    }
    free(recs);
    free(fr);
    free(in);
    return rc;
}
