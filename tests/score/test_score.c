/* Scores recomputed by hand on a tiny table (3-4-5 and 6-8-10 triangles),
 * NaN handling, frames_scored, and the errors.csv / scores.json files. */
#include "check.h"
#include "score.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* 4 frames x 2 markers (marker 1 is the tip).
 * frame 0: m0 off by (3,4) -> 5, m1 exact              -> cfg sqrt(25/2), EEE 0
 * frame 1: m0 exact, m1 off by (6,8) -> 10             -> cfg sqrt(100/2), EEE 10
 * frame 2: m0 not tracked, m1 off by (0,1) -> 1        -> cfg 1 (one marker), EEE 1
 * frame 3: no model                                    -> not scored */
static const double time_s[4] = {-0.1, 0.0, 0.1, 0.2};
static const double tx[8] = {0, 10, 1, 10, NAN, 0, 5, 5};
static const double ty[8] = {0, 0, 1, 2, NAN, 0, 5, 5};
static const double mx[8] = {3, 10, 1, 16, 7, 0, NAN, NAN};
static const double my[8] = {4, 0, 1, 10, 7, 1, NAN, NAN};

typedef struct csv_rows {
    size_t n;
    char header[4][32];
    double row2[4];
} csv_rows;

static int on_row(void *user, size_t line, size_t n, const char *const *f, core_error *err)
{
    csv_rows *r = user;
    (void)err;
    (void)line;
    for (size_t i = 0; i < n && i < 4; i++) {
        if (r->n == 0)
            snprintf(r->header[i], sizeof r->header[i], "%s", f[i]);
        if (r->n == 3)
            r->row2[i] = strcmp(f[i], "NaN") == 0 ? NAN : atof(f[i]);
    }
    r->n++;
    return 0;
}

static void check_beam(const char *dir)
{
    core_error err;
    core_error_clear(&err);
    score_result *r = score_result_create_beam(4, 2, time_s, tx, ty, mx, my, &err);
    if (!check_true("beam result created", r != NULL))
        return;
    double c0 = sqrt(12.5), c1 = sqrt(50.0), c2 = 1.0;
    check_near("config rmse frame 0", r->config_rmse_mm[0], c0, 1e-12);
    check_near("config rmse frame 1", r->config_rmse_mm[1], c1, 1e-12);
    check_near("config rmse frame 2 (one marker)", r->config_rmse_mm[2], c2, 1e-12);
    check_true("config rmse frame 3 is NaN", isnan(r->config_rmse_mm[3]));
    check_near("EEE frame 0", r->end_effector_error_mm[0], 0.0, 1e-12);
    check_near("EEE frame 1", r->end_effector_error_mm[1], 10.0, 1e-12);
    check_near("EEE frame 2", r->end_effector_error_mm[2], 1.0, 1e-12);
    check_true("EEE frame 3 is NaN", isnan(r->end_effector_error_mm[3]));
    check_near("frames_scored", (double)r->frames_scored, 3, 0);
    check_near("end_effector_frames", (double)r->end_effector_frames, 3, 0);
    check_near("mean config rmse", r->config_rmse_mm_mean, (c0 + c1 + c2) / 3.0, 1e-12);
    check_near("end-effector rmse", r->end_effector_rmse_mm, sqrt(101.0 / 3.0), 1e-12);
    check_near("marker 0 rmse", r->marker_rmse_mm[0], sqrt(25.0 / 2.0), 1e-12);
    check_near("marker 1 rmse", r->marker_rmse_mm[1], sqrt(101.0 / 3.0), 1e-12);

    score_static st = {1, 107.0, 1e-3, 6.95e-4, 6.0e-4, 6.95e-4 / 107 * 100, 2.15, 2.0,
                       2.15 / 107 * 100, 10, 9};
    score_result_set_static(r, &st);
    char path[512];
    snprintf(path, sizeof path, "%s/errors.csv", dir);
    check_true("errors.csv written", score_write_errors_csv(r, path, &err) == 0);
    csv_rows rows = {0};
    check_true("errors.csv read", core_csv_read(path, on_row, &rows, &err) == 0);
    check_near("errors.csv rows", (double)rows.n, 5, 0);
    check_true("errors.csv header",
               !strcmp(rows.header[0], "frame") && !strcmp(rows.header[1], "time_s") &&
                   !strcmp(rows.header[2], "config_rmse_mm") &&
                   !strcmp(rows.header[3], "end_effector_error_mm"));
    check_near("errors.csv frame 2 cfg", rows.row2[2], c2, 1e-9);
    check_near("errors.csv frame 2 time", rows.row2[1], 0.1, 1e-12);

    snprintf(path, sizeof path, "%s/scores.json", dir);
    check_true("scores.json written", score_write_json(r, path, &err) == 0);
    cJSON *root = core_json_read(path, &err);
    if (check_true("scores.json parsed", root != NULL)) {
        cJSON *list = cJSON_GetObjectItem(root, "marker_rmse_mm");
        check_near("json marker list size", cJSON_GetArraySize(list), 2, 0);
        check_near("json marker 0", cJSON_GetArrayItem(list, 0)->valuedouble, sqrt(12.5), 1e-9);
        check_near("json frames_scored", cJSON_GetObjectItem(root, "frames_scored")->valuedouble,
                   3, 0);
        check_near("json end_effector_rmse_mm",
                   cJSON_GetObjectItem(root, "end_effector_rmse_mm")->valuedouble,
                   sqrt(101.0 / 3.0), 1e-9);
        cJSON *s = cJSON_GetObjectItem(root, "static");
        check_near("json static deformed rms",
                   cJSON_GetObjectItem(s, "deformed_rms_mm")->valuedouble, 2.15, 1e-12);
        check_near("json static deformed markers",
                   cJSON_GetObjectItem(s, "deformed_markers")->valuedouble, 9, 0);
        cJSON_Delete(root);
    }
    score_result_destroy(r);
}

