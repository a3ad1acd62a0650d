/* Grouped cross-validation, training on synthetic recordings, model save ->
 * load -> predict, sensing.csv, and the refusal of missing features.
 *
 * The recordings are a documented synthetic plant, not smalab's model: a
 * first-order thermal lag driven by I^2, a martensite fraction with play-type
 * hysteresis (transformation at 75 °C heating, 50 °C cooling), resistance
 * from the fraction and temperature, and a constant-curvature beam whose tip
 * angle is 60° (1 - xi). */
#include "check.h"
#include "sensing.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

enum { FPS = 25, FRAMES = 600, MARKERS = 6 };
static const double LEAD_S = 2.0, BEAM_MM = 100.0;

static double waveform_current(int w, double t)
{
    const double floor = 0.038, peak = 0.198;
    if (t < 0.0)
        return floor;
    switch (w) {
    case 0: /* step */
        return t < 8.0 ? peak : floor;
    case 1: /* sine */
        return t < 16.0 ? floor + (peak - floor) * 0.5 * (1.0 - cos(2.0 * M_PI * t / 16.0)) : floor;
    default: /* trapezoid */
        return t < 4.0 ? floor + (peak - floor) * t / 4.0
               : t < 8.0 ? peak
               : t < 12.0 ? peak - (peak - floor) * (t - 8.0) / 4.0
                          : floor;
    }
}

static double logistic(double T, double centre) { return 1.0 / (1.0 + exp((T - centre) / 4.0)); }

static int write_recording(const char *dir, int w, double noise_phase)
{
    mkdir(dir, 0755);
    char path[512];
    snprintf(path, sizeof path, "%s/signals.csv", dir);
    FILE *s = fopen(path, "w");
    snprintf(path, sizeof path, "%s/markers.csv", dir);
    FILE *m = fopen(path, "w");
    if (!s || !m)
        return -1;
    fprintf(s, "frame,time_s,current_A,tap1,total\n");
    fprintf(m, "frame,time_s,marker,x_px,y_px,x_mm,y_mm,quality\n");
    double T = 21.0, xi = 1.0, dt = 1.0 / FPS;
    for (int k = 0; k < FRAMES; k++) {
        double t = k * dt - LEAD_S, I = waveform_current(w, t);
        double T_new = T + dt * (2270.0 * I * I - (T - 21.0)) / 1.5;
        xi = T_new > T ? fmin(xi, logistic(T_new, 75.0)) : fmax(xi, logistic(T_new, 50.0));
        T = T_new;
        double R = 20.0 * (1.0 + 0.1 * xi) * (1.0 + 5e-4 * (T - 21.0));
        double noise = 1e-4 * sin(37.0 * k + noise_phase);
        double vt = I * R + noise, v1 = 0.5 * I * R * (1.0 + 0.002 * (1.0 - xi)) - noise;
        fprintf(s, "%d,%.10g,%.10g,%.10g,%.10g\n", k, t, I, v1, vt);
        double theta = (60.0 * M_PI / 180.0) * (1.0 - xi) + 1e-9, kappa = theta / BEAM_MM;
        for (int j = 0; j < MARKERS; j++) {
            double sj = BEAM_MM * j / (MARKERS - 1);
            double x = sin(kappa * sj) / kappa, y = (1.0 - cos(kappa * sj)) / kappa;
            fprintf(m, "%d,%.10g,%d,0,0,%.10g,%.10g,0.1\n", k, t, j, x, y);
        }
    }
    fclose(s);
    fclose(m);
    return 0;
}

static void test_grouped_split(void)
{
    enum { N = 30 };
    int group[N];
    for (int i = 0; i < N; i++)
        group[i] = (i * 7) % 3; /* interleaved, as rows of several recordings may be */
    size_t train[N], test[N], nt, ns;
    for (int g = 0; g < 3; g++) {
        sensing_grouped_split(group, N, g, train, &nt, test, &ns);
        int ok = nt + ns == N && ns == 10;
        for (size_t a = 0; a < nt; a++)
            ok &= group[train[a]] != g;
        for (size_t a = 0; a < ns; a++)
            ok &= group[test[a]] == g;
        for (size_t a = 1; a < nt; a++)
            ok &= train[a] > train[a - 1];
        check_true("grouped split: no held-out row in training, every row once", ok);
    }
}

