/* The least-squares hinge (sync_hinge_fit): a flat floor, then a line,
 * parabola, smooth quartic or (1 - cos) rise after a knee. */
#include "sync.h"

#include <math.h>
#include <stdlib.h>

/* Suffix sums over samples i >= k (right of the knee) of t^0..t^4 and
 * y t^0..y t^2, on centred data, so that the least-squares hinge for any
 * knee costs O(1). */
typedef struct hinge_sums {
    size_t n;
    int power;          /* 1: a line after the knee; 2: a parabola */
    double *st[5], *sy[3];
    double sy_all, syy;
    const double *t, *y;
} hinge_sums;

/* Moments of x = (t - tau)^p over the right part: sum x, sum x^2, sum x y. */
static void right_moments(const hinge_sums *h, size_t k, double tau, double *sx, double *sxx,
                          double *sxy)
{
    double s0 = h->st[0][k], s1 = h->st[1][k], s2 = h->st[2][k], s3 = h->st[3][k],
           s4 = h->st[4][k];
    double y0 = h->sy[0][k], y1 = h->sy[1][k], y2 = h->sy[2][k];
    double t2 = tau * tau;
    if (h->power == 1) {
        *sx = s1 - tau * s0;
        *sxx = s2 - 2 * tau * s1 + t2 * s0;
        *sxy = y1 - tau * y0;
    } else {
        *sx = s2 - 2 * tau * s1 + t2 * s0;
        *sxx = s4 - 4 * tau * s3 + 6 * t2 * s2 - 4 * t2 * tau * s1 + t2 * t2 * s0;
        *sxy = y2 - 2 * tau * y1 + t2 * y0;
    }
}

/* Best floor `a` and coefficient `b` for a knee at tau with samples k.. on
 * its right, and the SSE from the normal equations; +inf when degenerate. */
static double hinge_solve(const hinge_sums *h, size_t k, double tau, double *a_out, double *b_out)
{
    double sx, sxx, sxy, nn = (double)h->n;
    if (h->n - k < 2)
        return INFINITY;
    right_moments(h, k, tau, &sx, &sxx, &sxy);
    double det = nn * sxx - sx * sx;
    if (!(det > 1e-300))
        return INFINITY;
    double a = (sxx * h->sy_all - sx * sxy) / det;
    double b = (nn * sxy - sx * h->sy_all) / det;
    *a_out = a;
    *b_out = b;
    double sse = h->syy - a * h->sy_all - b * sxy;
    return sse < 0 ? 0 : sse;
}

/* The SSE summed from the residuals: no cancellation near the optimum, where
 * the refinement needs it. */
static double hinge_sse_direct(const hinge_sums *h, size_t k, double tau)
{
    double a, b;
    if (!isfinite(hinge_solve(h, k, tau, &a, &b)))
        return INFINITY;
    double sse = 0;
    for (size_t i = 0; i < h->n; i++) {
        double x = i >= k ? h->t[i] - tau : 0;
        double e = h->y[i] - a - b * (h->power == 1 ? x : x * x);
        sse += e * e;
    }
    return sse;
}

static size_t first_at_or_after(const double *t, size_t n, double tau)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (t[mid] < tau)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

/* Minimum of a function unimodal on [lo, hi] by golden-section search;
 * returns where, with the value in *f_min (may be NULL). */
typedef double (*objective_fn)(void *ctx, double x);
static double golden_min(objective_fn f, void *ctx, double lo, double hi, int iterations,
                         double *f_min)
{
    const double g = 0.6180339887498949;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = f(ctx, x1), f2 = f(ctx, x2);
    for (int it = 0; it < iterations && hi - lo > 1e-12 * (1 + fabs(hi)); it++) {
        if (f1 <= f2) {
            hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo);
            f1 = f(ctx, x1);
        } else {
            lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo);
            f2 = f(ctx, x2);
        }
    }
    double x = 0.5 * (lo + hi);
    if (f_min)
        *f_min = f(ctx, x);
    return x;
}

static double sse_at(void *ctx, double tau)
{
    const hinge_sums *h = ctx;
    return hinge_sse_direct(h, first_at_or_after(h->t, h->n, tau), tau);
}

