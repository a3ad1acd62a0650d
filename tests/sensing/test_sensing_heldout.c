/* Issue 16's goal on waveforms never trained on: three recordings of one
 * unimorph rendered `--as-built` (the wire's convection x1.2, offset x1.05,
 * bend 4°: physics that is not actuator.yaml's), `smalab sensing train
 * --fit on` leave one waveform out. For the saved model (the default
 * selection), on every held-out waveform: tip RMSE <= 2 mm and the largest
 * frame error <= 4x that RMSE. Then the step's row is rebuilt by hand: a
 * model trained on sine and trapezoid alone (its fit never sees the step)
 * predicts the step, scored here against the tracked markers; it must give
 * the table's numbers, so the table is held-out data.
 * usage: test_sensing_heldout PATH/TO/smalab [RECORDINGS] */
#include "check.h"
#include "sensing.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *smalab;
static char base[] = "/tmp/smalab-sensing-heldout-XXXXXX";
static const char *const W[3] = {"step", "sine", "trapezoid"};

static int run_smalab(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s >>%s/log.txt 2>&1", smalab, args, base);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* sensing_model.json's "algorithm". */
static int saved_algorithm(const char *model, char *name, size_t size)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/sensing_model.json", model);
    core_error err;
    cJSON *root = core_json_read(path, &err);
    const cJSON *a = root ? cJSON_GetObjectItemCaseSensitive(root, "algorithm") : NULL;
    int ok = cJSON_IsString(a);
    if (ok)
        snprintf(name, size, "%s", a->valuestring);
    cJSON_Delete(root);
    return ok ? 0 : -1;
}

/* The row (algorithm, held_out) of sensing_cv.csv: tip RMSE and max, mm. */
static int cv_row(const char *model, const char *alg, const char *held_out, double *rmse,
                  double *max_mm)
{
    char path[1200], line[512];
    snprintf(path, sizeof path, "%s/sensing_cv.csv", model);
    FILE *fp = fopen(path, "r");
    int found = 0;
    while (fp && !found && fgets(line, sizeof line, fp)) {
        char a[64], h[64];
        double angle, cfg, frames;
        found = sscanf(line, "%63[^,],%63[^,],%lf,%lf,%lf,%lf,%lf", a, h, rmse, &angle, &cfg,
                       &frames, max_mm) == 7 && !strcmp(a, alg) && !strcmp(h, held_out);
    }
    if (fp)
        fclose(fp);
    return found ? 0 : -1;
}

/* Tip RMSE and max of OUT/sensing.csv against the tracked tip (the last
 * marker of markers.csv) over the frames both have. */
static int score_prediction(const char *pred_dir, const char *rec_dir, double *rmse,
                            double *max_mm, size_t *frames)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/sensing.csv", pred_dir);
    sensing_table p;
    sensing_targets t;
    core_error err;
    if (sensing_table_read(path, &p, &err))
        return -1;
    snprintf(path, sizeof path, "%s/out/markers.csv", rec_dir);
    if (sensing_targets_read(path, &t, &err)) {
        sensing_table_free(&p);
        return -1;
    }
    long cf = sensing_table_column(&p, "frame"), cx = sensing_table_column(&p, "tip_x_mm");
    long cy = sensing_table_column(&p, "tip_y_mm");
    double se = 0.0;
    *max_mm = 0.0;
    *frames = 0;
    for (size_t k = 0; cf >= 0 && cx >= 0 && cy >= 0 && k < p.n_rows; k++) {
        const double *r = p.values + k * p.n_cols;
        long i = (long)r[cf] - t.frame[0];
        if (i < 0 || (size_t)i >= t.n_frames)
            continue;
        double e = hypot(r[cx] - t.tip_x_mm[i], r[cy] - t.tip_y_mm[i]);
        if (!isfinite(e))
            continue;
        se += e * e;
        *max_mm = fmax(*max_mm, e);
        (*frames)++;
    }
    *rmse = *frames ? sqrt(se / (double)*frames) : NAN;
    sensing_table_free(&p);
    sensing_targets_free(&t);
    return 0;
}

