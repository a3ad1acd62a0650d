/* linear_solver.c — the one place where the linear actuator meets CVODE:
 * BDF with a dense direct solver, root-finding on the mode-independent
 * switching guards, a jump + CVodeReInit at each switch and at each
 * discontinuity of the drive, and a by-hand re-check of the rule after every
 * restart (CVODE does not report a sign change at its initial point). */
#include "model.h"

#include <cvode/cvode.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

enum { NY = 4 }; /* T, sigma, x, v */

typedef struct solver {
    const model_linear_params *p;
    const model_drive *drive;
    model_linear_state s; /* the discrete part (mode, xi0) is what rhs uses */
    double dead_band;
    core_error rhs_err;   /* the last physics failure seen by rhs/guards */
    long switches;
    double max_jump_xi_change;
    long steps_before; /* CVODE steps taken before the last CVodeReInit */
    SUNContext sunctx;
    N_Vector y;
    void *cvode;
    SUNMatrix A;
    SUNLinearSolver LS;
} solver;

static void unpack(const solver *S, N_Vector y, model_linear_state *st)
{
    const sunrealtype *Y = N_VGetArrayPointer(y);
    *st = S->s;
    st->sma.T_C = Y[0];
    st->sma.sigma_Pa = Y[1];
    st->x_m = Y[2];
    st->v_m_s = Y[3];
}

/* Returns 0, 1 for a physics failure a smaller step may avoid, -1 for a
 * drive current that is not finite (no step size helps). */
static int eval(solver *S, sunrealtype t, N_Vector y, model_sma_rates *r, double *dx, double *dv)
{
    model_linear_state st;
    unpack(S, y, &st);
    core_error_clear(&S->rhs_err);
    double I = model_drive_current(S->drive, t);
    if (!isfinite(I)) {
        core_error_set(&S->rhs_err, CORE_EXIT_FAILURE, "the drive current at t = %.9g s is %g",
                       (double)t, I);
        return -1;
    }
    if (model_linear_rates(S->p, &st, I, r, dx, dv, &S->rhs_err)) {
        core_error_prefix(&S->rhs_err, "at t = %.9g s", (double)t);
        return 1;
    }
    return 0;
}

/* CVODE's own messages would go to stderr; its failures are reported
 * through core_error with the time and the state instead. */
static void quiet(int code, const char *module, const char *function, char *msg, void *user)
{
    (void)code, (void)module, (void)function, (void)msg, (void)user;
}

/* Rate of the Baumgarte relaxation of sigma onto the algebraic law (3.1),
 * 1/s: (3.26a) is the time derivative of (3.1), so integrating it lets the
 * residual r = sigma - E(xi)(eps - eps_tr xi) drift by the global error
 * (measured: 0.9 MPa over one transformation at rtol 1e-6). Adding
 * -RELAX r to dsigma/dt leaves every exact solution unchanged (r = 0
 * there) and pulls the numerical one back within 1/RELAX s; 20/s sits
 * between the thermal (~1/s) and mechanical (~200 rad/s) time scales. */
static const double RELAX_PER_S = 20.0;

static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *user)
{
    solver *S = user;
    model_sma_rates r;
    double dx, dv;
    int rc = eval(S, t, y, &r, &dx, &dv);
    if (rc)
        return rc; /* 1: recoverable, CVODE retries with a smaller step */
    const sunrealtype *Y = N_VGetArrayPointer(y);
    double eps = Y[2] / S->p->l0_m;
    double resid = Y[1] - model_sma_stress(&S->p->sma, eps, r.xi);
    sunrealtype *D = N_VGetArrayPointer(ydot);
    D[0] = r.dT_dt;
    D[1] = r.dsigma_dt - RELAX_PER_S * resid;
    D[2] = dx;
    D[3] = dv;
    return 0;
}

/* Every sign the switching rule reads (model_sma_switch): g0 crosses 0
 * upward where AM->MA may become due, g1 downward where MA->AM may, and g2,
 * g3 where the rule's blocking conditions (guard_A > 0, guard_M < 0) end.
 * Without g2/g3 a switch whose block lifts last is missed: when the bias
 * mass rings, |dsigma/dt|/C dominates both guards, guard_M passes -delta
 * while guard_A is still positive, and the wire cools in the heating mode.
 * None depends on the mode (see model_sma_rates). */
