/* The observer (issue 16): (b) the Kalman filter's linear algebra against
 * the closed form of a scalar linear system, whose steady-state covariance
 * and gain solve the Riccati equation; (a) on `smalab sample --as-built`
 * recordings (the wire's convection x1.2, offset x1.05, bend 4°: physics
 * that is not actuator.yaml's), fitted on sine and trapezoid and run on the
 * step: its tip error and its wire temperature against the rendered truth
 * (truth.json), each against the open-loop model with the same offsets.
 * usage: test_sensing_observer PATH/TO/smalab */
#include "check.h"
#include "model_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* x(k+1) = a x(k) + w (var q), z = c x + v (var r): the prior variance P of
 * the steady state solves c^2 P^2 + (r (1 - a^2) - q c^2) P - q r = 0. */
static void riccati_scalar(void)
{
    const double a = 0.9, c = 2.0, q = 0.5, r = 3.0;
    double b = r * (1 - a * a) - q * c * c;
    double P_prior = (-b + sqrt(b * b + 4 * c * c * q * r)) / (2 * c * c);
    double K_closed = P_prior * c / (c * c * P_prior + r);
    double x = 0.0, P = 10.0, F = a, Q = q, H = c, R = r, K = NAN, nis = NAN;
    for (int k = 0; k < 200; k++) {
        sensing_ekf_predict(1, &F, &Q, &P);
        double before = P, x0 = x, nu = 1.0;
        if (sensing_ekf_update(1, 1, &x, &P, &H, &nu, &R, &nis))
            break;
        K = (x - x0) / nu;
        if (k == 199) {
            check_near("steady prior covariance = Riccati root", before, P_prior, 1e-12);
            check_near("NIS of a unit innovation = 1/(c^2 P + r)", nis,
                       1.0 / (c * c * P_prior + r), 1e-12);
        }
    }
    check_near("steady gain = P c/(c^2 P + r)", K, K_closed, 1e-12);
    check_near("steady posterior = P r/(c^2 P + r)", P, P_prior * r / (c * c * P_prior + r), 1e-12);
    /* two states, one measurement: the gain of the information form */
    double F2[4] = {1, 0.1, 0, 1}, Q2[4] = {0.01, 0, 0, 0.02}, P2[4] = {1, 0.2, 0.2, 2};
    double H2[2] = {1, 0.5}, R2 = 0.3, x2[2] = {0, 0}, nu2 = 1.0;
    sensing_ekf_predict(2, F2, Q2, P2);
    double Pp[4];
    memcpy(Pp, P2, sizeof Pp);
    sensing_ekf_update(2, 1, x2, P2, H2, &nu2, &R2, NULL);
    double S = Pp[0] * 1 + Pp[1] * 0.5 + 0.5 * (Pp[2] + 0.5 * Pp[3]) + R2;
    check_near("2-state gain K0 = (P H')0 / S", x2[0], (Pp[0] + 0.5 * Pp[1]) / S, 1e-12);
    check_near("2-state gain K1 = (P H')1 / S", x2[1], (Pp[2] + 0.5 * Pp[3]) / S, 1e-12);
}

static const char *smalab;
static char base[] = "/tmp/smalab-sensing-observer-XXXXXX";