/* Nothing tracked: every summary NaN (null in JSON), never a made-up zero. */
static void check_nothing_scored(const char *dir)
{
    core_error err;
    core_error_clear(&err);
    double nan4[4] = {NAN, NAN, NAN, NAN};
    score_result *r = score_result_create_beam(2, 2, time_s, nan4, nan4, mx, my, &err);
    if (!check_true("empty result created", r != NULL))
        return;
    check_near("nothing scored", (double)r->frames_scored, 0, 0);
    check_true("mean config NaN", isnan(r->config_rmse_mm_mean));
    check_true("EE rmse NaN", isnan(r->end_effector_rmse_mm));
    char path[512];
    snprintf(path, sizeof path, "%s/empty.json", dir);
    check_true("empty scores.json written", score_write_json(r, path, &err) == 0);
    cJSON *root = core_json_read(path, &err);
    if (check_true("empty scores.json parsed", root != NULL)) {
        check_true("null config mean", cJSON_IsNull(cJSON_GetObjectItem(root, "config_rmse_mm_mean")));
        check_true("null marker rmse",
                   cJSON_IsNull(cJSON_GetArrayItem(cJSON_GetObjectItem(root, "marker_rmse_mm"), 1)));
        check_true("static null", cJSON_IsNull(cJSON_GetObjectItem(root, "static")));
        cJSON_Delete(root);
    }
    score_result_destroy(r);
    check_true("zero markers rejected",
               score_result_create_beam(2, 0, time_s, tx, ty, mx, my, &err) == NULL &&
                   err.status == CORE_EXIT_FAILURE);
}

/* Tip (marker 1) path: rest at (10,0) in frame 1 (frame 0 has no tip),
 * then 3-4-5 away, then 6-8-10 away, then back to 1 away. */
static void check_max_deformation(void)
{
    double x[10] = {0, NAN, 0, 10, 0, 13, 0, 16, 0, 10};
    double y[10] = {0, NAN, 0, 0, 0, 4, 0, 8, 0, 1};
    check_near("max deformation frame", (double)score_max_deformation_frame(5, 2, x, y), 3, 0);
    check_true("max deformation: one tip only -> none",
               score_max_deformation_frame(2, 2, x, y) == (size_t)-1);
}

static void check_strain(const char *dir)
{
    core_error err;
    core_error_clear(&err);
    double meas[4] = {0.01, 0.02, NAN, 0.04};
    double model[4] = {0.01, 0.017, 0.03, 0.036};
    score_result *r = score_result_create_strain(4, time_s, meas, model, 272.0, &err);
    if (!check_true("strain result created", r != NULL))
        return;
    double rmse = 0.005 / sqrt(3.0); /* sqrt((0 + 3e-3^2 + 4e-3^2) / 3) */
    check_near("strain error frame 1", r->strain_error[1], 0.003, 1e-15);
    check_true("strain error frame 2 NaN", isnan(r->strain_error[2]));
    check_near("strain frames_scored", (double)r->frames_scored, 3, 0);
    check_near("strain rmse (3.47)", r->strain_rmse, rmse, 1e-15);
    check_near("strain rmse in mm", r->strain_rmse_mm, rmse * 272.0, 1e-12);
    char path[512];
    snprintf(path, sizeof path, "%s/strain_errors.csv", dir);
    check_true("strain errors.csv written", score_write_errors_csv(r, path, &err) == 0);
    csv_rows rows = {0};
    check_true("strain errors.csv read", core_csv_read(path, on_row, &rows, &err) == 0);
    check_true("strain header", !strcmp(rows.header[2], "strain_error"));
    check_true("strain frame 2 NaN in csv", isnan(rows.row2[2]));
    score_result_destroy(r);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "/tmp/smalab-score-test";
    core_error err;
    core_error_clear(&err);
    if (core_mkdir_p(dir, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    check_beam(dir);
    check_nothing_scored(dir);
    check_strain(dir);
    check_max_deformation();
    return check_exit_status();
}
