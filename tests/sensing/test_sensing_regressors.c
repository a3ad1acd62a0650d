/* Every regressor recovers a known function; save -> load -> predict is
 * bit-identical; fits are deterministic. */
#include "check.h"
#include "sensing.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* A small deterministic generator (splitmix64) for the synthetic inputs. */
static uint64_t rng_state = 12345;
static double uniform(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return (double)((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}

/* The smooth nonlinear test function, 2 outputs of 3 inputs. */
static void smooth(const double *x, double *y)
{
    y[0] = sin(M_PI * x[0]) * cos(M_PI * x[1]) + 0.5 * x[2];
    y[1] = x[0] * x[0] - x[1] + exp(-x[2] * x[2]);
}

static double rmse(const double *a, const double *b, size_t n, size_t k, size_t o)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++)
        s += (a[i * k + o] - b[i * k + o]) * (a[i * k + o] - b[i * k + o]);
    return sqrt(s / (double)n);
}

/* RMSE of the trivial predictor: the test set's own mean (a lower bound of the
 * training-mean predictor's error). */
static double mean_rmse(const double *y, size_t n, size_t k, size_t o)
{
    double m = 0.0, s = 0.0;
    for (size_t i = 0; i < n; i++)
        m += y[i * k + o] / (double)n;
    for (size_t i = 0; i < n; i++)
        s += (y[i * k + o] - m) * (y[i * k + o] - m);
    return sqrt(s / (double)n);
}

static sensing_regressor *fit(sensing_algorithm a, const double *X, size_t n, size_t p,
                              const double *Y, size_t k)
{
    sensing_regressor_params prm;
    sensing_regressor_defaults(&prm, a);
    core_error err;
    core_error_clear(&err);
    sensing_regressor *r = sensing_regressor_create(&prm, &err);
    if (!r || sensing_regressor_fit(r, X, n, p, Y, k, &err)) {
        printf("FAIL fit %s: %s\n", sensing_algorithm_name(a), err.message);
        exit(1);
    }
    return r;
}

static void test_ols_exact(void)
{
    enum { N = 50, P = 2, K = 2 };
    double X[N * P], Y[N * K];
    for (int i = 0; i < N; i++) {
        X[i * P] = 10 * uniform() - 5;
        X[i * P + 1] = 4 * uniform();
        Y[i * K] = 2 * X[i * P] - 3 * X[i * P + 1] + 1;
        Y[i * K + 1] = 0.5 * X[i * P + 1] - 7;
    }
    sensing_regressor *r = fit(SENSING_OLS, X, N, P, Y, K);
    double q[3 * P] = {0, 0, 1, 1, -20, 30}, y[3 * K];
    core_error err;
    sensing_regressor_predict(r, q, 3, y, &err);
    check_near("ols y = 2x1 - 3x2 + 1 at (0,0)", y[0], 1.0, 1e-10);
    check_near("ols at (1,1)", y[2], 0.0, 1e-10);
    check_near("ols extrapolated to (-20,30)", y[4], -129.0, 1e-9);
    check_near("ols second output at (-20,30)", y[5], 8.0, 1e-9);
    sensing_regressor_destroy(r);
}

static void test_ridge_quadratic(void)
{
    enum { N = 400, P = 2, K = 1 };
    double X[N * P], Y[N], Xt[N * P], Yt[N], Yp[N];
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < P; j++) {
            X[i * P + j] = 2 * uniform() - 1;
            Xt[i * P + j] = 2 * uniform() - 1;
        }
        Y[i] = X[i * P] * X[i * P] - X[i * P] * X[i * P + 1] + 3;
        Yt[i] = Xt[i * P] * Xt[i * P] - Xt[i * P] * Xt[i * P + 1] + 3;
    }
    sensing_regressor *r = fit(SENSING_RIDGE, X, N, P, Y, K);
    core_error err;
    sensing_regressor_predict(r, Xt, N, Yp, &err);
    check_below("ridge (degree 2) recovers x1^2 - x1 x2 + 3: RMSE / trivial",
                rmse(Yp, Yt, N, 1, 0) / mean_rmse(Yt, N, 1, 0), 0.01);
    sensing_regressor_destroy(r);
}

/* Nonlinear: forest, boosting and knn against the trivial mean predictor;
 * then save -> load -> identical predictions, and a refit gives the same. */