static int fit_power(const double *t_s, const double *y, size_t n, int power, sync_hinge *fit,
                     core_error *err)
{
    double tmid = 0.5 * (t_s[0] + t_s[n - 1]), ymean = 0;
    for (size_t i = 0; i < n; i++)
        ymean += y[i] / (double)n;
    double *buf = calloc(10 * (n + 1), sizeof *buf);
    if (!buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (hinge fit, %zu samples)", n);
    double *tc = buf + 8 * (n + 1), *yc = buf + 9 * (n + 1);
    hinge_sums h = {.n = n, .power = power, .t = tc, .y = yc};
    for (int p = 0; p < 5; p++)
        h.st[p] = buf + (size_t)p * (n + 1);
    for (int p = 0; p < 3; p++)
        h.sy[p] = buf + (size_t)(5 + p) * (n + 1);
    for (size_t i = n; i-- > 0;) {
        tc[i] = t_s[i] - tmid;
        yc[i] = y[i] - ymean;
        double tp = 1;
        for (int p = 0; p < 5; p++, tp *= tc[i]) {
            h.st[p][i] = h.st[p][i + 1] + tp;
            if (p < 3)
                h.sy[p][i] = h.sy[p][i + 1] + tp * yc[i];
        }
        h.syy += yc[i] * yc[i];
    }
    h.sy_all = h.sy[0][0];
    /* Coarse: the knee on each sample; then golden section between the
     * neighbours of the best one (the SSE is continuous in the knee). */
    size_t best = 1;
    double best_sse = INFINITY, a = 0, b = 0;
    for (size_t k = 1; k + 2 < n; k++) {
        double s = hinge_solve(&h, k, tc[k], &a, &b);
        if (s < best_sse) {
            best_sse = s;
            best = k;
        }
    }
    double sse;
    double tau = golden_min(sse_at, &h, tc[best - 1], tc[best + 1], 80, &sse);
    if (sse_at(&h, tc[best]) < sse) /* never lose the coarse optimum */
        sse = sse_at(&h, tau = tc[best]);
    hinge_solve(&h, first_at_or_after(tc, n, tau), tau, &a, &b);
    free(buf);
    if (!isfinite(sse))
        return core_error_set(err, CORE_EXIT_FAILURE, "hinge fit is degenerate (%zu samples)", n);
    fit->knee_s = tau + tmid;
    fit->floor = a + ymean;
    fit->b = b;
    fit->c = 0;
    fit->shape = power == 1 ? SYNC_HINGE_LINE : SYNC_HINGE_PARABOLA;
    fit->rms = sqrt(sse / (double)n);
    return 0;
}

/* SMOOTH: y = a + b x^2 + c x^4 right of tau, a 3 x 3 least-squares solve
 * per knee, summed directly over the samples. */
typedef struct fit_ctx {
    const double *t, *y;
    size_t n;
    double coef[3];   /* the last fit's coefficients */
} fit_ctx;

static double smooth_sse(const double *t, const double *y, size_t n, double tau, double coef[3])
{
    double m[3][4] = {{0}};
    for (size_t i = 0; i < n; i++) {
        double x = t[i] > tau ? (t[i] - tau) * (t[i] - tau) : 0;
        double f[3] = {1, x, x * x};
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++)
                m[r][c] += f[r] * f[c];
            m[r][3] += f[r] * y[i];
        }
    }
    /* Gaussian elimination with partial pivoting on the normal equations. */
    for (int c = 0; c < 3; c++) {
        int piv = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(m[r][c]) > fabs(m[piv][c]))
                piv = r;
        if (!(fabs(m[piv][c]) > 1e-300))
            return INFINITY;
        for (int k = 0; k < 4; k++) {
            double tmp = m[c][k];
            m[c][k] = m[piv][k];
            m[piv][k] = tmp;
        }
        for (int r = 0; r < 3; r++) {
            if (r == c)
                continue;
            double q = m[r][c] / m[c][c];
            for (int k = c; k < 4; k++)
                m[r][k] -= q * m[c][k];
        }
    }
    for (int r = 0; r < 3; r++)
        coef[r] = m[r][3] / m[r][r];
    double sse = 0;
    for (size_t i = 0; i < n; i++) {
        double x = t[i] > tau ? (t[i] - tau) * (t[i] - tau) : 0;
        double e = y[i] - coef[0] - coef[1] * x - coef[2] * x * x;
        sse += e * e;
    }
    return sse;
}

static double smooth_at(void *ctx, double tau)
{
    fit_ctx *c = ctx;
    return smooth_sse(c->t, c->y, c->n, tau, c->coef);
}