static void test_labels(void)
{
    char l[64];
    sensing_waveform_label("unimorph-h0675-step-01", l, sizeof l);
    check_true("label step", !strcmp(l, "step"));
    sensing_waveform_label("Unimorph_Sinusoidal_2", l, sizeof l);
    check_true("label sine", !strcmp(l, "sine"));
    sensing_waveform_label("linear-trapezoid", l, sizeof l);
    check_true("label trapezoid", !strcmp(l, "trapezoid"));
    sensing_waveform_label("bench-07", l, sizeof l);
    check_true("unlabelled recording is its own group", !strcmp(l, "bench-07"));
    sensing_recording_ref r = {"bench-07-step", ".", "pulse-train"};
    sensing_recording_group(&r, l, sizeof l);
    check_true("declared group wins over the name rule", !strcmp(l, "pulse-train"));
    r.group = "";
    sensing_recording_group(&r, l, sizeof l);
    check_true("no declared group: the name rule", !strcmp(l, "step"));
}

/* Pooled RMSE of the trivial predictor (tip = mean tip of the other
 * waveforms), from the synthetic truth. */
static double trivial_tip_rmse(const char dirs[3][256])
{
    sensing_targets t[3];
    core_error err;
    for (int w = 0; w < 3; w++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/markers.csv", dirs[w]);
        sensing_targets_read(path, &t[w], &err);
    }
    double se = 0.0;
    size_t n = 0;
    for (int h = 0; h < 3; h++) {
        double mx = 0, my = 0;
        size_t c = 0;
        for (int w = 0; w < 3; w++)
            for (size_t i = 0; w != h && i < t[w].n_frames; i++, c++)
                mx += t[w].tip_x_mm[i], my += t[w].tip_y_mm[i];
        mx /= (double)c, my /= (double)c;
        for (size_t i = 0; i < t[h].n_frames; i++, n++)
            se += pow(t[h].tip_x_mm[i] - mx, 2) + pow(t[h].tip_y_mm[i] - my, 2);
    }
    for (int w = 0; w < 3; w++)
        sensing_targets_free(&t[w]);
    return sqrt(se / (double)n);
}

