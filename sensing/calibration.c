/* The hybrid model's linear calibration of the physics (issue 16): before the
 * regressor, the tip residual (tracked - model) is fitted by least squares
 * to a few of the model's own state variables,
 *   tip ~ model tip + c0 + sum_j c_j z_j,  z_j = (x_j - mean_j) / scale_j,
 * and the regressor learns only what that leaves. An actuator as built
 * differs from the nominal model mostly by gains (a wire heated less moves
 * less: the residual grows with the model's deflection) and a rest offset
 * (the fabrication bend). Trees are piecewise constant and cannot extend a
 * gain beyond the states they were trained on, so a held-out waveform's
 * extremes were under-corrected; the linear part carries the gain there. */
#include "model_internal.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The model's tip, temperature and martensite fraction: the state that sets
 * the deflection (the stress follows from them). */
static const char *const CALIBRATION_FEATURES[] = {
    "model:tip_x_mm", "model:tip_y_mm", "model:tip_angle_deg", "model:temperature_C",
    "model:martensite_fraction",
};
enum { N_CALIBRATION = sizeof CALIBRATION_FEATURES / sizeof CALIBRATION_FEATURES[0] };

/* Ridge penalty on the standardised terms, relative to the rows: only to keep
 * nearly collinear states (tip x, y and angle) from cancelling gains. */
static const double CALIBRATION_RIDGE = 1e-4;

int sensing_calibration_columns(sensing_model *m, core_error *err)
{
    m->n_calib = N_CALIBRATION;
    for (size_t c = 0; c < N_CALIBRATION; c++) {
        m->calib_col[c] = -1;
        for (size_t i = 0; i < m->n_features; i++)
            if (!strcmp(m->features[i], CALIBRATION_FEATURES[c]))
                m->calib_col[c] = (long)i;
        if (m->calib_col[c] < 0)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "sensing: the calibration needs the feature %s",
                                  CALIBRATION_FEATURES[c]);
    }
    return 0;
}

const char *sensing_calibration_feature(size_t c) { return CALIBRATION_FEATURES[c]; }

void sensing_calibration_apply(const sensing_model *m, const double *x, double *y)
{
    size_t n_tip = 2 + (size_t)m->has_angle;
    for (size_t o = 0; o < n_tip; o++) {
        double s = m->calib_coef[o];
        for (size_t c = 0; c < m->n_calib; c++)
            s += m->calib_coef[(1 + c) * 3 + o] * (x[m->calib_col[c]] - m->calib_mean[c]) /
                 m->calib_scale[c];
        y[o] += s;
    }
}

int sensing_calibration_fit(sensing_model *m, const dataset *d, const size_t *rows, size_t n,
                            core_error *err)
{
    memset(m->calib_coef, 0, sizeof m->calib_coef);
    if (!m->physics || m->reg_first)
        return 0; /* a fitted physics: its linear extrapolation did more harm than good */
    if (sensing_calibration_columns(m, err))
        return -1;
    size_t K = m->n_calib, q = 1 + K, n_tip = 2 + (size_t)m->has_angle, p = d->n_features;
    for (size_t c = 0; c < K; c++) {
        double s = 0.0, s2 = 0.0;
        for (size_t a = 0; a < n; a++) {
            double v = d->X[rows[a] * p + (size_t)m->calib_col[c]];
            s += v, s2 += v * v;
        }
        m->calib_mean[c] = s / (double)n;
        double var = s2 / (double)n - m->calib_mean[c] * m->calib_mean[c];
        m->calib_scale[c] = var > 1e-24 ? sqrt(var) : 1.0;
    }
    /* Rows [1, z] with targets tip - model tip, then sqrt(lambda) I on the
     * slopes (the intercept is not penalised). */
    size_t rows_ls = n + K;
    double *A = calloc(rows_ls * q, sizeof *A), *B = calloc(rows_ls * n_tip, sizeof *B);
    if (!A || !B) {
        free(A), free(B);
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
    }
    for (size_t a = 0; a < n; a++) {
        const double *x = d->X + rows[a] * p;
        A[a * q] = 1.0;
        for (size_t c = 0; c < K; c++)
            A[a * q + 1 + c] = (x[m->calib_col[c]] - m->calib_mean[c]) / m->calib_scale[c];
        for (size_t o = 0; o < n_tip; o++)
            B[a * n_tip + o] = d->tip[rows[a] * 3 + o] - x[m->phys_col[o]];
    }
    double ridge = sqrt(CALIBRATION_RIDGE * (double)n);
    for (size_t c = 0; c < K; c++)
        A[(n + c) * q + 1 + c] = ridge;
    lapack_int info = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', (lapack_int)rows_ls, (lapack_int)q,
                                    (lapack_int)n_tip, A, (lapack_int)q, B, (lapack_int)n_tip);
    if (info == 0)
        for (size_t j = 0; j < q; j++)
            for (size_t o = 0; o < n_tip; o++)
                m->calib_coef[j * 3 + o] = B[j * n_tip + o];
    free(A), free(B);
    if (info != 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "sensing: calibration least squares "
                              "failed (LAPACKE_dgels %d)", (int)info);
    return 0;
}
