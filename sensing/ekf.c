/* The extended Kalman filter's two steps on small dense matrices (row-major):
 * the covariance prediction and the measurement update, with the innovation
 * covariance factored by LAPACKE (Cholesky, dpotrf/dpotrs) and the updated
 * covariance in Joseph form, so that it stays symmetric positive definite. */
#include "observer_internal.h"

#include <lapacke.h>
#include <math.h>
#include <string.h>

/* C = A B (n x k times k x m). */
static void mat_mul(const double *A, const double *B, size_t n, size_t k, size_t m, double *C)
{
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < m; j++) {
            double s = 0.0;
            for (size_t l = 0; l < k; l++)
                s += A[i * k + l] * B[l * m + j];
            C[i * m + j] = s;
        }
}

/* C = A B' (n x k times (m x k)'). */
static void mat_mul_t(const double *A, const double *B, size_t n, size_t k, size_t m, double *C)
{
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < m; j++) {
            double s = 0.0;
            for (size_t l = 0; l < k; l++)
                s += A[i * k + l] * B[j * k + l];
            C[i * m + j] = s;
        }
}

void sensing_ekf_predict(size_t n, const double *F, const double *Q, double *P)
{
    double FP[SENSING_EKF_MAX * SENSING_EKF_MAX];
    mat_mul(F, P, n, n, n, FP);
    mat_mul_t(FP, F, n, n, n, P);
    for (size_t i = 0; i < n * n; i++)
        P[i] += Q[i];
}

void sensing_ekf_project(size_t n, size_t m, const double *J, const double *P, double *C)
{
    double JP[SENSING_EKF_MAX * SENSING_EKF_MAX];
    mat_mul(J, P, m, n, n, JP);
    mat_mul_t(JP, J, m, n, m, C);
}

int sensing_ekf_update(size_t n, size_t m, double *x, double *P, const double *H,
                       const double *innovation, const double *R, double *nis)
{
    enum { N = SENSING_EKF_MAX };
    double HP[N * N], S[N * N], Kt[N * N], v[N];
    mat_mul(H, P, m, n, n, HP);     /* m x n */
    mat_mul_t(HP, H, m, n, m, S);   /* m x m: H P H' */
    for (size_t i = 0; i < m * m; i++)
        S[i] += R[i];
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, S, (lapack_int)m) != 0)
        return -1; /* S not positive definite */
    memcpy(Kt, HP, m * n * sizeof *Kt);
    memcpy(v, innovation, m * sizeof *v);
    /* K' = S^-1 H P (S symmetric), and S^-1 nu for the NIS */
    if (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, (lapack_int)n, S, (lapack_int)m, Kt,
                       (lapack_int)n) != 0 ||
        LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, 1, S, (lapack_int)m, v, 1) != 0)
        return -1;
    double q = 0.0;
    for (size_t i = 0; i < m; i++)
        q += innovation[i] * v[i];
    if (nis)
        *nis = q;
    for (size_t i = 0; i < n; i++) /* x += K nu */
        for (size_t j = 0; j < m; j++)
            x[i] += Kt[j * n + i] * innovation[j];
    /* Joseph form: P = (I - K H) P (I - K H)' + K R K' */
    double A[N * N], AP[N * N], KR[N * N];
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double s = 0.0;
            for (size_t l = 0; l < m; l++)
                s += Kt[l * n + i] * H[l * n + j];
            A[i * n + j] = (i == j) - s;
        }
    mat_mul(A, P, n, n, n, AP);
    mat_mul_t(AP, A, n, n, n, P);
    for (size_t i = 0; i < n; i++) /* K R (n x m) */
        for (size_t j = 0; j < m; j++) {
            double s = 0.0;
            for (size_t l = 0; l < m; l++)
                s += Kt[l * n + i] * R[l * m + j];
            KR[i * m + j] = s;
        }
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double s = 0.0;
            for (size_t l = 0; l < m; l++)
                s += KR[i * m + l] * Kt[l * n + j];
            P[i * n + j] += s;
        }
    return 0;
}
