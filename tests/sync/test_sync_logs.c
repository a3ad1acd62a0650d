/* Power-log readers on the real formats of interfaces.md §1, and bad input. */
#include "check.h"
#include "sync.h"
#include "util.h"

#include <sys/resource.h>

typedef struct collected {
    size_t n;
    double t[64], v[64][4];
    size_t nsel;
    long long first_index;
} collected;

static int collect(void *user, const sync_log_chunk *c, core_error *err)
{
    (void)err;
    collected *col = user;
    if (col->n == 0)
        col->first_index = c->first_index;
    for (size_t i = 0; i < c->n && col->n < 64; i++, col->n++) {
        col->t[col->n] = c->time_s[i];
        for (size_t j = 0; j < col->nsel; j++)
            col->v[col->n][j] = c->values[i * col->nsel + j];
    }
    return 0;
}

static int find(const sync_log_info *info, int output, const char *name, sync_quantity q)
{
    core_channel_ref ref = {.output = output};
    snprintf(ref.name, sizeof ref.name, "%s", name ? name : "");
    core_error err;
    core_error_clear(&err);
    int j = sync_log_find(info, &ref, q, &err);
    if (j < 0)
        printf("     %s\n", err.message);
    return j;
}

static void test_n6705_csv(void)
{
    const char *p = test_path("export.csv");
    write_file(p, "N6705C exported datalog\r\n\r\n\"Sample interval: 0.00100352\"\r\n"
                  "\"Trigger sample: 2\"\r\n\"Date: Tue Sep  1 16:19:49 2020\"\r\n\r\n"
                  "Sample,\"Curr avg 3\",\"Curr min 3\",\"Curr max 3\",\"Volt avg 4\"\r\n"
                  "0,0.00160395,0.0015,0.0017,12.6013\r\n"
                  "1,0.038,0.037,0.039,12.6\r\n"
                  "2,1.5E-01,0.1,0.2,12.5\r\n");
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    check_true("n6705 csv opens", sync_log_open(&info, p, &err) == 0);
    check_true("n6705 csv detected", info.format == SYNC_LOG_N6705_CSV);
    check_near("n6705 interval", info.interval_s, 0.00100352, 1e-15);
    check_near("n6705 columns", (double)info.n_columns, 4, 0);
    int cur = find(&info, 3, NULL, SYNC_QUANTITY_CURRENT);
    int volt = find(&info, 4, NULL, SYNC_QUANTITY_VOLTAGE);
    int byname = find(&info, 0, "Curr max 3", SYNC_QUANTITY_CURRENT);
    check_true("n6705 current by output is the avg column", cur == 0);
    check_true("n6705 voltage by output", volt == 3);
    check_true("n6705 column by name", byname == 2);
    check_true("n6705 absent output", find(&info, 1, NULL, SYNC_QUANTITY_CURRENT) < 0);
    int cols[2] = {cur, volt};
    collected c = {.nsel = 2};
    check_true("n6705 streams", sync_log_stream(&info, cols, 2, -INFINITY, collect, &c, &err) == 0);
    check_near("n6705 rows", (double)c.n, 3, 0);
    /* t = (Sample - Trigger sample) * interval */
    check_near("n6705 time of sample 0", c.t[0], -2 * 0.00100352, 1e-15);
    check_near("n6705 time of sample 2", c.t[2], 0, 1e-15);
    check_near("n6705 exponent value", c.v[2][0], 0.15, 1e-15);
    check_near("n6705 voltage", c.v[0][1], 12.6013, 1e-12);
    /* the model token on line 1 varies; LF line ends */
    write_file(p, "N6705B exported datalog\n\n\"Sample interval: 0.0002048\"\n"
                  "\"Trigger sample: 0\"\n\nSample,\"Volt avg 1\",\"Curr avg 1\"\n"
                  "0,5,0.04\n1,5,0.05\n");
    check_true("n6705B LF opens", sync_log_open(&info, p, &err) == 0);
    check_true("n6705B current is column 1",
               find(&info, 1, NULL, SYNC_QUANTITY_CURRENT) == 1);
}

