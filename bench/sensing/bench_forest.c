/* bench_forest — the random forest (100 trees) on 10^5 rows x 12 features:
 * training time on the two cores, prediction rate, held-out RMSE of smalab's
 * default forest (hist, 32 bins, 5 rows per leaf); with --exact also the
 * forest that maps scikit-learn's defaults one to one (exact splits, 1 row
 * per leaf); and, where python3 can import scikit-learn, its
 * RandomForestRegressor on the same data (defaults, and min_samples_leaf=5),
 * side by side. Goals (issue 9): training <= 5 s, prediction >= 1e5 rows/s,
 * RMSE within 5 % of scikit-learn's. Usage: bench_forest [ROWS] [--exact]
 *
 * OpenMP threads spin while they wait; on two cores shared with other jobs
 * that made XGBoost 10-20x slower than one thread, so the bench re-executes
 * itself with OMP_WAIT_POLICY=PASSIVE unless the variable is already set
 * (libgomp reads it when it loads, before main). */
#include "sensing.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

enum { P = 12, N_TEST = 20000 };

static uint64_t rng = 2026;
static double uniform(void)
{
    uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return (double)((z ^ (z >> 31)) >> 11) / 9007199254740992.0;
}

/* Friedman #1 on the first 5 features, a smooth term on two more, 5 pure
 * noise features, and Gaussian noise of sigma 1 (Box-Muller). */
static double target(const double *x)
{
    return 10 * sin(M_PI * x[0] * x[1]) + 20 * (x[2] - 0.5) * (x[2] - 0.5) + 10 * x[3] +
           5 * x[4] + 3 * cos(2 * M_PI * x[5]) * x[6];
}

static void make_rows(double *X, double *y, size_t n, int noisy)
{
    for (size_t i = 0; i < n; i++) {
        for (int j = 0; j < P; j++)
            X[i * P + j] = uniform();
        double u1 = uniform() + 1e-12, u2 = uniform();
        y[i] = target(X + i * P) + (noisy ? sqrt(-2 * log(u1)) * cos(2 * M_PI * u2) : 0.0);
    }
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double rmse(const double *a, const double *b, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s / (double)n);
}

typedef struct result {
    double train_s, predict_rows_s, rmse;
} result;

static int run_forest(const sensing_regressor_params *p, const double *X, const double *y,
                      size_t n, const double *Xt, const double *yt, result *r)
{
    core_error err;
    core_error_clear(&err);
    sensing_regressor *f = sensing_regressor_create(p, &err);
    double t0 = now_s();
    if (!f || sensing_regressor_fit(f, X, n, P, y, 1, &err)) {
        fprintf(stderr, "bench_forest: %s\n", err.message);
        return -1;
    }
    r->train_s = now_s() - t0;
    double *pred = malloc(n * sizeof *pred);
    t0 = now_s();
    sensing_regressor_predict(f, X, n, pred, &err); /* throughput on n rows */
    r->predict_rows_s = (double)n / (now_s() - t0);
    sensing_regressor_predict(f, Xt, N_TEST, pred, &err);
    r->rmse = rmse(pred, yt, N_TEST);
    free(pred);
    sensing_regressor_destroy(f);
    return 0;
}

static int write_csv(const char *path, const double *X, const double *y, size_t n)
{
    FILE *fp = fopen(path, "w");
    if (!fp)
        return -1;
    for (size_t i = 0; i < n; i++) {
        for (int j = 0; j < P; j++)
            fprintf(fp, "%.17g,", X[i * P + j]);
        fprintf(fp, "%.17g\n", y[i]);
    }
    return fclose(fp);
}

/* scikit-learn's defaults (100 trees, bootstrap, full depth, all features),
 * two jobs, on the same rows, with min_samples_leaf 1 (its default) and 5
 * (smalab's); prints "train_s predict_rows_s rmse" for each. */
static const char *SKLEARN_SCRIPT =
    "import sys, time, numpy as np\n"
    "from sklearn.ensemble import RandomForestRegressor\n"
    "tr = np.loadtxt(sys.argv[1], delimiter=','); te = np.loadtxt(sys.argv[2], delimiter=',')\n"
    "for leaf in (1, 5):\n"
    "    m = RandomForestRegressor(n_estimators=100, min_samples_leaf=leaf, n_jobs=2,\n"
    "                              random_state=1)\n"
    "    t = time.perf_counter(); m.fit(tr[:, :-1], tr[:, -1]); ts = time.perf_counter() - t\n"
    "    t = time.perf_counter(); m.predict(tr[:, :-1]); tp = time.perf_counter() - t\n"
    "    p = m.predict(te[:, :-1])\n"
    "    print(ts, len(tr) / tp, float(np.sqrt(np.mean((p - te[:, -1]) ** 2))), flush=True)\n";

