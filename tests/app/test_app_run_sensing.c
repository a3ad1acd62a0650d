/* `smalab run` with a trained self-sensing model named in the manifest:
 * sensing.csv with its columns, plots/sensing.png, the stage in report.md,
 * and the prediction from the voltages alone close to the rendered truth
 * of the tip (truth.json) on a recording the model was trained on.
 * usage: test_app_run_sensing PATH/TO/smalab */
#include "check.h"
#include "core.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *smalab;
static char base[] = "/tmp/smalab-app-sensing-XXXXXX";

static int run(const char *fmt, const char *a, const char *b)
{
    char args[2048], cmd[4096];
    snprintf(args, sizeof args, fmt, a, b);
    snprintf(cmd, sizeof cmd, "%s %s >/dev/null 2>>%s/stderr.txt", smalab, args, base);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* Tip prediction vs truth.json over the frames both have, RMS (mm). */
typedef struct tip_rms {
    const cJSON *frames;
    double sum2;
    size_t n;
    char header[256];
} tip_rms;

static int on_row(void *user, size_t line, size_t n, const char *const *f, core_error *err)
{
    (void)err;
    tip_rms *t = user;
    if (line == 1) {
        for (size_t i = 0; i < n; i++)
            snprintf(t->header + strlen(t->header), sizeof t->header - strlen(t->header), "%s%s",
                     i ? "," : "", f[i]);
        return 0;
    }
    double x, y;
    const cJSON *fr = cJSON_GetArrayItem(t->frames, atoi(f[0]));
    const cJSON *xs = cJSON_GetObjectItemCaseSensitive(fr, "x_mm");
    const cJSON *ys = cJSON_GetObjectItemCaseSensitive(fr, "y_mm");
    if (n < 4 || core_parse_double(f[2], &x) || core_parse_double(f[3], &y) || !xs)
        return 0;
    int tip = cJSON_GetArraySize(xs) - 1;
    double dx = x - cJSON_GetArrayItem(xs, tip)->valuedouble;
    double dy = y - cJSON_GetArrayItem(ys, tip)->valuedouble;
    t->sum2 += dx * dx + dy * dy;
    t->n++;
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(base))
        return 1;
    smalab = argv[1];
    char step[600], sine[600], both[1300], path[800];
    snprintf(step, sizeof step, "%s/unimorph-step", base);
    snprintf(sine, sizeof sine, "%s/unimorph-sine", base);
    snprintf(both, sizeof both, "%s %s", step, sine);
    const char *opts = "--duration 4 --size 320x256 --fps 50";
    check_true("sample step", run("sample unimorph-step -o %s %s", step, opts) == 0);
    check_true("sample sine", run("sample unimorph-sine -o %s %s", sine, opts) == 0);
    check_true("run both", run("run -j 2 %s%s", both, "") == 0);
    check_true("sensing train", run("sensing train %s -o %s/model", both, base) == 0);

    snprintf(path, sizeof path, "%s/recording.yaml", step);
    FILE *fp = fopen(path, "a");
    if (fp) {
        fprintf(fp, "sensing_model: ../model\n"); /* relative to the manifest */
        fclose(fp);
    }
    check_true("run with sensing_model", run("run %s%s", step, "") == 0);

    tip_rms t = {NULL, 0, 0, ""};
    snprintf(path, sizeof path, "%s/truth.json", step);
    core_error err;
    core_error_clear(&err);
    cJSON *truth = core_json_read(path, &err);
    t.frames = cJSON_GetObjectItemCaseSensitive(truth, "frames");
    snprintf(path, sizeof path, "%s/out/sensing.csv", step);
    check_true("sensing.csv reads", truth && core_csv_read(path, on_row, &t, &err) == 0);
    check_true("sensing.csv columns",
               !strcmp(t.header, "frame,time_s,tip_x_mm,tip_y_mm,tip_angle_deg,tip_sigma_mm,"
                       "out_of_range"));
    check_true("a prediction for most frames", t.n >= 150);
    /* Trained on this recording: the voltages must give the tip to a few mm
     * (the tip sweeps ~60 mm). */
    check_below("predicted tip vs truth, RMS (mm)", t.n ? sqrt(t.sum2 / (double)t.n) : NAN, 2.0);
    cJSON_Delete(truth);
    snprintf(path, sizeof path, "%s/out/plots/sensing.png", step);
    FILE *png = fopen(path, "rb");
    check_true("plots/sensing.png written", png != NULL);
    if (png)
        fclose(png);
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "grep -q '^| sensing | done |' %s/out/report.md", step);
    check_true("report.md: sensing done", system(cmd) == 0);
    /* A hybrid model trained on a unimorph, named by a linear recording:
     * refused before tracking (exit 2, no markers.csv), naming both types. */
    char lin[600];
    snprintf(lin, sizeof lin, "%s/linear-step", base);
    check_true("sample linear", run("sample linear-step -o %s %s", lin, opts) == 0);
    snprintf(path, sizeof path, "%s/recording.yaml", lin);
    if ((fp = fopen(path, "a"))) {
        fprintf(fp, "sensing_model: %s/model\n", base);
        fclose(fp);
    }
    snprintf(path, sizeof path, "%s/stderr.txt", base);
    remove(path);
    check_true("run: another actuator type -> exit 2", run("run %s%s", lin, "") == 2);
    snprintf(cmd, sizeof cmd, "grep -q 'needs a unimorph actuator, the recording.s is linear' %s",
             path);
    check_true("run: the message names both actuator types", system(cmd) == 0);
    snprintf(path, sizeof path, "%s/out/markers.csv", lin);
    check_true("run: nothing tracked", access(path, F_OK) != 0);
    int status = check_exit_status();
    snprintf(cmd, sizeof cmd, "%s -rf %s", status ? "echo kept" : "rm", base);
    if (system(cmd) != 0)
        return 1;
    return status;
}
