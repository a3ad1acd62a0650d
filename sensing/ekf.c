/* The extended Kalman filter's two steps on small dense matrices (row-major):
 * the covariance prediction and the measurement update. The products are
 * CBLAS's (dgemm, dgemv, ddot), the innovation covariance is factored by
 * LAPACKE (Cholesky, dpotrf/dpotrs), and the updated covariance is in Joseph
 * form, so that it stays symmetric positive definite. */
#include "observer_internal.h"

#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <string.h>

/* C = alpha op(A) op(B) + beta C, row-major, op(A) n x k, op(B) k x m. */
static void gemm(int trans_a, int trans_b, size_t n, size_t m, size_t k, double alpha,
                 const double *A, const double *B, double beta, double *C)
{
    cblas_dgemm(CblasRowMajor, trans_a ? CblasTrans : CblasNoTrans,
                trans_b ? CblasTrans : CblasNoTrans, (int)n, (int)m, (int)k, alpha, A,
                trans_a ? (int)n : (int)k, B, trans_b ? (int)k : (int)m, beta, C, (int)m);
}

void sensing_ekf_predict(size_t n, const double *F, const double *Q, double *P)
{
    double FP[SENSING_EKF_MAX * SENSING_EKF_MAX];
    gemm(0, 0, n, n, n, 1.0, F, P, 0.0, FP);
    memcpy(P, Q, n * n * sizeof *P);
    gemm(0, 1, n, n, n, 1.0, FP, F, 1.0, P); /* F P F' + Q */
}

void sensing_ekf_project(size_t n, size_t m, const double *J, const double *P, double *C)
{
    double JP[SENSING_EKF_MAX * SENSING_EKF_MAX];
    gemm(0, 0, m, n, n, 1.0, J, P, 0.0, JP);
    gemm(0, 1, m, m, n, 1.0, JP, J, 0.0, C);
}

int sensing_ekf_update(size_t n, size_t m, double *x, double *P, const double *H,
                       const double *innovation, const double *R, double *nis)
{
    enum { N = SENSING_EKF_MAX };
    double HP[N * N], S[N * N], Kt[N * N], v[N];
    gemm(0, 0, m, n, n, 1.0, H, P, 0.0, HP); /* m x n */
    memcpy(S, R, m * m * sizeof *S);
    gemm(0, 1, m, m, n, 1.0, HP, H, 1.0, S); /* m x m: H P H' + R */
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, S, (lapack_int)m) != 0)
        return -1; /* S not positive definite */
    memcpy(Kt, HP, m * n * sizeof *Kt);
    memcpy(v, innovation, m * sizeof *v);
    /* K' = S^-1 H P (S symmetric), and S^-1 nu for the NIS */
    if (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, (lapack_int)n, S, (lapack_int)m, Kt,
                       (lapack_int)n) != 0 ||
        LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', (lapack_int)m, 1, S, (lapack_int)m, v, 1) != 0)
        return -1;
    if (nis)
        *nis = cblas_ddot((int)m, innovation, 1, v, 1);
    /* x += K nu = K'' nu */
    cblas_dgemv(CblasRowMajor, CblasTrans, (int)m, (int)n, 1.0, Kt, (int)n, innovation, 1, 1.0,
                x, 1);
    /* Joseph form: P = (I - K H) P (I - K H)' + K R K' */
    double A[N * N], AP[N * N], KR[N * N];
    memset(A, 0, n * n * sizeof *A);
    for (size_t i = 0; i < n; i++)
        A[i * n + i] = 1.0;
    gemm(1, 0, n, n, m, -1.0, Kt, H, 1.0, A);  /* I - K H */
    gemm(0, 0, n, n, n, 1.0, A, P, 0.0, AP);
    gemm(0, 1, n, n, n, 1.0, AP, A, 0.0, P);
    gemm(1, 0, n, m, m, 1.0, Kt, R, 0.0, KR);  /* K R (n x m) */
    gemm(0, 0, n, n, m, 1.0, KR, Kt, 1.0, P);  /* + K R K' */
    return 0;
}