enum { N_GUARDS = 4 };

/* Guards change at up to ~1e5 °C/s² while the bias mass rings and CVODE
 * places a root within ~1e-12 s: 1e-6 °C/s covers the placement and is
 * physically nil next to the 1e-3 °C/s dead band. */
static const double ROOT_NUDGE_C_PER_S = 1e-6;

static int guards(sunrealtype t, N_Vector y, sunrealtype *g, void *user)
{
    solver *S = user;
    model_sma_rates r;
    double dx, dv;
    if (eval(S, t, y, &r, &dx, &dv))
        return -1;
    g[0] = r.guard_A - S->dead_band;
    g[1] = r.guard_M + S->dead_band;
    g[2] = r.guard_A;
    g[3] = r.guard_M;
    return 0;
}

static int state_error(solver *S, double t, const char *what, core_error *err)
{
    model_linear_state st;
    unpack(S, S->y, &st);
    model_sma_state_update(&S->p->sma, &st.sma);
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "linear actuator: %s at t = %.9g s (T = %.6g C, sigma = %.6g MPa, "
                          "x = %.6g mm, v = %.6g mm/s, xi = %.6g, mode %s, xi0 = %.6g)%s%s",
                          what, t, st.sma.T_C, st.sma.sigma_Pa * 1e-6, st.x_m * 1e3,
                          st.v_m_s * 1e3, st.sma.xi, model_sma_mode_name(st.sma.mode),
                          st.sma.xi0, S->rhs_err.status ? ": " : "", S->rhs_err.message);
}

/* Applies the switching rule at (t, y) until no jump is due (the rule's
 * two conditions exclude each other, so this ends after one jump; the
 * bound is a guard). */
static int apply_rule(solver *S, sunrealtype t, double dead_band, double nudge, int *jumped,
                      core_error *err)
{
    *jumped = 0;
    for (int k = 0; k < 3; k++) {
        model_sma_rates r;
        double dx, dv;
        if (eval(S, t, S->y, &r, &dx, &dv))
            return state_error(S, t, "physics failure while testing the switch", err);
        /* At a root both guards move by `nudge` toward leaving the mode, so
         * that a guard CVODE located at (not yet past) zero reads as crossed. */
        double shift = S->s.sma.mode == MODEL_SMA_MA ? -nudge : nudge;
        model_sma_mode to = model_sma_switch(&S->p->sma, S->s.sma.mode, r.guard_A + shift,
                                             r.guard_M + shift, dead_band);
        if (to == S->s.sma.mode)
            return 0;
        model_linear_state st;
        unpack(S, S->y, &st);
        if (model_sma_state_update(&S->p->sma, &st.sma) || model_sma_jump(&S->p->sma, &st.sma, to))
            return state_error(S, t, "history jump (3.11)/(3.12) impossible", err);
        double xi_before = st.sma.xi;
        if (model_sma_state_update(&S->p->sma, &st.sma))
            return state_error(S, t, "phase fraction undefined after the jump", err);
        if (fabs(st.sma.xi - xi_before) > S->max_jump_xi_change)
            S->max_jump_xi_change = fabs(st.sma.xi - xi_before);
        S->s.sma = st.sma;
        S->switches++;
        *jumped = 1;
    }
    return 0;
}

/* CVodeReInit resets CVODE's counters: keep the running total. */
static int restart(solver *S, sunrealtype t)
{
    long steps = 0;
    CVodeGetNumSteps(S->cvode, &steps);
    S->steps_before += steps;
    return CVodeReInit(S->cvode, t, S->y);
}

static void solver_free(solver *S)
{
    if (S->cvode)
        CVodeFree(&S->cvode);
    if (S->LS)
        SUNLinSolFree(S->LS);
    if (S->A)
        SUNMatDestroy(S->A);
    if (S->y)
        N_VDestroy(S->y);
    if (S->sunctx)
        SUNContext_Free(&S->sunctx);
}

