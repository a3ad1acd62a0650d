/* `smalab sensing train` on three `smalab sample` unimorph recordings (step,
 * sine, trapezoid) straight off the "bench" (track and sync run by train),
 * rendered from an as-built actuator that is not the nominal actuator.yaml
 * the training reads (--as-built: wire offset +5 %, convection +20 %,
 * fabrication bend 4°): leave-one-waveform-out table of the hybrid model
 * (every held-out waveform, step included, within 2 mm) against the same
 * regressors without physics, then `sensing predict`, and its refusal of a
 * recording that lacks a voltage the model needs.
 * usage: test_sensing_e2e PATH/TO/smalab */
#include "check.h"
#include "sensing.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>

static const char *smalab;
static char base[] = "/tmp/smalab-sensing-e2e-XXXXXX";

static int run(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s >>%s/stdout.txt 2>>%s/stderr.txt", smalab, args, base, base);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* Pooled RMSE of predicting each held-out recording's tip by the mean tip of
 * the others, from the tracked markers. */
static double trivial_tip_rmse(char dirs[3][512])
{
    sensing_targets t[3];
    core_error err;
    for (int w = 0; w < 3; w++) {
        char path[2048];
        snprintf(path, sizeof path, "%s/out/markers.csv", dirs[w]);
        if (sensing_targets_read(path, &t[w], &err))
            return NAN;
    }
    double se = 0.0;
    size_t n = 0;
    for (int h = 0; h < 3; h++) {
        double mx = 0, my = 0;
        size_t c = 0;
        for (int w = 0; w < 3; w++)
            for (size_t i = 0; w != h && i < t[w].n_frames; i++)
                if (isfinite(t[w].tip_x_mm[i]) && isfinite(t[w].tip_y_mm[i]))
                    mx += t[w].tip_x_mm[i], my += t[w].tip_y_mm[i], c++;
        mx /= (double)c, my /= (double)c;
        for (size_t i = 0; i < t[h].n_frames; i++)
            if (isfinite(t[h].tip_x_mm[i]) && isfinite(t[h].tip_y_mm[i]))
                se += pow(t[h].tip_x_mm[i] - mx, 2) + pow(t[h].tip_y_mm[i] - my, 2), n++;
    }
    for (int w = 0; w < 3; w++)
        sensing_targets_free(&t[w]);
    return sqrt(se / (double)n);
}

/* The tip RMSE of `alg` on held-out waveform `held` in a sensing_cv.csv. */
static double held_out_tip(const char *path, const char *alg, const char *held)
{
    FILE *fp = fopen(path, "r");
    char line[512];
    double tip = NAN;
    while (fp && fgets(line, sizeof line, fp)) {
        char a[32], h[64];
        double v;
        if (sscanf(line, "%31[^,],%63[^,],%lf", a, h, &v) == 3 && !strcmp(a, alg) && !strcmp(h, held))
            tip = v;
    }
    if (fp)
        fclose(fp);
    return tip;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(base))
        return 1;
    smalab = argv[1];
    static const char *const WAVES[3] = {"step", "sine", "trapezoid"};
    char dirs[3][512], args[4096];
    for (int w = 0; w < 3; w++) {
        snprintf(dirs[w], sizeof dirs[w], "%s/unimorph-%s", base, WAVES[w]);
        snprintf(args, sizeof args, "sample unimorph-%s -o %s --duration 8 --fps 25 --size 320x256 "
                 "--as-built offset_mm=x1.05,sma.convection_scale=1.2,fabrication_bend_deg=4",
                 WAVES[w], dirs[w]);
        check_true("smalab sample", run(args) == 0);
    }
    snprintf(args, sizeof args, "sensing train %s %s %s -o %s/model --algorithms ols,forest",
             dirs[0], dirs[1], dirs[2], base);
    check_true("sensing train (runs track and sync itself)", run(args) == 0);

    snprintf(args, sizeof args, "sensing train %s %s %s -o %s/plain --algorithms forest "
             "--physics off", dirs[0], dirs[1], dirs[2], base);
    check_true("sensing train --physics off", run(args) == 0);
    char path[700];
    snprintf(path, sizeof path, "%s/plain/sensing_cv.csv", base);
    double plain_step = held_out_tip(path, "forest", "step");
    snprintf(path, sizeof path, "%s/model/sensing_cv.csv", base);
    double worst = 0.0;
    for (int w = 0; w < 3; w++)
        worst = fmax(worst, held_out_tip(path, "forest", WAVES[w]));
    double hybrid_step = held_out_tip(path, "forest", "step");
    printf("     forest held-out step: hybrid %.3f mm, without physics %.3f mm\n", hybrid_step,
           plain_step);
    check_below("hybrid forest: worst held-out waveform tip RMSE (mm)", worst, 2.0);
    check_below("held-out step: hybrid / without physics", hybrid_step / plain_step, 0.5);
    sensing_table cv;
    core_error err;
    core_error_clear(&err);
    int have_cv = sensing_table_read(path, &cv, &err) == 0;
    /* algorithm and held_out are text: read the table as text rows instead */
    if (have_cv)
        sensing_table_free(&cv);
    FILE *fp = fopen(path, "r");
    char line[512];
    int rows = 0;
    double forest_all = NAN, ols_all = NAN;
    while (fp && fgets(line, sizeof line, fp)) {
        char alg[32], held[64];
        double tip;
        if (sscanf(line, "%31[^,],%63[^,],%lf", alg, held, &tip) == 3) {
            rows++;
            if (!strcmp(held, "all") && !strcmp(alg, "forest"))
                forest_all = tip;
            if (!strcmp(held, "all") && !strcmp(alg, "ols"))
                ols_all = tip;
        }
    }
    if (fp)
        fclose(fp);
    check_true("sensing_cv.csv: 2 algorithms x (3 held-out waveforms + all)", rows == 8);
    double trivial = trivial_tip_rmse(dirs);
    printf("     pooled held-out tip RMSE: forest %.3f mm, ols %.3f mm, trivial %.3f mm\n",
           forest_all, ols_all, trivial);
    check_below("forest held-out tip RMSE / trivial predictor's", forest_all / trivial, 0.5);

    snprintf(args, sizeof args, "sensing predict %s/model %s", base, dirs[1]);
    check_true("sensing predict", run(args) == 0);
    snprintf(path, sizeof path, "%s/out/sensing.csv", dirs[1]);
    sensing_table pred, sig;
    int ok = sensing_table_read(path, &pred, &err) == 0;
    snprintf(path, sizeof path, "%s/out/signals.csv", dirs[1]);
    ok = ok && sensing_table_read(path, &sig, &err) == 0;
    check_true("sensing.csv: one row per signals.csv row, 7 columns",
               ok && pred.n_rows == sig.n_rows && pred.n_cols == 7);
    /* On a recording it was trained on, the saved model (its regressor, the
     * physics features and their calibration, loaded from the folder) gives
     * the tracked tip back: the calibration alone moves the tip by mm. */
    sensing_targets tt;
    snprintf(path, sizeof path, "%s/out/markers.csv", dirs[1]);
    double se = 0.0;
    size_t n_tip = 0;
    if (ok && sensing_targets_read(path, &tt, &err) == 0) {
        for (size_t r = 0; r < pred.n_rows; r++) {
            long i = (long)pred.values[r * 7] - tt.frame[0];
            double dx = i >= 0 && (size_t)i < tt.n_frames ? pred.values[r * 7 + 2] - tt.tip_x_mm[i]
                                                          : NAN;
            double dy = i >= 0 && (size_t)i < tt.n_frames ? pred.values[r * 7 + 3] - tt.tip_y_mm[i]
                                                          : NAN;
            if (isfinite(dx) && isfinite(dy))
                se += dx * dx + dy * dy, n_tip++;
        }
        sensing_targets_free(&tt);
    }
    printf("     predict on a training recording: %zu frames, tip RMS %.3f mm\n", n_tip,
           n_tip ? sqrt(se / (double)n_tip) : NAN);
    check_true("predict on a training recording: most frames", n_tip >= 150);
    check_below("... tip RMS vs the tracked tip (mm)", n_tip ? sqrt(se / (double)n_tip) : NAN, 0.5);

    /* A copy of signals.csv without the tap2 column: refused, naming it. */
    char other[600];
    snprintf(other, sizeof other, "%s/no-tap2", base);
    mkdir(other, 0755);
    snprintf(path, sizeof path, "%s/signals.csv", other);
    FILE *out = fopen(path, "w");
    long drop = ok ? sensing_table_column(&sig, "tap2") : -1;
    for (size_t c = 0; out && ok && c < sig.n_cols; c++)
        if ((long)c != drop)
            fprintf(out, "%s%s", c ? "," : "", sig.names[c]);
    for (size_t r = 0; out && ok && r < sig.n_rows; r++) {
        fprintf(out, "\n");
        for (size_t c = 0, first = 1; c < sig.n_cols; c++)
            if ((long)c != drop) {
                fprintf(out, "%s%.10g", first ? "" : ",", sig.values[r * sig.n_cols + c]);
                first = 0;
            }
    }
    if (out)
        fclose(out);
    snprintf(args, sizeof args, "sensing predict %s/model %s -o %s", base, dirs[1], other);
    check_true("predict without tap2 exits 2", drop >= 0 && run(args) == 2);
    char cmd[1400];
    snprintf(cmd, sizeof cmd, "grep -q 'tap2' %s/stderr.txt", base);
    check_true("its error names tap2", system(cmd) == 0);
    snprintf(path, sizeof path, "%s/sensing.csv", other);
    struct stat st;
    check_true("nothing written for the refused recording", stat(path, &st) != 0);
    snprintf(args, sizeof args, "sensing predict %s/no-such-model %s", base, dirs[1]);
    check_true("missing model exits 1", run(args) == 1);
    check_true("train without -o exits 2", run("sensing train a b") == 2);

    if (ok) {
        sensing_table_free(&pred);
        sensing_table_free(&sig);
    }
    if (check_failures == 0) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", base);
        if (system(cmd) != 0)
            printf("     could not remove %s\n", base);
    } else {
        printf("     outputs kept in %s\n", base);
    }
    return check_exit_status();
}