static int fit_smooth(const double *t_s, const double *y, size_t n, sync_hinge *fit,
                      core_error *err)
{
    sync_hinge par;
    if (fit_power(t_s, y, n, 2, &par, err))
        return -1;
    /* The x^4 term moves the knee by a fraction of the rising span only. */
    double span = t_s[n - 1] - par.knee_s;
    double lo = fmax(t_s[0], par.knee_s - 0.5 * span), hi = fmin(t_s[n - 3], par.knee_s + 0.5 * span);
    double *tc = malloc(2 * n * sizeof *tc);
    if (!tc)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (hinge fit)");
    double *yc = tc + n, t0 = par.knee_s, ymean = 0;
    for (size_t i = 0; i < n; i++)
        ymean += y[i] / (double)n;
    for (size_t i = 0; i < n; i++) {
        tc[i] = t_s[i] - t0;
        yc[i] = y[i] - ymean;
    }
    lo -= t0;
    hi -= t0;
    enum { GRID = 200 };
    double coef[3], best = INFINITY, best_tau = 0;
    for (int g = 0; g <= GRID; g++) {
        double tau = lo + (hi - lo) * g / GRID, sse = smooth_sse(tc, yc, n, tau, coef);
        if (sse < best) {
            best = sse;
            best_tau = tau;
        }
    }
    double step = (hi - lo) / GRID, sse;
    fit_ctx ctx = {.t = tc, .y = yc, .n = n};
    double tau = golden_min(smooth_at, &ctx, best_tau - step, best_tau + step, 60, &sse);
    sse = smooth_sse(tc, yc, n, tau, coef);
    if (best < sse)
        sse = smooth_sse(tc, yc, n, tau = best_tau, coef);
    free(tc);
    if (!isfinite(sse))
        return core_error_set(err, CORE_EXIT_FAILURE, "hinge fit is degenerate (%zu samples)", n);
    fit->knee_s = tau + t0;
    fit->floor = coef[0] + ymean;
    fit->b = coef[1];
    fit->c = coef[2];
    fit->shape = SYNC_HINGE_SMOOTH;
    fit->rms = sqrt(sse / (double)n);
    return 0;
}

/* COSINE: y = a + b (1 - cos(w x)) right of tau, for fixed (tau, w) a
 * two-parameter linear least squares. The search varies the rate w at a
 * held knee (cosine_hold) for most evaluations, so what depends on the knee
 * alone is kept: which samples lie right of it and their t - tau. Samples
 * left of the knee have x = 0 and add exactly +-0 to the sums, so summing
 * over the right ones gives the same bits as summing over all (y finite:
 * sync_hinge_fit refuses others), with one cos per right sample. */
typedef struct cosine_ctx {
    const double *t, *y;
    size_t n;
    double sy;       /* sum of y over all samples, in order */
    double w0;       /* the rate the inner search brackets: [0.3, 3] w0 */
    double tau;      /* the held knee */
    size_t n_right;  /* samples with t > tau */
    size_t *right;   /* their indices, in order */
    double *d;       /* their t - tau */
    double *x;       /* 1 - cos(w (t - tau)) of the last evaluation at every
                        sample; 0 left of the knee */
    double w_best;   /* the last profile's best rate */
} cosine_ctx;

static void cosine_hold(cosine_ctx *c, double tau)
{
    for (size_t k = 0; k < c->n_right; k++)
        c->x[c->right[k]] = 0;
    c->tau = tau;
    c->n_right = 0;
    for (size_t i = 0; i < c->n; i++)
        if (c->t[i] > tau) {
            c->right[c->n_right] = i;
            c->d[c->n_right++] = c->t[i] - tau;
        }
}

static double cosine_sse(cosine_ctx *c, double w, double *a_out, double *b_out)
{
    double s1 = 0, sxx = 0, sy = c->sy, sxy = 0, nn = (double)c->n;
    for (size_t k = 0; k < c->n_right; k++) {
        size_t i = c->right[k];
        double x = 1 - cos(w * c->d[k]);
        c->x[i] = x;
        s1 += x;
        sxx += x * x;
        sxy += x * c->y[i];
    }
    double det = nn * sxx - s1 * s1;
    if (!(det > 1e-300))
        return INFINITY;
    double a = (sxx * sy - s1 * sxy) / det, b = (nn * sxy - s1 * sy) / det;
    double sse = 0;
    for (size_t i = 0; i < c->n; i++) {
        double e = c->y[i] - a - b * c->x[i];
        sse += e * e;
    }
    *a_out = a;
    *b_out = b;
    return sse;
}

static double cosine_at_rate(void *ctx, double w)
{
    double a, b;
    return cosine_sse(ctx, w, &a, &b);
}

