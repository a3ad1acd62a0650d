/* Helpers shared by the sync tests: a temporary folder, files, seeded noise. */
#ifndef SMALAB_TESTS_SYNC_UTIL_H
#define SMALAB_TESTS_SYNC_UTIL_H

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char test_dir[256];

static inline const char *test_path(const char *name)
{
    static char buf[8][512];
    static int next;
    char *p = buf[next++ % 8];
    if (!test_dir[0]) {
        snprintf(test_dir, sizeof test_dir, "/tmp/smalab_sync_XXXXXX");
        if (!mkdtemp(test_dir)) {
            perror("mkdtemp");
            exit(1);
        }
    }
    snprintf(p, 512, "%s/%s", test_dir, name);
    return p;
}

static inline void write_file(const char *path, const char *text)
{
    FILE *fp = fopen(path, "wb");
    if (!fp || fputs(text, fp) < 0 || fclose(fp) != 0) {
        perror(path);
        exit(1);
    }
}

/* xorshift64* and Box-Muller: seeded, the same numbers on every run. */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static inline double rng_uniform(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return ((rng_state * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}
static inline double rng_gauss(void)
{
    double u = rng_uniform(), v = rng_uniform();
    return sqrt(-2 * log(u + 1e-300)) * cos(2 * M_PI * v);
}

/* Lit fraction of an exposure of `s` frames centred on frame k for a
 * switch-on at x (frame axis): the step integrated over the exposure. */
static inline double exposure_fraction(double k, double x, double s)
{
    double f = (k - x) / s + 0.5;
    return f < 0 ? 0 : f > 1 ? 1 : f;
}

static inline void put_be32(FILE *fp, float v)
{
    uint32_t b;
    memcpy(&b, &v, 4);
    unsigned char c[4] = {(unsigned char)(b >> 24), (unsigned char)(b >> 16),
                          (unsigned char)(b >> 8), (unsigned char)b};
    fwrite(c, 1, 4, fp);
}

static inline void put_be64(FILE *fp, long long v)
{
    for (int i = 7; i >= 0; i--)
        fputc((int)((unsigned long long)v >> (8 * i)) & 0xff, fp);
}

#endif