static int run_sklearn(const double *X, const double *y, size_t n, const double *Xt,
                       const double *yt, result r[2])
{
    /* The first python3 on PATH may not be Debian's (pyenv); try both. */
    static const char *const PYTHONS[] = {"python3", "/usr/bin/python3"};
    const char *python = NULL;
    for (int i = 0; i < 2 && !python; i++) {
        char probe[128];
        snprintf(probe, sizeof probe, "%s -c 'import sklearn' 2>/dev/null", PYTHONS[i]);
        if (system(probe) == 0)
            python = PYTHONS[i];
    }
    if (!python)
        return 1;
    char dir[] = "/tmp/bench_forest_XXXXXX";
    if (!mkdtemp(dir))
        return -1;
    char tr[64], te[64], py[64], cmd[300];
    snprintf(tr, sizeof tr, "%s/train.csv", dir);
    snprintf(te, sizeof te, "%s/test.csv", dir);
    snprintf(py, sizeof py, "%s/rf.py", dir);
    FILE *fp = fopen(py, "w");
    if (!fp || write_csv(tr, X, y, n) || write_csv(te, Xt, yt, N_TEST))
        return -1;
    fputs(SKLEARN_SCRIPT, fp);
    fclose(fp);
    snprintf(cmd, sizeof cmd, "%s %s %s %s", python, py, tr, te);
    FILE *out = popen(cmd, "r");
    int ok = out != NULL;
    for (int i = 0; i < 2 && ok; i++)
        ok = fscanf(out, "%lf %lf %lf", &r[i].train_s, &r[i].predict_rows_s, &r[i].rmse) == 3;
    if (out)
        pclose(out);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        fprintf(stderr, "bench_forest: could not remove %s\n", dir);
    return ok ? 0 : -1;
}

static void print_row(const char *name, const result *r)
{
    printf("%-34s %10.2f %16.0f %10.4f\n", name, r->train_s, r->predict_rows_s, r->rmse);
}

int main(int argc, char **argv)
{
    if (!getenv("OMP_WAIT_POLICY")) {
        setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
        execv("/proc/self/exe", argv);
    }
    int with_exact = argc > 2 && !strcmp(argv[2], "--exact");
    size_t n = argc > 1 ? (size_t)atol(argv[1]) : 100000;
    double *X = malloc(n * P * sizeof *X), *y = malloc(n * sizeof *y);
    double *Xt = malloc(N_TEST * P * sizeof *Xt), *yt = malloc(N_TEST * sizeof *yt);
    make_rows(X, y, n, 1);
    make_rows(Xt, yt, N_TEST, 0); /* noise-free test targets: RMSE = model error */
    printf("bench_forest: %zu rows x %d features, test %d rows, 100 trees, 2 threads, "
           "OMP_WAIT_POLICY=%s\n", n, P, N_TEST, getenv("OMP_WAIT_POLICY"));
    sensing_regressor_params def, exact;
    sensing_regressor_defaults(&def, SENSING_FOREST);
    exact = def;
    exact.min_child_weight = 1.0;
    snprintf(exact.tree_method, sizeof exact.tree_method, "exact");
    result ours, ours_exact, sk[2];
    if (run_forest(&def, X, y, n, Xt, yt, &ours) ||
        (with_exact && run_forest(&exact, X, y, n, Xt, yt, &ours_exact)))
        return 1;
    printf("%-34s %10s %16s %10s\n", "forest", "train s", "predict rows/s", "test RMSE");
    print_row("smalab (hist 32 bins, leaf 5)", &ours);
    if (with_exact)
        print_row("smalab (exact, leaf 1)", &ours_exact);
    int sk_rc = run_sklearn(X, y, n, Xt, yt, sk);
    if (sk_rc == 0) {
        print_row("scikit-learn RF (defaults)", &sk[0]);
        print_row("scikit-learn RF (min_samples_leaf 5)", &sk[1]);
        printf("ratios (smalab / sklearn defaults): train time %.2f, predict rate %.2f, RMSE %.3f "
               "(goal <= 1.05: %s)\n",
               ours.train_s / sk[0].train_s, ours.predict_rows_s / sk[0].predict_rows_s,
               ours.rmse / sk[0].rmse, ours.rmse <= 1.05 * sk[0].rmse ? "met" : "NOT met");
        printf("ratios (smalab / sklearn leaf 5): train time %.2f, predict rate %.2f, RMSE %.3f\n",
               ours.train_s / sk[1].train_s, ours.predict_rows_s / sk[1].predict_rows_s,
               ours.rmse / sk[1].rmse);
        if (with_exact)
            printf("ratios (smalab exact / sklearn defaults): train time %.2f, RMSE %.3f\n",
                   ours_exact.train_s / sk[0].train_s, ours_exact.rmse / sk[0].rmse);
    } else {
        printf("scikit-learn: %s\n", sk_rc > 0 ? "not importable (python3-sklearn not installed)"
                                              : "run failed");
    }
    printf("goals: train <= 5 s (%s), predict >= 1e5 rows/s (%s)\n",
           ours.train_s <= 5.0 ? "met" : "NOT met", ours.predict_rows_s >= 1e5 ? "met" : "NOT met");
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("peak memory: %.1f MB\n", (double)ru.ru_maxrss / 1024.0);
    free(X), free(y), free(Xt), free(yt);
    return 0;
}