static void test_14585a_csv(void)
{
    const char *p = test_path("w.csv");
    write_file(p, "14585A Exported Waveform\r\nSampling Period:0.0001024\r\n"
                  "Date:9/1/2020 4:19:49 PM\r\n"
                  "Time,File1 Instrument A Channel 1 Current Avg,Active Instrument A Channel 2 "
                  "Voltage Avg\r\n"
                  "0,8.87E-05,1.2\r\n1.024E-04,3.8E-02,1.3\r\n2.048E-04,4.0E-02,1.4\r\n");
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    check_true("14585A opens", sync_log_open(&info, p, &err) == 0);
    check_true("14585A detected", info.format == SYNC_LOG_14585A_CSV);
    check_near("14585A interval", info.interval_s, 0.0001024, 1e-15);
    int cur = find(&info, 1, NULL, SYNC_QUANTITY_CURRENT);
    int volt = find(&info, 2, NULL, SYNC_QUANTITY_VOLTAGE);
    check_true("14585A current channel 1", cur == 0);
    check_true("14585A voltage channel 2", volt == 1);
    int cols[2] = {cur, volt};
    collected c = {.nsel = 2};
    check_true("14585A streams", sync_log_stream(&info, cols, 2, -INFINITY, collect, &c, &err) == 0);
    check_near("14585A time", c.t[1], 1.024e-4, 1e-18);
    check_near("14585A exponent", c.v[0][0], 8.87e-5, 1e-18);
    /* header block absent: the interval comes from the Time column */
    write_file(p, "Time,File1 Instrument A Channel 1 Current Avg\r\n0,0.038\r\n0.0005,0.039\r\n"
                  "0.001,0.04\r\n");
    check_true("14585A without header opens", sync_log_open(&info, p, &err) == 0);
    check_near("14585A interval from Time", info.interval_s, 0.0005, 1e-15);
    check_true("14585A column by a unique part of its name",
               find(&info, 0, "channel 1 current avg", SYNC_QUANTITY_CURRENT) == 0);
    check_true("14585A column by name",
               find(&info, 0, "File1 Instrument A Channel 1 Current Avg",
                    SYNC_QUANTITY_CURRENT) == 0);
}

/* A .dlog as the N6705 writes it: XML-ish header with tags like <1ua>. */
static void write_dlog(const char *p, int minmax, long long n, long long count, int extra_bytes)
{
    FILE *fp = fopen(p, "wb");
    fprintf(fp, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<dlog>\n<frame>\n<1ua>0</1ua>\n"
                "<channels>2</channels>\n<channel id=\"1\">\n<sense_volt>1</sense_volt>\n<sense_curr>1</sense_curr>\n"
                "<sense_minmax>%d</sense_minmax>\n</channel>\n"
                "<channel id=\"2\">\n<sense_volt>0</sense_volt>\n<sense_curr>1</sense_curr>\n"
                "<sense_minmax>0</sense_minmax>\n</channel>\n"
                "<tint>0.0002048</tint>\n</frame>\n</dlog>\n",
            minmax);
    put_be64(fp, count);
    int per = minmax ? 3 : 1;
    for (long long i = 0; i < n; i++) {
        for (int s = 0; s < per; s++)
            put_be32(fp, (float)(5.0 + 0.001 * (double)i + 0.1 * s)); /* volt 1 */
        for (int s = 0; s < per; s++)
            put_be32(fp, (float)(0.038 + 1e-4 * (double)i + 0.01 * s)); /* curr 1 */
        put_be32(fp, (float)(-(double)i));                      /* curr 2 */
    }
    for (int b = 0; b < extra_bytes; b++)
        fputc(0x41, fp);
    fclose(fp);
}

static void test_dlog(void)
{
    const char *p = test_path("a.dlog");
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    write_dlog(p, 0, 10, 10, 0);
    check_true("dlog opens", sync_log_open(&info, p, &err) == 0);
    check_true("dlog detected", info.format == SYNC_LOG_DLOG);
    check_near("dlog columns V1 I1 I2", (double)info.n_columns, 3, 0);
    check_near("dlog samples", (double)info.n_samples, 10, 0);
    check_near("dlog tint", info.interval_s, 0.0002048, 1e-15);
    int c1 = find(&info, 1, NULL, SYNC_QUANTITY_CURRENT), c2 = find(&info, 2, NULL, SYNC_QUANTITY_CURRENT);
    int v1 = find(&info, 1, NULL, SYNC_QUANTITY_VOLTAGE);
    check_true("dlog order: volt 1, curr 1, curr 2", v1 == 0 && c1 == 1 && c2 == 2);
    int cols[3] = {c1, c2, v1};
    collected c = {.nsel = 3};
    check_true("dlog streams", sync_log_stream(&info, cols, 3, -INFINITY, collect, &c, &err) == 0);
    check_near("dlog curr 1 sample 7", c.v[7][0], (float)(0.038 + 7e-4), 0);
    check_near("dlog curr 2 sample 9", c.v[9][1], -9, 0);
    check_near("dlog volt 1 sample 3", c.v[3][2], (float)5.003, 0);
    check_near("dlog time of sample 9", c.t[9], 9 * 0.0002048, 1e-15);
    /* seek: streaming from a time starts at that sample */
    collected s = {.nsel = 1};
    sync_log_stream(&info, &c2, 1, 5 * 0.0002048, collect, &s, &err);
    check_true("dlog seek starts at sample 5", s.first_index == 5 && s.v[0][0] == -5);

    /* minmax: each value becomes avg, min, max; last frame truncated; the
     * count after </dlog> disagrees (warned, the file size wins) */
    write_dlog(p, 1, 6, 99, 9);
    check_true("dlog minmax opens", sync_log_open(&info, p, &err) == 0);
    check_near("dlog minmax columns", (double)info.n_columns, 7, 0);
    check_near("dlog truncated frame dropped", (double)info.n_samples, 6, 0);
    check_true("dlog truncation flagged", info.truncated_frame == 1);
    check_true("dlog minmax names",
               strcmp(info.columns[4].name, "Curr min 1") == 0 &&
                   strcmp(info.columns[2].name, "Volt max 1") == 0);
    int cm = find(&info, 0, "Curr max 1", SYNC_QUANTITY_CURRENT);
    int ca = find(&info, 1, NULL, SYNC_QUANTITY_CURRENT);
    int cols2[2] = {ca, cm};
    collected m = {.nsel = 2};
    check_true("dlog minmax streams",
               sync_log_stream(&info, cols2, 2, -INFINITY, collect, &m, &err) == 0);
    check_near("dlog minmax samples streamed", (double)m.n, 6, 0);
    check_near("dlog curr avg", m.v[5][0], (float)(0.038 + 5e-4), 0);
    check_near("dlog curr max", m.v[5][1], (float)(0.038 + 5e-4 + 0.02), 0);
}