static void heldout(const char *given)
{
    char dirs[3][512], args[4096], model[600], alg[64];
    const char *root = given ? given : base;
    for (int w = 0; w < 3; w++) {
        snprintf(dirs[w], sizeof dirs[w], "%.400s/%s", root, W[w]);
        if (given)
            continue;
        snprintf(args, sizeof args, "sample unimorph-%s -o %s --duration 12 --fps 25 --size "
                 "320x256 --as-built offset_mm=x1.05,sma.convection_scale=1.2,"
                 "fabrication_bend_deg=4", W[w], dirs[w]);
        check_true("smalab sample --as-built", run_smalab(args) == 0);
    }
    /* The observer is left out for time: it is never saved here (6-10 mm). */
    snprintf(model, sizeof model, "%s/model", base);
    snprintf(args, sizeof args, "sensing train %s %s %s -o %s --fit on "
             "--algorithms ols,ridge,knn,boosting,forest,model", dirs[0], dirs[1], dirs[2], model);
    if (!check_true("sensing train --fit on (leave one waveform out)", run_smalab(args) == 0) ||
        !check_true("the saved algorithm", saved_algorithm(model, alg, sizeof alg) == 0))
        return;
    printf("saved: %s\n", alg);
    for (int w = 0; w < 3; w++) {
        double rmse = NAN, max_mm = NAN;
        check_true("the saved algorithm's held-out row", cv_row(model, alg, W[w], &rmse,
                                                                &max_mm) == 0);
        printf("held-out %-9s tip RMSE %.3f mm, max %.3f mm (%.2fx)\n", W[w], rmse, max_mm,
               max_mm / rmse);
        /* measured (model): 0.092 / 0.323, 0.428 / 1.273, 0.477 / 1.367 mm */
        check_below("held-out tip RMSE, mm (goal 2)", rmse, 2.0);
        check_below("held-out max frame error / its RMSE (goal 4)", max_mm / rmse, 4.0);
    }
    /* The step's fold by hand: trained (and fitted) on sine and trapezoid only. */
    char fold[700], pred[700];
    snprintf(fold, sizeof fold, "%s/fold-step", base);
    snprintf(pred, sizeof pred, "%s/pred-step", base);
    snprintf(args, sizeof args, "sensing train %s %s -o %s --fit on --algorithms %s", dirs[1],
             dirs[2], fold, alg);
    check_true("sensing train on sine + trapezoid alone", run_smalab(args) == 0);
    snprintf(args, sizeof args, "sensing predict %s %s -o %s", fold, dirs[0], pred);
    if (!check_true("sensing predict on the step", run_smalab(args) == 0))
        return;
    double rmse, max_mm, table_rmse = NAN, table_max = NAN;
    size_t frames;
    if (!check_true("score the step's prediction",
                    score_prediction(pred, dirs[0], &rmse, &max_mm, &frames) == 0))
        return;
    cv_row(model, alg, "step", &table_rmse, &table_max);
    printf("step by hand: tip RMSE %.6f mm, max %.6f mm over %zu frames (table %.6f, %.6f)\n",
           rmse, max_mm, frames, table_rmse, table_max);
    check_near("step RMSE by hand = the table's held-out row, mm", rmse, table_rmse, 1e-6);
    check_near("step max by hand = the table's held-out row, mm", max_mm, table_max, 1e-6);
}

int main(int argc, char **argv)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    if (argc < 2) {
        fprintf(stderr, "usage: %s PATH/TO/smalab [RECORDINGS]\n", argv[0]);
        return 2;
    }
    smalab = argv[1];
    if (!mkdtemp(base))
        return 1;
    heldout(argc >= 3 ? argv[2] : NULL);
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", base);
    if (system(cmd) != 0)
        printf("could not remove %s\n", base);
    return check_failures ? 1 : 0;
}
