/* bench_format_number — CPU time per number of core_format_number against
 * glibc's snprintf("%.10g") on the same values, in the same run, on the mix
 * `smalab simulate`'s 75 s unimorph step writes to model.csv (82,511 rows):
 * times and marker positions of 4 to 10 digits, whole numbers, and the
 * decayed deflections of a beam at rest (1e-206 .. 1e-10 mm), a quarter of
 * them. Best of 5 passes over 412,555 numbers. Also checks that both texts
 * agree. Goal (issue 17): the unimorph `simulate` within 0.1 s wall. */
#include "core.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static uint64_t state = 17;

static double uniform(void) /* splitmix64, fixed seed */
{
    uint64_t z = (state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return (double)((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}

int main(void)
{
    size_t n = 412555;
    double *v = malloc(n * sizeof *v);
    if (!v)
        return 1;
    for (size_t i = 0; i < n; i++) {
        double u = uniform();
        switch (i % 4) {
        case 0: v[i] = round(u * 7500) / 100; break;   /* time_s */
        case 1: v[i] = 100 * u; break;                 /* x_mm */
        case 2: v[i] = (u - 0.5) * 120; break;         /* y_mm, moving */
        default: v[i] = (u - 0.5) * pow(10, -10 - 196 * uniform()); /* y_mm, at rest */
        }
    }
    char a[32], b[32];
    size_t bytes = 0, differ = 0;
    double best_ours = 1e9, best_printf = 1e9;
    for (int pass = 0; pass < 5; pass++) {
        double t0 = cpu_s();
        for (size_t i = 0; i < n; i++)
            bytes += strlen(core_format_number(a, v[i]));
        double t1 = cpu_s();
        for (size_t i = 0; i < n; i++)
            bytes += (size_t)snprintf(b, sizeof b, "%.10g", v[i]);
        double t2 = cpu_s();
        best_ours = fmin(best_ours, t1 - t0);
        best_printf = fmin(best_printf, t2 - t1);
    }
    for (size_t i = 0; i < n; i++) {
        core_format_number(a, v[i]);
        snprintf(b, sizeof b, "%.10g", v[i]);
        differ += strcmp(a, b) != 0;
    }
    printf("numbers: %zu (model.csv of the 75 s unimorph step), best of 5, CPU time\n", n);
    printf("core_format_number: %7.1f ms  %6.1f ns/number\n", 1e3 * best_ours, 1e9 * best_ours / (double)n);
    printf("snprintf %%.10g:     %7.1f ms  %6.1f ns/number\n", 1e3 * best_printf, 1e9 * best_printf / (double)n);
    printf("speed-up: %.1fx; texts differing from printf's: %zu (%zu bytes)\n",
           best_printf / best_ours, differ, bytes);
    free(v);
    return differ != 0;
}
