/* format_number.c — core_format_number: the text of printf's "%.10g",
 * without printf's multi-precision arithmetic.
 *
 * glibc formats a double exactly with big integers; for the tiny values a
 * decaying simulation writes (1e-206 mm) that costs ~1 us per number, and
 * `smalab simulate` writes 400k of them. Here |v| is scaled by a power of
 * ten into [1e9, 1e10) in double-double arithmetic (error below 1e-19 of
 * a unit in the 10th digit), and rounded to the 10-digit integer N. Where
 * that rounding could go either way within the error (the exact value a
 * tie or within 1e-7 of one), or |v| is outside the scaled range, the
 * number goes to snprintf: the text is printf's, byte for byte. */
#include "core.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

/* The powers of ten that doubles hold exactly (5^22 < 2^53). */
static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static const char PAIRS[201] = "00010203040506070809101112131415161718192021222324"
                               "25262728293031323334353637383940414243444546474849"
                               "50515253545556575859606162636465666768697071727374"
                               "75767778798081828384858687888990919293949596979899";

/* An unevaluated sum hi + lo, |lo| <= ulp(hi) / 2. */
typedef struct dd {
    double hi, lo;
} dd;

static dd dd_normalise(double hi, double lo)
{
    double s = hi + lo;
    return (dd){s, lo - (s - hi)}; /* Fast2Sum: |hi| >= |lo| */
}

/* x = hi + lo with halves of 26 bits (Veltkamp), so that their products
 * are exact. */
static void split(double x, double *hi, double *lo)
{
    double c = 134217729.0 * x; /* 2^27 + 1 */
    *hi = c - (c - x);
    *lo = x - *hi;
}

/* x y exactly as hi + lo (Dekker's product: no fma call, which is a
 * library call on x86-64 without -mfma). */
static dd two_product(double x, double y)
{
    double xh, xl, yh, yl, p = x * y;
    split(x, &xh, &xl);
    split(y, &yh, &yl);
    return (dd){p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl};
}

/* a p for an exact power of ten p. */
static dd dd_mul(dd a, double p)
{
    dd t = two_product(a.hi, p);
    return dd_normalise(t.hi, t.lo + a.lo * p);
}

/* a / p: the remainder a.hi - q p of the rounded quotient q is a double. */
static dd dd_div(dd a, double p)
{
    double q = a.hi / p;
    dd t = two_product(q, p);
    return dd_normalise(q, ((a.hi - t.hi) - t.lo + a.lo) / p);
}

/* x 10^e, e in [-330, 330]: at most 16 steps, each adding ~2^-104. */
static inline dd scale_pow10(double x, int e)
{
    dd a = {x, 0.0};
    if (e >= 0 && e <= 22)
        return dd_mul(a, POW10[e]); /* the common case: one step */
    for (; e > 22; e -= 22)
        a = dd_mul(a, POW10[22]);
    for (; e < -22; e += 22)
        a = dd_div(a, POW10[22]);
    return e >= 0 ? dd_mul(a, POW10[e]) : dd_div(a, POW10[-e]);
}

static int dd_below(dd a, double b)
{
    return a.hi < b || (a.hi == b && a.lo < 0.0);
}

/* N = round(|v| 10^(9 - X)) with 1e9 <= N < 1e10 and X the decimal exponent
 * after rounding (printf's X of %g); 0 when this cannot be sure. */
static int ten_digits(double m, uint64_t *N, int *X)
{
    uint64_t bits;
    memcpy(&bits, &m, sizeof bits);
    int e2 = (int)(bits >> 52) - 1023; /* m in [2^e2, 2^(e2+1)): normal */
    int x = (e2 * 78913) >> 18; /* floor(e2 log10 2): X0 or X0 - 1 */
    dd s = scale_pow10(m, 9 - x);
    if (!dd_below(s, 1e10)) /* x was X0 - 1 */
        s = dd_div(s, 10.0), x++;
    if (dd_below(s, 1e9) || !dd_below(s, 1e10))
        return 0;
    double f = (double)(int64_t)s.hi, frac = (s.hi - f) + s.lo; /* s.hi - f is exact */
    if (frac < 0.0)
        f -= 1.0, frac += 1.0;
    else if (frac >= 1.0)
        f += 1.0, frac -= 1.0;
    if (fabs(frac - 0.5) < 1e-7)
        return 0; /* a tie or too near one: printf decides */
    uint64_t n = (uint64_t)f + (frac > 0.5);
    if (n == 10000000000u) /* 9999999999.5.. rounds up to the next decade */
        n = 1000000000u, x++;
    if (n < 1000000000u || n >= 10000000000u)
        return 0;
    *N = n;
    *X = x;
    return 1;
}

/* printf's %.10g of -1 or +1 times N 10^(X - 9): exponent form when X < -4
 * or X >= 10, trailing zeros (and a bare point) removed. */
static void write_g(char *buf, int negative, uint64_t N, int X)
{
    char d[10];
    uint32_t half[2] = {(uint32_t)(N / 100000), (uint32_t)(N % 100000)};
    for (int h = 0; h < 2; h++) { /* 5 digits: one, then two pairs */
        uint32_t a = half[h], r = a % 10000;
        d[5 * h] = (char)('0' + a / 10000);
        memcpy(d + 5 * h + 1, PAIRS + 2 * (r / 100), 2);
        memcpy(d + 5 * h + 3, PAIRS + 2 * (r % 100), 2);
    }
    int nd = 10;
    while (nd > 1 && d[nd - 1] == '0')
        nd--;
    char *p = buf;
    if (negative)
        *p++ = '-';
    if (X < -4 || X >= 10) {
        *p++ = d[0];
        if (nd > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)nd - 1);
            p += nd - 1;
        }
        *p++ = 'e';
        *p++ = X < 0 ? '-' : '+';
        int ax = X < 0 ? -X : X;
        if (ax >= 100)
            *p++ = (char)('0' + ax / 100);
        *p++ = (char)('0' + ax / 10 % 10);
        *p++ = (char)('0' + ax % 10);
    } else if (X >= 0) {
        memcpy(p, d, (size_t)X + 1);
        p += X + 1;
        if (nd > X + 1) {
            *p++ = '.';
            memcpy(p, d + X + 1, (size_t)(nd - X - 1));
            p += nd - X - 1;
        }
    } else {
        *p++ = '0';
        *p++ = '.';
        for (int i = -1; i > X; i--)
            *p++ = '0';
        memcpy(p, d, (size_t)nd);
        p += nd;
    }
    *p = '\0';
}

char *core_format_number(char *buf, double v)
{
    double m = fabs(v);
    uint64_t N;
    int X;
    if (isnan(v))
        snprintf(buf, 32, "NaN");
    else if (v == 0.0)
        snprintf(buf, 32, signbit(v) ? "-0" : "0");
    else if (m >= 1e-290 && isfinite(m) && ten_digits(m, &N, &X))
        write_g(buf, signbit(v) != 0, N, X);
    else
        snprintf(buf, 32, "%.10g", v); /* inf, the extremes and the near-ties */
    return buf;
}