static int run_smalab(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s >>%s/log.txt 2>&1", smalab, args, base);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* The rendered truth per frame: wire temperature and marker positions. */
typedef struct truth {
    size_t n, nm;
    double *T, *x, *y;
} truth;

static int truth_read(const char *dir, truth *t)
{
    char path[1100];
    snprintf(path, sizeof path, "%.900s/truth.json", dir);
    core_error err;
    cJSON *root = core_json_read(path, &err);
    const cJSON *frames = root ? cJSON_GetObjectItemCaseSensitive(root, "frames") : NULL;
    if (!cJSON_IsArray(frames))
        return -1;
    t->n = (size_t)cJSON_GetArraySize(frames);
    t->nm = (size_t)cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(frames->child, "x_mm"));
    t->T = malloc(t->n * sizeof *t->T);
    t->x = malloc(t->n * t->nm * sizeof *t->x);
    t->y = malloc(t->n * t->nm * sizeof *t->y);
    size_t k = 0;
    for (const cJSON *f = frames->child; f; f = f->next, k++) {
        t->T[k] = cJSON_GetObjectItemCaseSensitive(f, "temperature_C")->valuedouble;
        const cJSON *x = cJSON_GetObjectItemCaseSensitive(f, "x_mm")->child;
        const cJSON *y = cJSON_GetObjectItemCaseSensitive(f, "y_mm")->child;
        for (size_t j = 0; j < t->nm && x && y; j++, x = x->next, y = y->next) {
            t->x[k * t->nm + j] = x->valuedouble;
            t->y[k * t->nm + j] = y->valuedouble;
        }
    }
    cJSON_Delete(root);
    return 0;
}

/* A recording as the observer reads it, with the truth as its targets. */
static int load(const char *dir, sensing_observer_data *d, truth *t)
{
    char out[1100];
    snprintf(out, sizeof out, "%.900s/out", dir);
    sensing_recording_ref ref = {"x", out, NULL};
    core_error err;
    if (sensing_observer_data_read(&ref, "total", d, &err) || truth_read(dir, t)) {
        printf("cannot read %s: %s\n", dir, err.message);
        return -1;
    }
    for (size_t k = 0; k < d->n && k < t->n; k++) { /* frame k of signals.csv is truth's */
        size_t nm = d->n_markers;
        for (size_t j = 0; j < nm && nm == t->nm; j++) {
            d->cfg[k * 2 * nm + 2 * j] = t->x[k * nm + j];
            d->cfg[k * 2 * nm + 2 * j + 1] = t->y[k * nm + j];
        }
        d->tip[3 * k] = t->x[k * nm + nm - 1];
        d->tip[3 * k + 1] = t->y[k * nm + nm - 1];
        d->tip[3 * k + 2] = atan2(t->y[k * nm + nm - 1] - t->y[k * nm + nm - 2],
                                  t->x[k * nm + nm - 1] - t->x[k * nm + nm - 2]) * 180 / M_PI;
        d->tracked[k] = isfinite(d->r_ohm[k]);
    }
    return 0;
}

/* Tip RMSE / max and temperature RMSE of one run against the truth. */
static void errors(const sensing_observer_params *op, const sensing_physics_out *o,
                   const sensing_observer_data *d, const truth *t, double *tip_rmse,
                   double *tip_max, double *T_rmse, int verbose)
{
    double se = 0, te = 0, mx = 0;
    size_t n = 0;
    for (size_t k = 0; k < d->n && k < t->n; k++) {
        if (!d->tracked[k] || !isfinite(o[k].tip_x_mm))
            continue;
        double row[SENSING_PREDICTION_COLUMNS];
        sensing_observer_fill_row(op, &o[k], d->current_A[k], d->r_ohm[k], row);
        double e = hypot(row[2] - d->tip[3 * k], row[3] - d->tip[3 * k + 1]);
        se += e * e;
        mx = fmax(mx, e);
        te += pow(o[k].temperature_C - t->T[k], 2);
        n++;
        if (verbose && k % 10 == 0)
            printf("  t %6.2f I %.3f tip err %6.2f T %6.1f true %6.1f xi %.3f\n", d->time_s[k],
                   d->current_A[k], e, o[k].temperature_C, t->T[k], o[k].xi);
    }
    *tip_rmse = sqrt(se / (double)n);
    *tip_max = mx;
    *T_rmse = sqrt(te / (double)n);
}

/* The stream (sensing_stream_push, one sample at a time) against the batch
 * (sensing_model_predict) on the same rows of signals.csv: the largest
 * difference of the numbers, relative to max(1, |batch|). */
