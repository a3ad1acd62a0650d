/* The hybrid model's linear calibration (sensing/calibration.c) against data
 * whose tip residual is an exact linear function of the model's state: the
 * least squares must give the tracked tip back on rows it was not fitted on
 * (to the ridge's 1e-4 shrinkage), whatever the order of the features; and
 * without physics it must change nothing. */
#include "check.h"
#include "model_internal.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static uint64_t state = 7;
static double uniform(double lo, double hi)
{
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * (double)(state >> 11) / 9007199254740992.0;
}

/* Features in an order unlike the calibration's own. */
static char NAMES[5][NAME_SIZE] = {"model:temperature_C", "model:tip_y_mm",
                                   "model:martensite_fraction", "model:tip_x_mm",
                                   "model:tip_angle_deg"};
/* residual_o = A[o] + sum_c B[o][c] x_c in the feature order above */
static const double A[3] = {1.5, -4.0, 2.0};
static const double B[3][5] = {{0.01, -0.05, 3.0, -0.02, 0.01},
                               {-0.03, -0.3, 10.0, 0.04, 0.02},
                               {0.02, -0.1, 5.0, 0.0, -0.25}};

static void fill(double *X, double *tip, size_t n)
{
    for (size_t r = 0; r < n; r++) {
        double *x = X + r * 5;
        x[0] = uniform(21, 120), x[1] = uniform(0, 60), x[2] = uniform(0.6, 1.0);
        x[3] = uniform(70, 100), x[4] = uniform(0, 80);
        const double model_tip[3] = {x[3], x[1], x[4]};
        for (int o = 0; o < 3; o++) {
            double s = A[o];
            for (int c = 0; c < 5; c++)
                s += B[o][c] * x[c];
            tip[r * 3 + o] = model_tip[o] + s;
        }
    }
}

int main(void)
{
    enum { N = 400, N_TEST = 100 };
    static double X[N * 5], tip[N * 3], Xt[N_TEST * 5], tipt[N_TEST * 3];
    fill(X, tip, N);
    fill(Xt, tipt, N_TEST);
    sensing_model m;
    memset(&m, 0, sizeof m);
    m.physics = 1;
    m.has_angle = 1;
    m.n_features = 5;
    m.features = NAMES;
    dataset d;
    memset(&d, 0, sizeof d);
    d.n = N, d.n_features = 5, d.X = X, d.tip = tip;
    size_t rows[N];
    for (size_t r = 0; r < N; r++)
        rows[r] = r;
    core_error err;
    core_error_clear(&err);
    check_true("physics columns found", sensing_model_find_physics(&m, &err) == 0);
    check_true("calibration fitted", sensing_calibration_fit(&m, &d, rows, N, &err) == 0);
    check_true("five calibration features", m.n_calib == 5);
    double worst = 0.0;
    for (size_t r = 0; r < N_TEST; r++) {
        double y[3] = {0.0, 0.0, 0.0};
        sensing_model_restore_tip(&m, Xt + r * 5, y);
        for (int o = 0; o < 3; o++)
            worst = fmax(worst, fabs(y[o] - tipt[r * 3 + o]));
    }
    /* the residuals span ~20 mm; the ridge shrinks the slopes by ~1e-4 */
    check_below("calibrated model tip vs the exact linear truth, unseen rows (mm, deg)", worst,
                0.01);
    sensing_model plain = m;
    plain.physics = 0;
    plain.n_calib = 0;
    check_true("without physics: fit is a no-op",
               sensing_calibration_fit(&plain, &d, rows, N, &err) == 0 && plain.n_calib == 0);
    double y[3] = {1.0, 2.0, 3.0};
    sensing_model_restore_tip(&plain, Xt, y);
    check_true("without physics: the tip is left alone", y[0] == 1.0 && y[1] == 2.0 && y[2] == 3.0);
    return check_exit_status();
}