/* The profile: the SSE at knee tau with the best rate (inner search
 * around w0, kept in c->w_best). */
static double cosine_profile(void *ctx, double tau)
{
    cosine_ctx *c = ctx;
    cosine_hold(c, tau);
    double sse;
    c->w_best = golden_min(cosine_at_rate, c, 0.3 * c->w0, 3 * c->w0, 40, &sse);
    return sse;
}

static int fit_cosine_all(const double *t_s, const double *y, size_t n, sync_hinge *fit,
                          core_error *err);

/* Long windows are block-averaged to <= 4000 points first: the nested
 * search costs O(n) per evaluation, and a smooth start loses nothing. */
static int fit_cosine(const double *t_s, const double *y, size_t n, sync_hinge *fit,
                      core_error *err)
{
    size_t block = (n + 3999) / 4000;
    if (block <= 1)
        return fit_cosine_all(t_s, y, n, fit, err);
    size_t m = n / block;
    double *tb = malloc(2 * m * sizeof *tb);
    if (!tb)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (hinge fit)");
    double *yb = tb + m;
    for (size_t i = 0; i < m; i++) {
        tb[i] = yb[i] = 0;
        for (size_t j = 0; j < block; j++) {
            tb[i] += t_s[i * block + j] / (double)block;
            yb[i] += y[i * block + j] / (double)block;
        }
    }
    int rc = fit_cosine_all(tb, yb, m, fit, err);
    free(tb);
    return rc;
}

static int fit_cosine_all(const double *t_s, const double *y, size_t n, sync_hinge *fit,
                          core_error *err)
{
    sync_hinge sm;
    if (fit_smooth(t_s, y, n, &sm, err))
        return -1;
    /* start from the series of 1 - cos: b w^2/2 x^2 - b w^4/24 x^4 */
    double span = t_s[n - 1] - sm.knee_s;
    double w0 = sm.b > 0 && sm.c < 0 ? sqrt(-12 * sm.c / sm.b) : 1.0 / span;
    cosine_ctx ctx = {.t = t_s, .y = y, .n = n, .w0 = w0};
    ctx.right = malloc(n * sizeof *ctx.right);
    ctx.d = malloc(n * sizeof *ctx.d);
    ctx.x = calloc(n, sizeof *ctx.x);
    if (!ctx.right || !ctx.d || !ctx.x) {
        free(ctx.right);
        free(ctx.d);
        free(ctx.x);
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory (hinge fit)");
    }
    for (size_t i = 0; i < n; i++)
        ctx.sy += y[i];
    /* Golden section over the knee of the profile SSE (rate re-fitted). */
    double lo = fmax(t_s[0], sm.knee_s - 0.3 * span), hi = sm.knee_s + 0.3 * span;
    double tau = golden_min(cosine_profile, &ctx, lo, hi, 45, NULL), a, b;
    cosine_profile(&ctx, tau);
    double w = ctx.w_best;
    double sse = cosine_sse(&ctx, w, &a, &b);
    free(ctx.right);
    free(ctx.d);
    free(ctx.x);
    if (!isfinite(sse))
        return core_error_set(err, CORE_EXIT_FAILURE, "hinge fit is degenerate (%zu samples)", n);
    fit->knee_s = tau;
    fit->floor = a;
    fit->b = b;
    fit->c = w;
    fit->shape = SYNC_HINGE_COSINE;
    fit->rms = sqrt(sse / (double)n);
    return 0;
}

int sync_hinge_fit(const double *t_s, const double *y, size_t n, sync_hinge_shape shape,
                   sync_hinge *fit, core_error *err)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(t_s[i]) || !isfinite(y[i]))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "hinge fit: sample %zu (t %g s, y %g) is not finite", i, t_s[i],
                                  y[i]);
    if (shape == SYNC_HINGE_COSINE && n >= 6)
        return fit_cosine(t_s, y, n, fit, err);
    if (n < 6)
        return core_error_set(err, CORE_EXIT_FAILURE, "hinge fit needs at least 6 samples, got %zu",
                              n);
    if (shape == SYNC_HINGE_LINE || shape == SYNC_HINGE_PARABOLA)
        return fit_power(t_s, y, n, shape == SYNC_HINGE_LINE ? 1 : 2, fit, err);
    if (shape == SYNC_HINGE_SMOOTH)
        return fit_smooth(t_s, y, n, fit, err);
    return core_error_set(err, CORE_EXIT_FAILURE, "hinge shape %d is not one of sync_hinge_shape",
                          (int)shape);
}