static double stream_vs_batch(const sensing_model *m, const char *dir, int *flags_differ)
{
    char path[1100];
    snprintf(path, sizeof path, "%.900s/out/signals.csv", dir);
    sensing_table s;
    core_error err;
    double *rows = NULL, worst = 0.0, r[SENSING_PREDICTION_COLUMNS];
    size_t n = 0;
    if (sensing_table_read(path, &s, &err) || sensing_model_predict(m, &s, path, &rows, &n, &err))
        return INFINITY;
    sensing_stream *st = sensing_stream_create(m, (const char *const *)s.names, s.n_cols, &err);
    *flags_differ = 0;
    for (size_t k = 0; st && k < n; k++) {
        if (sensing_stream_push(st, s.values + k * s.n_cols, r, &err))
            worst = INFINITY;
        const double *b = rows + k * SENSING_PREDICTION_COLUMNS;
        for (int c = 2; c < 6; c++)
            if (isfinite(b[c]) || isfinite(r[c]))
                worst = fmax(worst, fabs(r[c] - b[c]) / fmax(1.0, fabs(b[c])));
        *flags_differ += r[6] != b[6];
    }
    if (!st)
        worst = INFINITY;
    sensing_stream_destroy(st);
    sensing_table_free(&s);
    free(rows);
    return worst;
}

/* The observer of `op` as a sensing model (what sensing_train saves). */
static sensing_model *observer_model(const core_actuator *a, const sensing_observer_params *op)
{
    sensing_model *m = calloc(1, sizeof *m);
    m->voltages = calloc(1, sizeof *m->voltages);
    if (!m->voltages || core_actuator_copy(&m->actuator, a)) {
        free(m);
        return NULL;
    }
    m->algorithm = SENSING_OBSERVER;
    m->n_voltages = 1;
    snprintf(m->voltages[0], sizeof m->voltages[0], "total");
    snprintf(m->total, sizeof m->total, "total");
    m->physics = 1;
    m->ambient_C = 21.0;
    m->observer = *op;
    return m;
}

/* Hybrid models stream (issue 16): the observer fitted on sine and
 * trapezoid, and a hybrid regressor trained on them, streamed over the step. */
static void streaming(char dirs[3][512], const core_actuator *a, const char *actuator_file,
                      const sensing_observer_params *op)
{
    sensing_model *mo = observer_model(a, op);
    int flags = -1;
    check_near("observer: stream = batch predict (relative difference)",
               mo ? stream_vs_batch(mo, dirs[0], &flags) : NAN, 0.0, 0.0); /* bit for bit */
    check_true("stream flags = batch flags", flags == 0);
    sensing_model_destroy(mo);
    char outs[3][600];
    sensing_recording_ref refs[2];
    for (int w = 0; w < 3; w++)
        snprintf(outs[w], sizeof outs[w], "%.500s/out", dirs[w]);
    refs[0] = (sensing_recording_ref){"sine", outs[1], NULL};
    refs[1] = (sensing_recording_ref){"trapezoid", outs[2], NULL};
    static const sensing_algorithm ALGS[1] = {SENSING_OLS};
    for (int i = 0; i < 1; i++) {
        sensing_train_options o;
        sensing_train_defaults(&o);
        o.quiet = 1;
        o.actuator = a;
        o.actuator_file = actuator_file;
        o.algorithms = 1u << ALGS[i];
        sensing_cv_row *rows = NULL;
        size_t n_rows = 0;
        core_error err;
        sensing_model *m = sensing_train(refs, 2, &o, &rows, &n_rows, &err);
        if (!check_true("sensing_train (hybrid)", m != NULL))
            return;
        double d = stream_vs_batch(m, dirs[0], &flags);
        check_below("hybrid ols: stream = batch predict (relative difference)", d, 1e-9);
        check_true("stream flags = batch flags", flags == 0);
        sensing_model_destroy(m);
        free(rows);
    }
}

