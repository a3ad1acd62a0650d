/* ticks.c — "nice" tick values and their labels. */
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

int plot_nice_ticks(double lo, double hi, int max_intervals, int expand, double *ticks,
                    int capacity, double *step_out)
{
    if (!isfinite(lo) || !isfinite(hi) || !(hi > lo) || max_intervals < 1 || capacity < 1)
        return 0;
    static const double mantissa[] = {1, 2, 2.5, 5, 10, 20, 25, 50, 100};
    double base = pow(10.0, floor(log10((hi - lo) / max_intervals)));
    for (size_t i = 0; i < sizeof mantissa / sizeof mantissa[0]; i++) {
        double step = mantissa[i] * base;
        /* the small slack keeps 0.3 / 0.1 from becoming 2.9999 intervals */
        double k0 = expand ? floor(lo / step + 1e-9) : ceil(lo / step - 1e-9);
        double k1 = expand ? ceil(hi / step - 1e-9) : floor(hi / step + 1e-9);
        if (k1 - k0 > max_intervals)
            continue;
        int n = 0;
        for (double k = k0; k <= k1 && n < capacity; k++) {
            double v = k * step;
            ticks[n++] = fabs(v) < step * 1e-9 ? 0.0 : v;
        }
        if (step_out)
            *step_out = step;
        return n;
    }
    return 0;
}

/* Decimals needed to write multiples of `step` exactly (0.25 -> 2, 20 -> 0). */
static int step_decimals(double step)
{
    for (int d = 0; d < 10; d++) {
        double scaled = step * pow(10.0, d);
        if (fabs(scaled - round(scaled)) < 1e-6 * scaled)
            return d;
    }
    return 10;
}

char *plot_format_tick(char *buf, double value, double step)
{
    char tmp[40];
    if (!(step > 0) || !isfinite(step))
        step = fabs(value) > 0 ? fabs(value) : 1;
    if (fabs(value) < step * 1e-9)
        value = 0;
    int d = step_decimals(step);
    if (d > 6 || fabs(value) >= 1e7)
        snprintf(tmp, sizeof tmp, "%.3g", value);
    else
        snprintf(tmp, sizeof tmp, "%.*f", d, value);
    if (tmp[0] == '-')
        snprintf(buf, 48, "\xe2\x88\x92%s", tmp + 1); /* U+2212 MINUS SIGN */
    else
        snprintf(buf, 48, "%s", tmp);
    return buf;
}
