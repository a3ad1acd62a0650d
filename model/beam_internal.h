/* beam_internal.h — helpers shared by the beam files of model/ (beam_*.c,
 * cosserat_*.c, unimorph_*.c). Not part of the stage's public interface:
 * no other stage includes this header. */
#ifndef SMALAB_MODEL_BEAM_INTERNAL_H
#define SMALAB_MODEL_BEAM_INTERNAL_H

#include <stddef.h>

/* A residual r(z) of n unknowns; returns 0 on success, > 0 for a
 * recoverable failure (KINSOL shortens the step), < 0 to abort. */
typedef int (*beam_residual_fn)(const double *z, double *r, void *user);

/* One KINSOL instance (line search, dense direct solver, difference-quotient
 * Jacobian) kept alive across solves so that a time stepper can warm-start
 * from the previous solution and reuse the previous Jacobian. */
typedef struct beam_newton {
    void *ctx;  /* SUNContext */
    void *kmem; /* KINSOL memory */
    void *u, *scale_u, *scale_f; /* N_Vector */
    void *J, *LS;                /* SUNMatrix, SUNLinearSolver */
    size_t n;
    int reuse; /* keep the Jacobian between solves */
    beam_residual_fn f;
    void *user;
    long iterations;  /* Newton iterations of the last solve */
    long evaluations; /* residual evaluations of the last solve (incl. Jacobian) */
} beam_newton;

/* Creates the solver for `n` unknowns. `reuse_jacobian` != 0 keeps the
 * Jacobian of the previous solve (modified Newton, up to 10 iterations per
 * update) instead of forming a new one at the start of every solve.
 * Returns 0 on success. */
int beam_newton_create(beam_newton *nw, size_t n, beam_residual_fn f, void *user,
                       int reuse_jacobian);
/* Solves r(z) = 0 from the guess in z (overwritten by the solution) until
 * max|r| <= ftol. Returns 0 when converged, -1 otherwise. */
int beam_newton_solve(beam_newton *nw, double *z, double ftol);
/* Forces a fresh Jacobian at the next solve. */
void beam_newton_reset_jacobian(beam_newton *nw);
void beam_newton_destroy(beam_newton *nw);

#endif
