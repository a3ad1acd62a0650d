/* beam_newton.c — the one place the beam models wire up KINSOL. */
#include "beam_internal.h"

#include <kinsol/kinsol.h>
#include <kinsol/kinsol_ls.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <string.h>

static int residual_adapter(N_Vector u, N_Vector fval, void *data)
{
    beam_newton *nw = data;
    return nw->f(N_VGetArrayPointer(u), N_VGetArrayPointer(fval), nw->user);
}

/* Failures are reported by the caller with its own context (time, load). */
static void silent(int code, const char *module, const char *function, char *msg, void *user)
{
    (void)code, (void)module, (void)function, (void)msg, (void)user;
}

int beam_newton_create(beam_newton *nw, size_t n, beam_residual_fn f, void *user,
                       int reuse_jacobian)
{
    memset(nw, 0, sizeof *nw);
    nw->n = n;
    nw->f = f;
    nw->user = user;
    nw->reuse = reuse_jacobian;
    SUNContext ctx;
    if (SUNContext_Create(NULL, &ctx))
        return -1;
    nw->ctx = ctx;
    N_Vector u = N_VNew_Serial((sunindextype)n, ctx);
    N_Vector su = N_VNew_Serial((sunindextype)n, ctx);
    N_Vector sf = N_VNew_Serial((sunindextype)n, ctx);
    nw->u = u, nw->scale_u = su, nw->scale_f = sf;
    if (!u || !su || !sf)
        return beam_newton_destroy(nw), -1;
    N_VConst(1.0, su);
    N_VConst(1.0, sf);
    N_VConst(0.0, u);
    SUNMatrix J = SUNDenseMatrix((sunindextype)n, (sunindextype)n, ctx);
    nw->J = J;
    SUNLinearSolver LS = J ? SUNLinSol_Dense(u, J, ctx) : NULL;
    nw->LS = LS;
    void *kmem = KINCreate(ctx);
    nw->kmem = kmem;
    if (!J || !LS || !kmem || KINInit(kmem, residual_adapter, u) ||
        KINSetLinearSolver(kmem, LS, J) || KINSetUserData(kmem, nw) ||
        KINSetErrHandlerFn(kmem, silent, NULL) || KINSetNumMaxIters(kmem, 60) ||
        KINSetScaledStepTol(kmem, 1e-15) || KINSetMaxSetupCalls(kmem, reuse_jacobian ? 10 : 1) ||
        KINSetNoInitSetup(kmem, SUNFALSE)) {
        beam_newton_destroy(nw);
        return -1;
    }
    return 0;
}

int beam_newton_solve(beam_newton *nw, double *z, double ftol)
{
    N_Vector u = nw->u;
    memcpy(N_VGetArrayPointer(u), z, nw->n * sizeof *z);
    KINSetFuncNormTol(nw->kmem, ftol);
    int flag = KINSol(nw->kmem, u, KIN_LINESEARCH, nw->scale_u, nw->scale_f);
    KINGetNumNonlinSolvIters(nw->kmem, &nw->iterations);
    long nfe = 0;
    KINGetNumFuncEvals(nw->kmem, &nfe);
    nw->evaluations = nfe;
    long jacobians = 0;
    KINGetNumJacEvals(nw->kmem, &jacobians);
    nw->have_jacobian |= jacobians > 0;
    /* Later solves reuse the Jacobian when asked to, until a failure forces
     * a fresh one. A solve that returned at its initial guess (a system at
     * rest) formed none: the next one must, or KINSOL would solve with a
     * matrix that was never set up (NaN steps). */
    KINSetNoInitSetup(nw->kmem,
                      (flag >= 0 && nw->reuse && nw->have_jacobian) ? SUNTRUE : SUNFALSE);
    if (flag < 0)
        return -1;
    memcpy(z, N_VGetArrayPointer(u), nw->n * sizeof *z);
    return 0;
}

void beam_newton_reset_jacobian(beam_newton *nw)
{
    KINSetNoInitSetup(nw->kmem, SUNFALSE);
}

void beam_newton_destroy(beam_newton *nw)
{
    if (nw->kmem) {
        void *k = nw->kmem;
        KINFree(&k);
    }
    if (nw->LS)
        SUNLinSolFree(nw->LS);
    if (nw->J)
        SUNMatDestroy(nw->J);
    if (nw->u)
        N_VDestroy(nw->u);
    if (nw->scale_u)
        N_VDestroy(nw->scale_u);
    if (nw->scale_f)
        N_VDestroy(nw->scale_f);
    if (nw->ctx) {
        SUNContext c = nw->ctx;
        SUNContext_Free(&c);
    }
    memset(nw, 0, sizeof *nw);
}