static long peak_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

static void test_big_dlog_constant_memory(void)
{
    /* 6 M samples x 3 channels = 72 MB on disk (144 MB as doubles). */
    const char *p = test_path("big.dlog");
    long long n = getenv("SMALAB_SANITIZED") ? 1500000 : 6000000;
    write_dlog(p, 0, n, n, 0);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    long before = peak_rss_kb();
    check_true("big dlog opens", sync_log_open(&info, p, &err) == 0);
    sync_current_scan scan;
    int cur = 1;
    check_true("big dlog scans", sync_current_scan_run(&info, cur, 4096, &scan, &err) == 0);
    long after = peak_rss_kb();
    check_near("big dlog samples", (double)scan.n_samples, (double)n, 0);
    check_near("big dlog last time", scan.last_time_s, (double)(n - 1) * 0.0002048, 1e-9);
    check_true("big dlog decimated to <= 4096 points", scan.decimated->n <= 4096);
    /* mean of the decimated ramp equals the ramp's mean (block means) */
    double mean = 0;
    for (size_t i = 0; i < scan.decimated->n; i++)
        mean += scan.decimated->value[i] / (double)scan.decimated->n;
    double covered = (double)(scan.decimated->n * scan.block);
    check_near("big dlog decimated mean", mean, 0.038 + 1e-4 * (covered - 1) / 2, 1e-3);
    long file_kb = (long)(n * 12 / 1024);
    printf("     peak RSS grew by %ld kB while streaming a %ld kB log\n", after - before, file_kb);
    check_below("big dlog streamed in constant memory (RSS growth, kB)", (double)(after - before),
                8192);
    sync_current_scan_free(&scan);
    remove(p);
}

/* Each bad input is an error naming the file and the line or sample. */
static void expect_error(const char *name, const char *path, const char *text, int by_name,
                         const char *want1, const char *want2)
{
    if (text)
        write_file(path, text);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    int rc = sync_log_open(&info, path, &err);
    if (rc == 0) {
        core_channel_ref ref = {.output = 1};
        if (by_name)
            snprintf(ref.name, sizeof ref.name, "Volt avg 9");
        int col = sync_log_find(&info, &ref, SYNC_QUANTITY_CURRENT, &err);
        collected c = {.nsel = 1};
        rc = col < 0 ? -1 : sync_log_stream(&info, &col, 1, -INFINITY, collect, &c, &err);
    }
    printf("     %s -> %s\n", name, err.message);
    check_true(name, rc != 0 && strstr(err.message, path) && strstr(err.message, want1) &&
                         (!want2 || strstr(err.message, want2)));
}