int main(void)
{
    test_grouped_split();
    test_labels();

    char root[128], dirs[3][256], names[3][64];
    snprintf(root, sizeof root, "/tmp/smalab_test_sensing_model_%d", (int)getpid());
    mkdir(root, 0755);
    static const char *const WAVES[3] = {"step", "sine", "trapezoid"};
    sensing_recording_ref recs[3] = {{0}};
    for (int w = 0; w < 3; w++) {
        snprintf(dirs[w], sizeof dirs[w], "%s/rec-%s", root, WAVES[w]);
        snprintf(names[w], sizeof names[w], "synthetic-%s-01", WAVES[w]);
        if (write_recording(dirs[w], w, 0.3 * w)) {
            printf("FAIL cannot write %s\n", dirs[w]);
            return 1;
        }
        recs[w].name = names[w];
        recs[w].out_dir = dirs[w];
    }

    sensing_train_options o;
    sensing_train_defaults(&o);
    o.train_rate_hz = 5.0;
    o.quiet = 1;
    sensing_cv_row *rows;
    size_t n_rows;
    core_error err;
    core_error_clear(&err);
    sensing_model *m = sensing_train(recs, 3, &o, &rows, &n_rows, &err);
    if (!check_true("train on three waveforms", m != NULL)) {
        printf("     %s\n", err.message);
        return check_exit_status();
    }
    sensing_cv_table_print(stdout, rows, n_rows);
    check_true("table: 5 algorithms x (3 folds + all)", n_rows == 5 * 4);
    double trivial = trivial_tip_rmse((const char(*)[256])dirs), best = INFINITY;
    for (size_t i = 0; i < n_rows; i++) {
        if (strcmp(rows[i].held_out, "all"))
            check_true("a fold scores every frame of its recording",
                       rows[i].scores.frames == FRAMES);
        else if (rows[i].scores.tip_rmse_mm < best)
            best = rows[i].scores.tip_rmse_mm;
    }
    printf("     trivial predictor tip RMSE %.3f mm\n", trivial);
    check_below("best held-out-waveform tip RMSE / trivial predictor's", best / trivial, 0.25);
    /* Selection: the saved algorithm has the lowest worst held-out waveform
     * (by default), recomputed here from the table; --select pooled saves
     * the lowest pooled one. */
    double worst_of[SENSING_N_ALGORITHMS], pooled_of[SENSING_N_ALGORITHMS];
    int outliers_of[SENSING_N_ALGORITHMS] = {0}; /* a held-out max > 4x its RMSE */
    for (int a = 0; a < SENSING_N_ALGORITHMS; a++)
        worst_of[a] = -INFINITY, pooled_of[a] = INFINITY;
    for (size_t i = 0; i < n_rows; i++) {
        sensing_algorithm a = rows[i].algorithm;
        if (strcmp(rows[i].held_out, "all")) {
            worst_of[a] = fmax(worst_of[a], rows[i].scores.tip_rmse_mm);
            outliers_of[a] |= rows[i].scores.tip_max_mm > 4.0 * rows[i].scores.tip_rmse_mm;
        } else {
            pooled_of[a] = rows[i].scores.tip_rmse_mm;
        }
    }
    int by_worst = 0, by_pooled = 0;
    double max_of_best = INFINITY;
    for (int a = 1; a < SENSING_N_ALGORITHMS; a++) {
        if (pooled_of[a] == INFINITY)
            continue; /* not trained (the observer and model need a hybrid model) */
        if (outliers_of[a] < outliers_of[by_worst] ||
            (outliers_of[a] == outliers_of[by_worst] && worst_of[a] < worst_of[by_worst]))
            by_worst = a;
        by_pooled = pooled_of[a] < pooled_of[by_pooled] ? a : by_pooled;
    }
    printf("     lowest worst-case: %s, lowest pooled: %s\n", sensing_algorithm_name(by_worst),
           sensing_algorithm_name(by_pooled));
    check_true("saved: the lowest worst held-out tip RMSE (those without outlier frames first)",
               (int)sensing_model_algorithm(m) == by_worst);
    sensing_train_options op = o;
    op.select_pooled = 1;
    op.algorithms = (1u << by_worst) | (1u << by_pooled) | (1u << SENSING_OLS);
    sensing_cv_row *rows_p = NULL;
    size_t n_rows_p = 0;
    sensing_model *mp = sensing_train(recs, 3, &op, &rows_p, &n_rows_p, &err);
    check_true("--select pooled: the lowest pooled tip RMSE",
               mp && (int)sensing_model_algorithm(mp) == by_pooled);
    sensing_model_destroy(mp);
    free(rows_p);
    /* --select max: the lowest largest held-out frame error (the "all" row's
     * tip_max_mm is the largest over the folds). */
    int by_max = -1;
    for (size_t i = 0; i < n_rows; i++)
        if (!strcmp(rows[i].held_out, "all") &&
            (by_max < 0 || rows[i].scores.tip_max_mm < max_of_best))
            by_max = (int)rows[i].algorithm, max_of_best = rows[i].scores.tip_max_mm;
    op.select_pooled = 0;
    op.select_max = 1;
    op.algorithms = (1u << by_max) | (1u << by_worst) | (1u << SENSING_OLS);
    mp = sensing_train(recs, 3, &op, &rows_p, &n_rows_p, &err);
    check_true("--select max: the lowest largest held-out frame error",
               mp && (int)sensing_model_algorithm(mp) == by_max);
    sensing_model_destroy(mp);
    free(rows_p);

    char model_dir[300];
    snprintf(model_dir, sizeof model_dir, "%s/model", root);
    check_true("save model", sensing_model_save(m, model_dir, &err) == 0);
    sensing_model *l = sensing_model_load(model_dir, &err);
    if (!check_true("load model", l != NULL))
        printf("     %s\n", err.message);
    check_true("loaded algorithm = trained", l && sensing_model_algorithm(l) == sensing_model_algorithm(m));

    char sig[600], out[600];
    snprintf(sig, sizeof sig, "%s/signals.csv", dirs[1]);
    snprintf(out, sizeof out, "%s/sensing.csv", root);
    sensing_table s;
    sensing_table_read(sig, &s, &err);
    double *p1 = NULL, *p2 = NULL, share = NAN;
    size_t n1 = 0, n2 = 0;
    sensing_model_predict(m, &s, sig, &p1, &n1, &err);
    if (l)
        sensing_model_predict(l, &s, sig, &p2, &n2, &err);
    check_true("save -> load -> predict identical",
               p1 && p2 && n1 == n2 && n1 == FRAMES && !memcmp(p1, p2, n1 * SENSING_PREDICTION_COLUMNS * sizeof *p1));
    check_true("sensing_predict_file writes sensing.csv",
               sensing_predict_file(model_dir, sig, out, &share, &err) == 0);
    sensing_table written;
    int read_ok = sensing_table_read(out, &written, &err) == 0;
    check_true("sensing.csv has frame,time_s,tip_x_mm,tip_y_mm,tip_angle_deg,tip_sigma_mm,"
               "out_of_range",
               read_ok && written.n_cols == SENSING_PREDICTION_COLUMNS && written.n_rows == FRAMES &&
                   !strcmp(written.names[4], "tip_angle_deg") &&
                   !strcmp(written.names[5], "tip_sigma_mm") &&
                   !strcmp(written.names[6], "out_of_range"));
    check_below("a training recording lies inside the training range (share flagged)", share,
                0.02);
    double worst = 0.0;
    for (size_t i = 0; read_ok && p1 && i < written.n_rows * SENSING_PREDICTION_COLUMNS; i++)
        worst = fmax(worst, fabs(written.values[i] - p1[i]) / (1.0 + fabs(p1[i])));
    check_below("sensing.csv numbers = predictions (10 digits)", worst, 1e-9);

    /* The streaming predictor, sample by sample, gives the batch's rows. */
    sensing_stream *st = sensing_stream_create(m, (const char *const *)s.names, s.n_cols, &err);
    check_true("stream created", st != NULL);
    double stream_worst = 0.0;
    for (size_t i = 0; st && p1 && i < s.n_rows; i++) {
        double row[SENSING_PREDICTION_COLUMNS];
        if (sensing_stream_push(st, s.values + i * s.n_cols, row, &err)) {
            stream_worst = INFINITY;
            break;
        }
        for (int c = 1; c < SENSING_PREDICTION_COLUMNS; c++) {
            double b = p1[i * SENSING_PREDICTION_COLUMNS + c];
            if (c == 5) { /* sigma: the stream has the held-out floor only, <= the batch's */
                stream_worst = fmax(stream_worst, row[c] > b * (1 + 1e-12) ? INFINITY : 0.0);
                continue;
            }
            stream_worst = fmax(stream_worst, isnan(b) != isnan(row[c]) ? INFINITY
                                              : isnan(b) ? 0.0
                                                         : fabs(row[c] - b) / (1.0 + fabs(b)));
        }
    }
    check_below("stream = batch predictions (every frame; tip to float rounding)", stream_worst,
                1e-6);
    double dup[8];
    memcpy(dup, s.values + 5 * s.n_cols, s.n_cols * sizeof *dup);
    check_true("stream refuses a time that does not increase",
               st && sensing_stream_push(st, dup, dup, &err) != 0);
    sensing_stream_destroy(st);
    const char *no_tap[] = {"frame", "time_s", "current_A", "total"};
    core_error_clear(&err);
    st = sensing_stream_create(m, no_tap, 4, &err);
    check_true("stream without tap1: refused (status 2), naming it",
               !st && err.status == CORE_EXIT_USAGE && strstr(err.message, "tap1"));
    sensing_stream_destroy(st);

    /* A NaN sample gives a NaN prediction, flagged; a voltage three times
     * anything seen in training is flagged; an ordinary frame is not, and
     * carries a finite uncertainty. */
    long c_cur = sensing_table_column(&s, "current_A"), c_tap = sensing_table_column(&s, "tap1");
    s.values[300 * s.n_cols + (size_t)c_cur] = NAN;
    s.values[400 * s.n_cols + (size_t)c_tap] *= 3.0;
    double *p4 = NULL;
    size_t n4 = 0;
    sensing_model_predict(m, &s, sig, &p4, &n4, &err);
    const int C = SENSING_PREDICTION_COLUMNS;
    check_true("NaN sample: NaN prediction with the flag set",
               p4 && isnan(p4[300 * C + 2]) && p4[300 * C + 6] == 1.0);
    check_true("out-of-range voltage flagged", p4 && p4[400 * C + 6] == 1.0);
    check_true("ordinary frame: not flagged, finite positive tip_sigma_mm",
               p4 && p4[200 * C + 6] == 0.0 && p4[200 * C + 5] > 0.0 && isfinite(p4[200 * C + 5]));
    free(p4);

    /* A recording without the 'tap1' voltage: refused, naming the column. */
    for (size_t c = 0; c < s.n_cols; c++)
        if (!strcmp(s.names[c], "tap1"))
            s.names[c][0] = 'X';
    double *p3 = NULL;
    size_t n3;
    core_error_clear(&err);
    int rc = sensing_model_predict(m, &s, sig, &p3, &n3, &err);
    check_true("missing feature column refused (status 2)",
               rc != 0 && p3 == NULL && err.status == CORE_EXIT_USAGE);
    check_true("the error names the missing column", strstr(err.message, "tap1") != NULL);
    printf("     message: %s\n", err.message);

    free(p1), free(p2);
    sensing_table_free(&s);
    if (read_ok)
        sensing_table_free(&written);
    free(rows);
    sensing_model_destroy(l);
    sensing_model_destroy(m);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
    if (system(cmd) != 0)
        printf("     could not remove %s\n", root);
    return check_exit_status();
}
