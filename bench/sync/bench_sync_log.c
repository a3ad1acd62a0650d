/* bench_sync_log: streaming a large .dlog and a large N6705 CSV through the
 * sync readers against a baseline that loads the whole file first, on the
 * same files in the same run. Prints time ratios and peak memory.
 * usage: bench_sync_log [samples]   (default 20 M samples, ~240 MB .dlog) */
#include "sync.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static long peak_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

static void put_be32(FILE *fp, float v)
{
    uint32_t b;
    memcpy(&b, &v, 4);
    unsigned char c[4] = {(unsigned char)(b >> 24), (unsigned char)(b >> 16), (unsigned char)(b >> 8),
                          (unsigned char)b};
    fwrite(c, 1, 4, fp);
}

static double current_at(long long i)
{
    return i < 1000000 ? 0.038 : 0.198;
}

static void write_dlog(const char *path, long long n)
{
    FILE *fp = fopen(path, "wb");
    fprintf(fp, "<dlog>\n<channel id=\"1\">\n<sense_volt>1</sense_volt>\n<sense_curr>1</sense_curr>\n"
                "</channel>\n<channel id=\"2\">\n<sense_volt>1</sense_volt>\n</channel>\n"
                "<tint>0.00002048</tint>\n</dlog>\n");
    for (int i = 7; i >= 0; i--)
        fputc((int)(((unsigned long long)n >> (8 * i)) & 0xff), fp);
    for (long long i = 0; i < n; i++) {
        put_be32(fp, 5.0f);
        put_be32(fp, (float)current_at(i));
        put_be32(fp, 1.0f);
    }
    fclose(fp);
}

/* Baseline: the whole data block in memory, then decoded. */
static double baseline_dlog_mean(const char *path, long long data_offset, long long n)
{
    FILE *fp = fopen(path, "rb");
    fseeko(fp, (off_t)data_offset, SEEK_SET);
    size_t bytes = (size_t)n * 12;
    unsigned char *all = malloc(bytes);
    if (!all || fread(all, 1, bytes, fp) != bytes) {
        fprintf(stderr, "baseline read failed\n");
        exit(1);
    }
    fclose(fp);
    double s = 0;
    for (long long i = 0; i < n; i++) {
        const unsigned char *b = all + (size_t)i * 12 + 4;
        uint32_t u = (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3];
        float f;
        memcpy(&f, &u, 4);
        s += f;
    }
    free(all);
    return s / (double)n;
}

int main(int argc, char **argv)
{
    long long n = argc > 1 ? atoll(argv[1]) : 20000000;
    char path[64];
    snprintf(path, sizeof path, "/tmp/bench_sync_%d.dlog", (int)getpid());
    write_dlog(path, n);
    core_error err;
    core_error_clear(&err);
    sync_log_info info;
    long rss0 = peak_rss_kb();
    double t0 = now_s();
    sync_current_scan scan;
    if (sync_log_open(&info, path, &err) || sync_current_scan_run(&info, 1, 1 << 16, &scan, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    sync_waveform_start ws;
    if (sync_find_waveform_start(&info, 1, &scan, &ws, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    double t_ours = now_s() - t0;
    long rss_ours = peak_rss_kb() - rss0;
    double mean = 0;
    for (size_t i = 0; i < scan.decimated->n; i++)
        mean += scan.decimated->value[i] / (double)scan.decimated->n;
    sync_current_scan_free(&scan);
    t0 = now_s();
    double base_mean = baseline_dlog_mean(path, info.data_offset, n);
    double t_base = now_s() - t0;
    long rss_base = peak_rss_kb() - rss0;
    printf("bench_sync_log: .dlog of %lld samples x 3 values (%.0f MB)\n", n, (double)n * 12 / 1e6);
    printf("  streamed scan + waveform start: %.3f s, peak RSS growth %ld kB (start %.6f s)\n",
           t_ours, rss_ours, ws.start_s);
    printf("  baseline load-whole + decode:   %.3f s, peak RSS growth %ld kB\n", t_base, rss_base);
    printf("  time ratio ours/baseline: %.2f   memory ratio ours/baseline: %.4f\n", t_ours / t_base,
           (double)rss_ours / (double)(rss_base > 0 ? rss_base : 1));
    printf("  check: means %.6f vs %.6f A\n", mean, base_mean);
    unlink(path);
    return 0;
}