static void as_built(const char *given)
{
    static const char *const W[3] = {"step", "sine", "trapezoid"};
    char dirs[3][512];
    for (int w = 0; w < 3; w++) {
        snprintf(dirs[w], sizeof dirs[w], "%.400s/%s", given ? given : base, W[w]);
        if (given)
            continue;
        char args[2048];
        snprintf(args, sizeof args, "sample unimorph-%s -o %s --duration 12 --fps 25 --size "
                 "320x256 --as-built offset_mm=x1.05,sma.convection_scale=1.2,"
                 "fabrication_bend_deg=4", W[w], dirs[w]);
        check_true("smalab sample --as-built", run_smalab(args) == 0);
        snprintf(args, sizeof args, "track %s", dirs[w]);
        check_true("smalab track", run_smalab(args) == 0);
        snprintf(args, sizeof args, "sync %s", dirs[w]);
        check_true("smalab sync", run_smalab(args) == 0);
    }
    sensing_observer_data d[3];
    truth t[3];
    for (int w = 0; w < 3; w++)
        if (!check_true("recording read (signals.csv, markers.csv, truth.json)",
                        load(dirs[w], &d[w], &t[w]) == 0))
            return;
    core_actuator a;
    core_error err;
    char path[1100];
    snprintf(path, sizeof path, "%s/actuator.yaml", dirs[0]);
    if (core_actuator_load(&a, path, &err)) {
        check_true(err.message, 0);
        return;
    }
    unsigned char use[3] = {0, 1, 1}; /* trained on sine and trapezoid, tested on the step */
    sensing_observer_params obs, open;
    sensing_physics_out *o = malloc(d[0].n * sizeof *o);
    if (sensing_observer_fit(&a, 21.0, d, 3, use, 1, &obs, &err) ||
        sensing_observer_fit(&a, 21.0, d, 3, use, 0, &open, &err)) {
        check_true(err.message, 0);
        return;
    }
    printf("observer: R noise %.3g Ohm, bias %.4f Ohm, q_T %g C^2/s\n", sqrt(obs.r_var_ohm2),
           obs.bias_ohm, obs.q_T_C2_s);
    double tip_o, max_o, T_o, tip_l, max_l, T_l;
    sensing_observer_run(&a, 21.0, &open, &d[0], o, NULL, NULL, &err);
    errors(&open, o, &d[0], &t[0], &tip_l, &max_l, &T_l, getenv("OBSERVER_VERBOSE") != NULL);
    sensing_observer_run(&a, 21.0, &obs, &d[0], o, NULL, NULL, &err);
    errors(&obs, o, &d[0], &t[0], &tip_o, &max_o, &T_o, getenv("OBSERVER_VERBOSE") != NULL);
    printf("step held out: tip RMSE observer %.3f mm (max %.3f), open loop %.3f mm (max %.3f); "
           "T RMSE observer %.2f C, open loop %.2f C\n", tip_o, max_o, tip_l, max_l, T_o, T_l);
    /* measured: 4.53 / 9.34 mm (0.48) and 3.50 / 8.65 °C (0.40) */
    check_below("observer tip RMSE / open loop (held-out step, truth)", tip_o / tip_l, 0.7);
    check_below("observer T RMSE / open loop (held-out step, truth)", T_o / T_l, 0.7);
    free(o);
    streaming(dirs, &a, path, &obs);
    core_actuator_free(&a);
    for (int w = 0; w < 3; w++) {
        sensing_observer_data_free(&d[w]);
        free(t[w].T), free(t[w].x), free(t[w].y);
    }
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    riccati_scalar();
    if (argc < 2) {
        fprintf(stderr, "usage: %s PATH/TO/smalab [RECORDINGS]\n", argv[0]);
        return 2;
    }
    smalab = argv[1];
    if (argc < 3 && !mkdtemp(base))
        return 1;
    as_built(argc >= 3 ? argv[2] : NULL);
    if (argc < 3) {
        char cmd[128];
        snprintf(cmd, sizeof cmd, "rm -rf %s", base);
        if (system(cmd) != 0)
            printf("could not remove %s\n", base);
    }
    return check_failures ? 1 : 0;
}