static void test_nonlinear(sensing_algorithm a, double limit)
{
    enum { N = 2000, NT = 1000, P = 3, K = 2 };
    double *X = malloc(N * P * sizeof *X), *Y = malloc(N * K * sizeof *Y);
    double *Xt = malloc(NT * P * sizeof *Xt), *Yt = malloc(NT * K * sizeof *Yt);
    double *Yp = malloc(NT * K * sizeof *Yp), *Yl = malloc(NT * K * sizeof *Yl);
    rng_state = 777;
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < P; j++)
            X[i * P + j] = 2 * uniform() - 1;
        smooth(X + i * P, Y + i * K);
    }
    for (int i = 0; i < NT; i++) {
        for (int j = 0; j < P; j++)
            Xt[i * P + j] = 2 * uniform() - 1;
        smooth(Xt + i * P, Yt + i * K);
    }
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    sensing_regressor *r = fit(a, X, N, P, Y, K);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    printf("     %s fit: %.2f s\n", sensing_algorithm_name(a),
           (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec));
    core_error err;
    core_error_clear(&err);
    sensing_regressor_predict(r, Xt, NT, Yp, &err);
    char name[128];
    for (int o = 0; o < K; o++) {
        snprintf(name, sizeof name, "%s output %d: RMSE / trivial-mean RMSE",
                 sensing_algorithm_name(a), o);
        check_below(name, rmse(Yp, Yt, NT, K, o) / mean_rmse(Yt, NT, K, o), limit);
    }
    char path[256];
    snprintf(path, sizeof path, "/tmp/smalab_test_sensing_%d_%s", (int)getpid(),
             sensing_algorithm_name(a));
    check_true("save", sensing_regressor_save(r, path, &err) == 0);
    sensing_regressor *l = sensing_regressor_load(path, a, &err);
    check_true("load", l != NULL);
    if (l) {
        sensing_regressor_predict(l, Xt, NT, Yl, &err);
        snprintf(name, sizeof name, "%s save -> load -> predict bit-identical",
                 sensing_algorithm_name(a));
        check_true(name, memcmp(Yp, Yl, NT * K * sizeof *Yp) == 0);
    }
    sensing_regressor *again = fit(a, X, N, P, Y, K);
    sensing_regressor_predict(again, Xt, NT, Yl, &err);
    snprintf(name, sizeof name, "%s refit with the same seed is identical",
             sensing_algorithm_name(a));
    check_true(name, memcmp(Yp, Yl, NT * K * sizeof *Yp) == 0);
    unlink(path);
    sensing_regressor_destroy(again);
    sensing_regressor_destroy(l);
    sensing_regressor_destroy(r);
    free(X), free(Y), free(Xt), free(Yt), free(Yp), free(Yl);
}

static void test_linear_save_load(void)
{
    enum { N = 200, P = 3, K = 2 };
    double X[N * P], Y[N * K], Yp[N * K], Yl[N * K];
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < P; j++)
            X[i * P + j] = uniform();
        smooth(X + i * P, Y + i * K);
    }
    for (int a = SENSING_OLS; a <= SENSING_RIDGE; a++) {
        sensing_regressor *r = fit((sensing_algorithm)a, X, N, P, Y, K);
        core_error err;
        core_error_clear(&err);
        sensing_regressor_predict(r, X, N, Yp, &err);
        char path[256];
        snprintf(path, sizeof path, "/tmp/smalab_test_sensing_lin_%d", (int)getpid());
        sensing_regressor_save(r, path, &err);
        sensing_regressor *l = sensing_regressor_load(path, (sensing_algorithm)a, &err);
        check_true("linear load", l != NULL);
        if (l)
            sensing_regressor_predict(l, X, N, Yl, &err);
        check_true(a == SENSING_OLS ? "ols save -> load bit-identical"
                                    : "ridge save -> load bit-identical",
                   l && memcmp(Yp, Yl, sizeof Yp) == 0);
        unlink(path);
        sensing_regressor_destroy(l);
        sensing_regressor_destroy(r);
    }
}

int main(void)
{
    test_ols_exact();
    test_ridge_quadratic();
    test_linear_save_load();
    /* Limits with some margin over what was measured on these 2000 noise-free
     * rows (knn 0.16/0.11, forest 0.27/0.16, boosting 0.16/0.07 for the two
     * outputs); a fit that learned nothing is near 1. */
    test_nonlinear(SENSING_KNN, 0.2);
    test_nonlinear(SENSING_FOREST, 0.3);
    test_nonlinear(SENSING_BOOSTING, 0.2);
    return check_exit_status();
}
