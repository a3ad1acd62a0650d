/* `smalab simulate` of a beam writes model.csv on a second thread while the
 * model runs (app/simulate_stream.c). Its reference is the sequential
 * writer: the same simulation run in-process and written afterwards by
 * model_unimorph_write_csv must give the same bytes (801 samples: three
 * hand-overs of 256 and a partial one). A stream whose model fails, or ends
 * short of its samples, leaves no model.csv and no temporary behind.
 * usage: test_app_simulate_stream PATH/TO/smalab */
#include "app.h"
#include "check.h"
#include "model.h"

static const char *const ACTUATOR =
    "type: unimorph\n"
    "sma: {diameter_mm: 0.1, prestrain: 0.0425, wires: 2}\n"
    "beam: {length_mm: 100, width_mm: 12.7, thickness_mm: 0.102, modulus_GPa: 200, "
    "density_kg_m3: 7850}\n"
    "offset_mm: 0.675\n"
    "markers_mm: [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]\n";
static const char *const WAVEFORM = "step:floor=0.038,peak=0.198,start=1,width=4";

/* The sequential reference: simulate in-process, then write model.csv. */
static int write_reference(const char *dir, size_t n)
{
    char yaml[512], path[512];
    snprintf(yaml, sizeof yaml, "%s/uni.yaml", dir);
    snprintf(path, sizeof path, "%s/reference.csv", dir);
    core_error err;
    core_error_clear(&err);
    core_actuator a;
    model_drive drive;
    if (core_actuator_load(&a, yaml, &err) || model_drive_parse(&drive, WAVEFORM, &err))
        return -1;
    double *times = malloc(n * sizeof *times);
    for (size_t k = 0; k < n; k++)
        times[k] = (double)k / 100.0; /* as cmd_simulate_beam.c samples */
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    model_unimorph_result *res = NULL;
    int rc = model_unimorph_simulate(&a, &drive, times, n, &o, &res, &err) ||
             model_unimorph_write_csv(res, path, &err);
    if (rc)
        printf("     reference: %s\n", err.message);
    model_unimorph_result_destroy(res);
    free(times);
    core_actuator_free(&a);
    return rc ? -1 : 0;
}

/* A stream of 600 samples given only `given` of them, then finished. */
static int short_stream(const char *dir, size_t given, int model_ok, core_error *err)
{
    enum { N = 600, NM = 3 };
    static double times[N], x[NM] = {1, 2, 3}, y[NM] = {4, 5, 6};
    char path[512];
    snprintf(path, sizeof path, "%s/short/model.csv", dir);
    for (size_t k = 0; k < N; k++)
        times[k] = (double)k;
    app_model_csv_stream *s = app_model_csv_stream_start(path, times, N, NM, err);
    if (!s)
        return -2;
    for (size_t k = 0; k < given; k++)
        app_model_csv_stream_sample(s, k, x, y, NM);
    return app_model_csv_stream_finish(s, model_ok, err);
}

static long count_lines(const char *dir, const char *name)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "r");
    long n = 0;
    for (int c; fp && (c = fgetc(fp)) != EOF;)
        n += c == '\n';
    if (fp)
        fclose(fp);
    return n;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s PATH/TO/smalab\n", argv[0]);
        return 2;
    }
    char dir[] = "/tmp/smalab-simulate-stream-XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    check_write_file(dir, "uni.yaml", ACTUATOR);
    char args[512], out[600], ref[600], cmd[700];
    snprintf(args, sizeof args, "simulate uni.yaml --waveform %s --duration 8 -o out", WAVEFORM);
    check_true("smalab simulate exits 0", check_run_in(dir, argv[1], args) == 0);
    check_true("in-process simulation and model_unimorph_write_csv", write_reference(dir, 801) == 0);
    snprintf(out, sizeof out, "%s/out/model.csv", dir);
    snprintf(ref, sizeof ref, "%s/reference.csv", dir);
    check_true("model.csv written while the model runs = written after it, byte for byte",
               check_same_bytes(out, ref));
    snprintf(out, sizeof out, "%s/out", dir);
    check_true("... and no temporary left", check_count_temporaries(out) == 0);

    snprintf(out, sizeof out, "%s/short", dir);
    core_error err;
    core_error_clear(&err);
    core_mkdir_p(out, &err);
    check_true("a failed model: finish returns 0 (the model reports)",
               short_stream(dir, 300, 0, &err) == 0);
    check_true("... no model.csv", !check_file_has(out, "model.csv", ""));
    check_true("... no temporary", check_count_temporaries(out) == 0);
    check_true("a model short of its samples: finish fails", short_stream(dir, 599, 1, &err) == -1);
    check_true("... saying how many samples came", strstr(err.message, "599 of 600") != NULL);
    check_true("... no model.csv, no temporary",
               !check_file_has(out, "model.csv", "") && check_count_temporaries(out) == 0);
    check_true("all 600 samples: finish commits", short_stream(dir, 600, 1, &err) == 0);
    check_true("... its rows in order",
               check_file_has(out, "model.csv", "frame,time_s,marker,x_mm,y_mm\n0,0,0,1,4\n"
                                                "0,0,1,2,5\n0,0,2,3,6\n1,1,0,1,4\n"));
    check_near("... 600 x 3 rows after the header", (double)count_lines(out, "model.csv"),
               1801, 0);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("     could not remove %s\n", dir);
    return check_exit_status();
}