static int solver_setup(solver *S, double t0, const model_linear_options *o, core_error *err)
{
    if (SUNContext_Create(NULL, &S->sunctx))
        return core_error_set(err, CORE_EXIT_FAILURE, "linear actuator: SUNContext_Create failed");
    S->y = N_VNew_Serial(NY, S->sunctx);
    N_Vector atol = N_VNew_Serial(NY, S->sunctx);
    S->cvode = CVodeCreate(CV_BDF, S->sunctx);
    S->A = SUNDenseMatrix(NY, NY, S->sunctx);
    if (!S->y || !atol || !S->cvode || !S->A)
        goto fail;
    S->LS = SUNLinSol_Dense(S->y, S->A, S->sunctx);
    sunrealtype *Y = N_VGetArrayPointer(S->y), *AT = N_VGetArrayPointer(atol);
    Y[0] = S->s.sma.T_C;
    Y[1] = S->s.sma.sigma_Pa;
    Y[2] = S->s.x_m;
    Y[3] = S->s.v_m_s;
    /* BDF order <= 2: BDF3-5 are not A-stable, and the bias mass rings at
     * ~200 rad/s with zeta ~ 0.004 (spec §3.4) with nanometre amplitudes
     * after every transformation; at orders 3-5 CVODE must resolve that
     * ringing (and every dsigma/dt sign change it causes becomes a mode
     * switch), BDF2 damps it. Measured on the 100 s trapezoid
     * (bench_linear): 1 switch instead of 75, 5145 steps instead of 6510,
     * 0.1 um RMS strain difference from RK4 at dt = 1e-4 s. */
    /* Absolute tolerances scaled to each state's range: 100 C, 100 MPa,
     * the full stroke eps_tr l0, and the velocity of a 1 mm oscillation of
     * the bias mass (omega ~ 200 rad/s). */
    double stroke = S->p->sma.mat.eps_tr * S->p->l0_m;
    AT[0] = o->rtol * 100.0;
    AT[1] = o->rtol * 1e8;
    AT[2] = o->rtol * stroke;
    AT[3] = o->rtol * 0.2;
    if (!S->LS || CVodeInit(S->cvode, rhs, t0, S->y) || CVodeSVtolerances(S->cvode, o->rtol, atol)
        || CVodeSetUserData(S->cvode, S) || CVodeSetLinearSolver(S->cvode, S->LS, S->A)
        || CVodeRootInit(S->cvode, N_GUARDS, guards) || CVodeSetMaxNumSteps(S->cvode, o->max_steps)
        || CVodeSetMaxErrTestFails(S->cvode, 20) || CVodeSetMaxConvFails(S->cvode, 20)
        || CVodeSetMaxOrd(S->cvode, 2) || CVodeSetErrHandlerFn(S->cvode, quiet, NULL))
        goto fail;
    N_VDestroy(atol);
    return 0;
fail:
    if (atol)
        N_VDestroy(atol);
    return core_error_set(err, CORE_EXIT_FAILURE, "linear actuator: CVODE setup failed");
}

static int record(solver *S, model_linear_result *res, size_t i, double t, core_error *err)
{
    model_linear_state st;
    unpack(S, S->y, &st);
    if (model_sma_state_update(&S->p->sma, &st.sma))
        return state_error(S, t, "phase fraction undefined", err);
    double eps = st.x_m / S->p->l0_m;
    if (!(isfinite(eps) && isfinite(st.sma.T_C) && isfinite(st.sma.sigma_Pa)))
        return state_error(S, t, "non-finite state", err);
    res->strain[i] = eps;
    model_sma_trace *tr = res->sma;
    tr->time_s[i] = t;
    tr->temperature_C[i] = st.sma.T_C;
    tr->stress_Pa[i] = st.sma.sigma_Pa;
    tr->xi[i] = st.sma.xi;
    tr->mode[i] = st.sma.mode;
    double resid = fabs(st.sma.sigma_Pa - model_sma_stress(&S->p->sma, eps, st.sma.xi));
    if (resid > res->max_stress_residual_Pa)
        res->max_stress_residual_Pa = resid;
    return 0;
}

void model_linear_options_default(model_linear_options *o)
{
    o->rtol = 1e-6;
    o->dead_band = 1e-3;
    o->t0_s = NAN;
    o->T0_C = NAN;
    o->max_steps = 100000L;
}

/* Integrates from S->y at t to `target` (an output time), restarting at
 * drive discontinuities and mode switches. */
