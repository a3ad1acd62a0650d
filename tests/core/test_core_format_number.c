/* test_core_format_number — core_format_number against its reference,
 * glibc's snprintf("%.10g") ("NaN" for every NaN), byte for byte, on:
 * random bit patterns over the whole double range (subnormals included),
 * random 10- to 17-digit decimals in every decade, the exact ties of the
 * 10th digit (k + 1/2 and their scalings by powers of two), the neighbours
 * of every power of ten and of the %g switch points (1e-4, 1e10), and the
 * special values 0, -0, +-inf, NaN, DBL_MAX, DBL_MIN, DBL_TRUE_MIN. Every
 * text also parses back to the value %.10g's text parses to. And
 * core_csv_integer's text against fprintf's %lld, LLONG_MIN included. */
#include "check.h"
#include "core.h"

#include <float.h>
#include <inttypes.h>
#include <limits.h>
#include <stdint.h>

static uint64_t rng_state = 0x9e3779b97f4a7c15u; /* fixed seed: deterministic */

static uint64_t next_u64(void) /* splitmix64 */
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

static double from_bits(uint64_t b)
{
    double v;
    memcpy(&v, &b, sizeof v);
    return v;
}

static long n_checked, n_wrong;

static void compare(double v)
{
    char got[32], want[32];
    core_format_number(got, v);
    if (isnan(v))
        snprintf(want, sizeof want, "NaN");
    else
        snprintf(want, sizeof want, "%.10g", v);
    n_checked++;
    int same = !strcmp(got, want);
    if (same && !isnan(v)) {
        double a = strtod(got, NULL), b = strtod(want, NULL);
        same = a == b || (isnan(a) && isnan(b));
    }
    if (!same && n_wrong++ < 10)
        printf("     %a: got '%s', printf '%s'\n", v, got, want);
}

static void compare_both_signs(double v)
{
    compare(v);
    compare(-v);
}

/* A CSV of integers by core_csv_integer against the same text by %lld. */
static void check_integers(void)
{
    char dir[] = "/tmp/smalab-format-XXXXXX";
    if (!mkdtemp(dir))
        exit(1);
    char path[256], want_path[256];
    snprintf(path, sizeof path, "%s/i.csv", dir);
    snprintf(want_path, sizeof want_path, "%s/want.csv", dir);
    static const long long fixed[] = {0, 1, -1, 9, 10, -10, 99, 100, LLONG_MAX, LLONG_MIN,
                                      LLONG_MIN + 1, 1000000007, -1000000007};
    core_error err;
    core_error_clear(&err);
    core_csv_writer w;
    const char *cols[] = {"i"};
    FILE *want = fopen(want_path, "w");
    if (!want || core_csv_open(&w, path, cols, 1, &err))
        exit(1);
    fprintf(want, "i\n");
    for (int k = 0; k < 20000; k++) {
        long long v = k < 13 ? fixed[k] : (long long)(next_u64() >> (next_u64() % 64));
        if (k >= 13 && (k & 1))
            v = -v;
        core_csv_integer(&w, v);
        core_csv_end_row(&w, &err);
        fprintf(want, "%lld\n", v);
    }
    fclose(want);
    check_true("csv written", core_csv_close(&w, &err) == 0);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "cmp -s %s %s", path, want_path);
    check_true("core_csv_integer writes %lld's text, byte for byte", system(cmd) == 0);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("     could not remove %s\n", dir);
}

int main(void)
{
    check_integers();
    static const double specials[] = {0.0, INFINITY, DBL_MAX, DBL_MIN, DBL_TRUE_MIN, 1.0,
                                      0.5, 1e-290, 9.9999999995e-5, 9.999999999e-5,
                                      9999999999.5, 9999999999.0, 99999.999995, 0.1, 0.3};
    for (size_t i = 0; i < sizeof specials / sizeof *specials; i++)
        compare_both_signs(specials[i]);
    compare(NAN);
    compare(-NAN);
    long before = n_wrong;
    char buf[32];
    check_true("0 and -0 print as '0' and '-0'",
               !strcmp(core_format_number(buf, 0.0), "0") &&
                   !strcmp(core_format_number(buf, -0.0), "-0"));
    check_true("NaN prints as 'NaN', infinities as 'inf' and '-inf'",
               !strcmp(core_format_number(buf, NAN), "NaN") &&
                   !strcmp(core_format_number(buf, INFINITY), "inf") &&
                   !strcmp(core_format_number(buf, -INFINITY), "-inf"));

    for (int i = 0; i < 300000; i++) /* all of the double range */
        compare(from_bits(next_u64()));
    for (int e = -324; e <= 308; e++) { /* every decade: 10^e and mantissas in it */
        double p = pow(10.0, e);
        for (int k = 0; k < 8; k++)
            compare_both_signs(p);
        compare_both_signs(nextafter(p, 0.0));
        compare_both_signs(nextafter(p, INFINITY));
        for (int k = 0; k < 300; k++) {
            double mant = 1.0 + 9.0 * (double)(next_u64() >> 11) / 9007199254740992.0;
            compare_both_signs(mant * p);
        }
    }
    for (int k = 0; k < 200000; k++) { /* exact ties of the 10th digit, and next to them */
        double t = 1e9 + (double)(next_u64() % 9000000000u) + 0.5;
        int shift = (int)(next_u64() % 80) - 40; /* t 2^shift: still a tie in binary */
        double v = ldexp(t, shift);
        compare_both_signs(v);
        compare_both_signs(nextafter(v, 0.0));
        compare_both_signs(nextafter(v, INFINITY));
    }
    static const double switches[] = {1e-4, 1e10, 9.9999999995e-5, 9999999999.5};
    for (size_t i = 0; i < sizeof switches / sizeof *switches; i++) {
        double v = switches[i];
        for (int k = 0; k < 1000; k++) { /* 1000 doubles either side */
            compare_both_signs(v);
            v = nextafter(v, 0.0);
        }
        v = switches[i];
        for (int k = 0; k < 1000; k++) {
            v = nextafter(v, INFINITY);
            compare_both_signs(v);
        }
    }
    for (int k = 0; k < 100000; k++) { /* small integers and simulation-like values */
        compare_both_signs((double)(next_u64() % 100000));
        compare_both_signs((double)(next_u64() % 10000) / 100.0);
        compare_both_signs(ldexp((double)(next_u64() >> 11), -(int)(next_u64() % 800)));
    }
    printf("     %ld values compared\n", n_checked);
    check_true("every text is printf's %.10g, byte for byte", n_wrong == 0 && before == 0);
    return check_exit_status();
}
