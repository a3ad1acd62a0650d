/* Tests of samples/ (smalab sample): determinism, the written formats read
 * back through the readers of the other stages (capture's sidecar and
 * video reader, core's manifest loader, sync's power-log reader), and the
 * truth checked against independent references (the arc geometry, the
 * exposure window, the resistivity law; those parts in test_samples_truth.c).
 *
 * usage: test_samples determinism SMALAB | formats | truth | linear | multirate | as_built */
#include "capture.h"
#include "check.h"
#include "samples.h"
#include "samples_test.h"
#include "sync.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

char root[4096];

int generate_at(const char *name, const char *sub, uint64_t seed, samples_log_format log,
                int standin, double post_fps, char *dir, size_t dir_size)
{
    samples_options o;
    samples_options_default(&o, name);
    o.post_fps = post_fps;
    if (post_fps > 0)
        o.shutter_s = 1.0 / 800;
    o.seed = seed;
    o.log = log;
    o.width = 320;
    o.height = 256;
    o.duration_s = 2.0;
    o.standin_motion = standin;
    snprintf(dir, dir_size, "%s/%s", root, sub);
    core_error err;
    core_error_clear(&err);
    int rc = samples_generate(&o, dir, &err);
    if (rc)
        printf("generate %s: %s\n", name, err.message);
    return rc;
}

int generate(const char *name, const char *sub, uint64_t seed, samples_log_format log,
             int standin, char *dir, size_t dir_size)
{
    return generate_at(name, sub, seed, log, standin, 0, dir, dir_size);
}

static long read_file(const char *path, unsigned char **out)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return -1;
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    *out = malloc((size_t)n + 1);
    if (fread(*out, 1, (size_t)n, fp) != (size_t)n)
        n = -1;
    fclose(fp);
    return n;
}

cJSON *truth_of(const char *dir)
{
    char path[8400];
    snprintf(path, sizeof path, "%s/truth.json", dir);
    core_error err;
    core_error_clear(&err);
    return core_json_read(path, &err);
}

double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

double at(const cJSON *frame, const char *key, int j)
{
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(frame, key), j);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* --- determinism ------------------------------------------------------------ */

/* Runs `smalab sample` (a fresh process, as users run it). */
static int run_cli(const char *smalab, const char *sub, const char *seed, const char *duration,
                   char *dir, size_t size)
{
    snprintf(dir, size, "%s/%s", root, sub);
    char cmd[8400];
    snprintf(cmd, sizeof cmd,
             "'%s' sample unimorph-step -o '%s' --seed %s --size 320x256 --duration %s 2>/dev/null",
             smalab, dir, seed, duration);
    return system(cmd);
}