static int advance(solver *S, sunrealtype *t, double target, double t_final, const double *bp,
                   size_t nbp, core_error *err)
{
    while (*t < target) {
        /* A stop time is always set (SUNDIALS 6.4 cannot clear one): the
         * next discontinuity of the drive, else the last output time. */
        double stop = t_final;
        int at_breakpoint = 0;
        for (size_t k = 0; k < nbp; k++)
            if (bp[k] > *t) {
                at_breakpoint = bp[k] < t_final;
                stop = at_breakpoint ? bp[k] : t_final;
                break;
            }
        double goal = stop < target ? stop : target;
        CVodeSetStopTime(S->cvode, stop);
        sunrealtype tret = *t;
        int flag = CVode(S->cvode, goal, S->y, &tret, CV_NORMAL);
        if (flag < 0) {
            char what[160];
            char *name = CVodeGetReturnFlagName(flag); /* malloc'd by SUNDIALS */
            snprintf(what, sizeof what, "CVODE failed (%s)", name ? name : "?");
            free(name);
            return state_error(S, tret, what, err);
        }
        *t = tret;
        int at_root = flag == CV_ROOT_RETURN, restart_here = at_breakpoint && tret >= stop;
        if (!at_root && !restart_here)
            continue;
        /* The rule is tested by hand at every restart point: at a drive
         * discontinuity the guards jump without crossing zero, which no
         * root-finding reports. At a root CVODE returns the point just past
         * the crossing; the tiny reduction keeps an exact zero from being
         * missed. */
        int jumped;
        double band = at_root ? S->dead_band * (1.0 - 1e-9) : S->dead_band;
        if (apply_rule(S, tret, band, at_root ? ROOT_NUDGE_C_PER_S : 0.0, &jumped, err))
            return -1;
        if ((jumped || restart_here) && restart(S, tret))
            return state_error(S, tret, "CVodeReInit failed", err);
    }
    return 0;
}

int model_linear_simulate(const model_linear_params *p, const model_drive *drive,
                          const double *times_s, size_t n, const model_linear_options *options,
                          model_linear_result **out, core_error *err)
{
    model_linear_options o;
    if (options)
        o = *options;
    else
        model_linear_options_default(&o);
    *out = NULL;
    if (n == 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "linear actuator: no output times");
    for (size_t i = 0; i < n; i++)
        if (!isfinite(times_s[i]) || (i && !(times_s[i] > times_s[i - 1])))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "linear actuator: output time %zu (%g s) is not finite and "
                                  "strictly increasing", i, times_s[i]);
    double t0 = isfinite(o.t0_s) ? o.t0_s : times_s[0];
    if (t0 > times_s[0])
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "linear actuator: start %g s is after the first output time %g s",
                              t0, times_s[0]);
    double T0 = isfinite(o.T0_C) ? o.T0_C : p->sma.ambient_C;

    solver S;
    memset(&S, 0, sizeof S);
    S.p = p;
    S.drive = drive;
    S.dead_band = o.dead_band;
    if (model_linear_initial(p, T0, &S.s, err))
        return -1;
    model_linear_result *res = calloc(1, sizeof *res);
    if (!res || !(res->strain = calloc(n, sizeof(double))) || !(res->sma = model_sma_trace_create(n))) {
        model_linear_result_destroy(res);
        return core_error_set(err, CORE_EXIT_FAILURE, "linear actuator: out of memory");
    }
    res->n = n;
    double bp[8];
    size_t nbp = model_drive_breakpoints(drive, bp, 8);
    if (nbp > 8)
        nbp = 8;

    int rc = solver_setup(&S, t0, &o, err);
    sunrealtype t = t0;
    int jumped;
    if (!rc)
        rc = apply_rule(&S, t, o.dead_band, 0.0, &jumped, err);
    if (!rc && jumped && restart(&S, t))
        rc = state_error(&S, t, "CVodeReInit failed", err);
    for (size_t i = 0; !rc && i < n; i++) {
        rc = advance(&S, &t, times_s[i], times_s[n - 1], bp, nbp, err);
        if (!rc)
            rc = record(&S, res, i, t, err);
    }
    long steps = 0;
    if (S.cvode)
        CVodeGetNumSteps(S.cvode, &steps);
    res->cvode_steps = S.steps_before + steps;
    res->mode_switches = S.switches;
    res->max_jump_xi_change = S.max_jump_xi_change;
    solver_free(&S);
    if (rc) {
        model_linear_result_destroy(res);
        return -1;
    }
    *out = res;
    return 0;
}