static void test_bad_inputs(void)
{
    const char *p = test_path("bad.csv");
    const char *head = "N6705C exported datalog\n\n\"Sample interval: 0.001\"\n"
                       "\"Trigger sample: 0\"\n\nSample,\"Curr avg 1\"\n";
    char text[1024];
    snprintf(text, sizeof text, "%s0,0.038\n1,abc\n", head);
    expect_error("non-numeric cell names line 8", p, text, 0, ":8:", "abc");
    snprintf(text, sizeof text, "%s0,0.038\n1,NaN\n", head);
    expect_error("NaN cell names line 8", p, text, 0, ":8:", "NaN");
    snprintf(text, sizeof text, "%s0,0.038\n1,0.04\n1,0.05\n", head);
    expect_error("non-monotonic sample names line 9", p, text, 0, ":9:", "does not increase");
    snprintf(text, sizeof text, "%s0,0.038\n1\n", head);
    expect_error("missing field names line 8", p, text, 0, ":8:", "fields");
    snprintf(text, sizeof text, "%s0,0.038\n", head);
    expect_error("missing column names the file and lists columns", p, text, 1, "Volt avg 9",
                 "Curr avg 1");
    expect_error("non-monotonic Time (14585A)", p,
                 "Time,Channel 1 Current Avg\r\n0,0.038\r\n0.001,0.04\r\n0.0005,0.04\r\n", 0,
                 ":4:", "does not increase");
    expect_error("not a log", p, "hello\nworld\n", 0, "not a power log", NULL);
    /* NaN in a .dlog names the sample index */
    const char *d = test_path("nan.dlog");
    FILE *fp = fopen(d, "wb");
    fprintf(fp, "<dlog>\n<channel id=\"1\">\n<sense_curr>1</sense_curr>\n</channel>\n"
                "<tint>0.001</tint>\n</dlog>\n");
    put_be64(fp, 3);
    put_be32(fp, 0.038f);
    put_be32(fp, 0.039f);
    put_be32(fp, NAN);
    fclose(fp);
    expect_error("NaN in a .dlog names the sample", d, NULL, 0, "sample 2", "NaN");
    fp = fopen(d, "wb");
    fprintf(fp, "<dlog>\n<channel id=\"1\">\n<sense_curr>1</sense_curr>\n</channel>\n");
    fclose(fp);
    expect_error("dlog without </dlog>", d, NULL, 0, "</dlog>", NULL);
}

/* Resource bounds (issue 19 item 8): /dev/zero, zero-filled and newline-only
 * files, a .dlog header without an end are refused after at most ~1 MiB,
 * with the limit in the message. */
static void write_filled(const char *path, const char *head, int byte, size_t n)
{
    FILE *fp = fopen(path, "wb");
    if (!fp) {
        perror(path);
        exit(1);
    }
    fputs(head, fp);
    for (size_t i = 0; i < n; i++)
        fputc(byte, fp);
    fclose(fp);
}

static void test_bounds(void)
{
    expect_error("/dev/zero refused", "/dev/zero", NULL, 0, "not a regular file", NULL);
    const char *z = test_path("zeros.csv");
    write_filled(z, "", 0, 8u << 20);
    expect_error("8 MiB of zeros: line bound", z, NULL, 0, ":1:", "longer than 1048576 bytes");
    write_filled(z, "", '\n', 8u << 20);
    expect_error("8 MiB of newlines: header bound", z, NULL, 0, "first 20 lines", NULL);
    write_filled(z, "<dlog>\n<channel id=\"1\">\n", ' ', 4u << 20);
    expect_error("dlog header bound", z, NULL, 0, "first 1048576 bytes", NULL);
    /* the reads stop within ~1 MiB; ASan's quarantine keeps freed blocks, so
     * the bound is checked in the plain build only */
    if (!getenv("SMALAB_SANITIZED"))
        check_below("peak memory of the bounded reads (MB)", (double)peak_rss_kb() / 1024.0, 64);
}

/* A log in memory reads as the same log on disk (the fuzz targets' entry). */
static void test_buffer(void)
{
    const char text[] = "Time,Channel 1 Current Avg\r\n0,0.038\r\n0.001,0.04\r\n0.002,0.05\r\n";
    const char *p = test_path("buffer.csv");
    write_file(p, text);
    sync_log_info a, b;
    core_error err;
    core_error_clear(&err);
    check_true("file opens", sync_log_open(&a, p, &err) == 0);
    check_true("buffer opens", sync_log_open_buffer(&b, text, strlen(text), "mem.csv", &err) == 0);
    int col = 0;
    collected ca = {.nsel = 1}, cb = {.nsel = 1};
    sync_log_stream(&a, &col, 1, -INFINITY, collect, &ca, &err);
    sync_log_stream(&b, &col, 1, -INFINITY, collect, &cb, &err);
    check_near("buffer: samples as the file", (double)cb.n, (double)ca.n, 0);
    check_near("buffer: interval as the file", b.interval_s, a.interval_s, 0);
    check_near("buffer: last value as the file", cb.v[2][0], 0.05, 0);
    core_error_clear(&err);
    check_true("empty buffer: error naming it",
               sync_log_open_buffer(&b, NULL, 0, "empty.csv", &err) != 0 &&
                   strstr(err.message, "empty.csv"));
}

int main(void)
{
    test_n6705_csv();
    test_14585a_csv();
    test_dlog();
    test_bad_inputs();
    test_bounds();
    test_buffer();
    test_big_dlog_constant_memory();
    return check_exit_status();
}