static void test_determinism(const char *smalab)
{
    char a[4200], b[4200], c[4200];
    check_true("smalab sample A", run_cli(smalab, "a", "7", "1.5", a, sizeof a) == 0);
    check_true("smalab sample B (same seed)", run_cli(smalab, "b", "7", "1.5", b, sizeof b) == 0);
    check_true("smalab sample C (other seed)", run_cli(smalab, "c", "8", "1.5", c, sizeof c) == 0);
    DIR *d = opendir(a);
    int files = 0, identical = 1;
    struct dirent *e;
    while (d && (e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char pa[8400], pb[8400];
        snprintf(pa, sizeof pa, "%s/%s", a, e->d_name);
        snprintf(pb, sizeof pb, "%s/%s", b, e->d_name);
        unsigned char *x = NULL, *y = NULL;
        long nx = read_file(pa, &x), ny = read_file(pb, &y);
        int same = nx >= 0 && nx == ny && memcmp(x, y, (size_t)nx) == 0;
        printf("  %s: %ld bytes %s\n", e->d_name, nx, same ? "identical" : "DIFFERENT");
        identical &= same;
        files++;
        free(x);
        free(y);
    }
    if (d)
        closedir(d);
    check_near("files written (mov, txt, dlog, 2 yaml, truth), no temporaries", files, 6, 0);
    check_true("same seed: byte-identical files", identical);
    unsigned char *x = NULL, *y = NULL;
    char pa[8400], pc[8400];
    snprintf(pa, sizeof pa, "%s/truth.json", a);
    snprintf(pc, sizeof pc, "%s/truth.json", c);
    long nx = read_file(pa, &x), nc = read_file(pc, &y);
    check_true("other seed: different truth", nx != nc || memcmp(x, y, (size_t)nx) != 0);
    free(x);
    free(y);
    /* Bad usage: exit status 2 and nothing written. */
    char cmd[8400];
    snprintf(cmd, sizeof cmd, "'%s' sample no-such-sample -o '%s/bad' 2>/dev/null", smalab, root);
    int st = system(cmd);
    check_true("unknown sample: exit status 2", WIFEXITED(st) && WEXITSTATUS(st) == 2);
    struct stat sb;
    snprintf(pa, sizeof pa, "%s/bad", root);
    check_true("unknown sample: no folder written", stat(pa, &sb) != 0);
}

/* --- formats -------------------------------------------------------------- */

/* The video, sidecar and manifests of a generated recording, through the
 * readers of capture/ and core/. */
void check_recording(const char *dir, long want_frames)
{
    core_recording rec;
    core_error err;
    core_error_clear(&err);
    int rc = core_recording_load(&rec, dir, &err);
    check_true("recording.yaml + actuator.yaml load", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    check_true("manifest: tag family", strcmp(rec.tag_family, "tag36h11") == 0);
    capture_clock clk;
    check_true("sidecar found next to the video",
               capture_clock_for_video(rec.video_path, 0, &clk, &err) == 0);
    check_near("sidecar: Frame Rate", capture_clock_fps(&clk, 0), 100, 0);
    check_near("sidecar: Shutter 1/500", clk.shutter_s, 0.002, 1e-12);
    check_near("sidecar: Frame count", (double)clk.frame_count, (double)want_frames, 0);
    check_near("sidecar: Horizontal", clk.width, 320, 0);
    check_near("sidecar: Vertical", clk.height, 256, 0);
    capture_reader *r = capture_open(rec.video_path, &err);
    check_true("video opens", r != NULL);
    if (r) {
        capture_frame f;
        while (capture_read(r, &f, &err) == 1)
            ;
        check_near("decoded frames = Frame count", (double)capture_frames_read(r),
                   (double)want_frames, 0);
        check_true("H.264", strcmp(capture_codec_fourcc(r), "avc1") == 0 ||
                                strcmp(capture_codec_fourcc(r), "h264") == 0);
        char warning[8192];
        check_true("no frame-count warning",
                   capture_clock_check_count(&clk, capture_frames_read(r), rec.video_path, warning,
                                             sizeof warning) == 0);
        capture_close(r);
    }
    core_recording_free(&rec);
}

typedef struct log_check {
    size_t n;
    double first_current, max_current, t_peak;
} log_check;

static int on_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    (void)err;
    log_check *lc = user;
    for (size_t i = 0; i < c->n; i++) {
        double I = c->values[i];
        if (lc->n == 0)
            lc->first_current = I;
        if (I > lc->max_current)
            lc->max_current = I;
        if (lc->t_peak < 0 && I > 0.118)
            lc->t_peak = c->time_s[i];
        lc->n++;
    }
    return 0;
}

static void check_log(const char *dir, const char *file, samples_log_format fmt,
                      const cJSON *truth)
{
    char path[8400];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    int rc = sync_log_open(&info, path, &err);
    check_true("sync reads the power log", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    static const sync_log_format want[] = {SYNC_LOG_DLOG, SYNC_LOG_N6705_CSV, SYNC_LOG_14585A_CSV};
    check_true("format detected from content", info.format == want[fmt]);
    double interval = num(truth, "log_sample_interval_s");
    check_near("sample interval", info.interval_s, interval, 1e-12);
    double ticks = interval / 20.48e-6;
    check_near("interval is a multiple of 20.48 us", ticks, round(ticks), 1e-6);
    check_near("columns: total V, current, two taps", (double)info.n_columns, 4, 0);
    if (fmt == SAMPLES_LOG_DLOG)
        check_near("dlog: header count = frames in the file", (double)info.header_count,
                   (double)info.n_samples, 0);
    core_channel_ref ref = {1, ""};
    if (fmt == SAMPLES_LOG_14585A_CSV)
        snprintf(ref.name, sizeof ref.name, "File1 Instrument A Channel 1 Current Avg"), ref.output = 0;
    int col = sync_log_find(&info, &ref, SYNC_QUANTITY_CURRENT, &err);
    check_true("current column found", col >= 0);
    if (col < 0)
        return;
    log_check lc = {0, 0, 0, -1};
    check_true("log streams", sync_log_stream(&info, &col, 1, -INFINITY, on_chunk, &lc, &err) == 0);
    check_near("current starts at the 38 mA floor", lc.first_current, 0.038, 0.001);
    check_near("current peaks at 198 mA", lc.max_current, 0.198, 0.001);
    double lead = num(truth, "waveform_start_log_s");
    check_true("log starts 1-3 s before the waveform", lead >= 1 && lead <= 3);
    check_near("step found at the true log time of the waveform start", lc.t_peak, lead,
               interval * 1.01);
}

static void test_formats(void)
{
    static const char *const files[] = {"default.dlog", "datalog.csv", "waveform.csv"};
    for (int f = 0; f < 3; f++) {
        char dir[4200], sub[32];
        snprintf(sub, sizeof sub, "fmt%d", f);
        printf("-- log format %s\n", samples_log_format_name((samples_log_format)f));
        if (generate("unimorph-step", sub, 3, (samples_log_format)f, f != 0, dir, sizeof dir)) {
            check_true("generate", 0);
            continue;
        }
        cJSON *truth = truth_of(dir);
        check_true("truth.json parses", truth != NULL);
        check_recording(dir, 200);
        check_log(dir, files[f], (samples_log_format)f, truth);
        cJSON_Delete(truth);
    }

    /* The raw layouts, byte by byte, on a known 2-sample log. */
    samples_log_column cols[3] = {{1, 0}, {1, 1}, {2, 0}};
    double v[6] = {1.5, 0.038, 0.25, 2.0, 0.198, -0.125};
    core_error err;
    core_error_clear(&err);
    char path[8400];
    snprintf(path, sizeof path, "%s/raw.dlog", root);
    samples_log_write(path, SAMPLES_LOG_DLOG, 49 * 20.48e-6, 2, 3, cols, v, &err);
    unsigned char *b = NULL;
    long n = read_file(path, &b);
    const char *end = n > 0 ? strstr((const char *)b, "</dlog>\n") : NULL;
    check_true("dlog: header ends with </dlog> line", end != NULL);
    if (end) {
        const unsigned char *p = (const unsigned char *)end + 8;
        long long count = 0;
        for (int i = 0; i < 8; i++)
            count = count << 8 | p[i];
        check_near("dlog: big-endian int64 sample count", (double)count, 2, 0);
        check_near("dlog: file size = header + 8 + 2 x 3 floats", (double)n,
                   (double)((p + 8 - b) + 24), 0);
        /* 2.0f is 0x40000000 and -0.125f is 0xBE000000, big-endian */
        check_true("dlog: big-endian float32, voltage before current, id order",
                   p[8 + 12] == 0x40 && p[8 + 13] == 0 && p[8 + 20] == 0xBE && p[8 + 23] == 0);
        check_true("dlog: <1ua> tag and sense flags",
                   strstr((const char *)b, "<1ua>") && strstr((const char *)b, "<sense_curr>1") &&
                       strstr((const char *)b, "<tint>0.00100352</tint>"));
    }
    free(b);
    snprintf(path, sizeof path, "%s/raw.csv", root);
    samples_log_write(path, SAMPLES_LOG_N6705_CSV, 49 * 20.48e-6, 2, 3, cols, v, &err);
    n = read_file(path, &b);
    b[n] = 0;
    check_true("n6705 csv: exact layout",
               strcmp((char *)b, "N6705B exported datalog\n\n\"Sample interval: 0.00100352\"\n"
                                 "\"Trigger sample: 0\"\n\"Date: Tue Sep  1 16:19:49 2020\"\n\n"
                                 "Sample,\"Volt avg 1\",\"Curr avg 1\",\"Volt avg 2\"\n"
                                 "0,1.5,0.038,0.25\n1,2,0.198,-0.125\n") == 0);
    free(b);
    snprintf(path, sizeof path, "%s/raw14585.csv", root);
    samples_log_write(path, SAMPLES_LOG_14585A_CSV, 5 * 20.48e-6, 2, 3, cols, v, &err);
    n = read_file(path, &b);
    b[n] = 0;
    check_true("14585a csv: exact layout (CRLF, exponents)",
               strcmp((char *)b, "14585A Exported Waveform\r\nSampling Period:0.0001024\r\n"
                                 "Date:09/01/2020 16:19:49\r\nTime,File1 Instrument A Channel 1 "
                                 "Voltage Avg,File1 Instrument A Channel 1 Current Avg,File1 "
                                 "Instrument A Channel 2 Voltage Avg\r\n"
                                 "0.0000000E+00,1.50000E+00,3.80000E-02,2.50000E-01\r\n"
                                 "1.0240000E-04,2.00000E+00,1.98000E-01,-1.25000E-01\r\n") == 0);
    free(b);
}

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "determinism";
    snprintf(root, sizeof root, "/tmp/smalab_test_samples.%s.%ld", part, (long)getpid());
    mkdir(root, 0777);
    if (!strcmp(part, "determinism"))
        test_determinism(argc > 2 ? argv[2] : "smalab");
    else if (!strcmp(part, "formats"))
        test_formats();
    else if (!strcmp(part, "truth"))
        test_truth();
    else if (!strcmp(part, "linear"))
        test_linear();
    else if (!strcmp(part, "multirate"))
        test_multirate();
    else if (!strcmp(part, "as_built"))
        test_as_built();
    else
        check_true("known test part", 0);
    check_remove_tree(root);
    return check_exit_status();
}
