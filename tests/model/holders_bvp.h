/* holders_bvp.h — the strips and loads the holder tests (test_beam_holders.c,
 * the static BVP; test_beam_holders_dynamic.c, the dynamic unimorph) share:
 * the seed's steel strip, a thickness taper, glued holders and discrete
 * holders on it, and the static BVP solved on the reference grid. */
#ifndef SMALAB_TESTS_HOLDERS_BVP_H
#define SMALAB_TESTS_HOLDERS_BVP_H

#include "model.h"

#include <stdio.h>
#include <string.h>

#define L_M 0.1
#define E_B 200e9
#define W0 12.7e-3
#define T0 0.102e-3
#define HOLDER 0.624e-3 /* T0/2 + HOLDER = 0.675 mm, the seed's offset */
#define GRID 4000       /* intervals of the reference grids */

/* A steel strip tapering in thickness from 0.2 to 0.1 mm (h_s = -5e-4). */
static const core_profile_point TAPER[2] = {{0, W0, 0.2e-3}, {L_M, W0, 0.1e-3}};

static inline model_bvp_load glued_load(const core_profile_point *prof, size_t n_prof, double T)
{
    model_bvp_load l;
    memset(&l, 0, sizeof l);
    l.wire_tension_N = T;
    l.profile = prof;
    l.n_profile = n_prof;
    l.modulus_Pa = E_B;
    l.holders.glued = 1;
    l.holders.holder_height_m = HOLDER;
    l.holders.thickness_m = T0;
    return l;
}

/* A uniform strip with the seed's constant offset and discrete holders every L/n
 * (the last at the tip, the anchor); their positions are written to at_mm. */
static inline model_bvp_load holders_load(double *at_mm, int n, double T)
{
    model_bvp_load l;
    memset(&l, 0, sizeof l);
    l.wire_tension_N = T;
    l.wire_offset_m = T0 / 2 + HOLDER;
    for (int j = 0; j < n; j++)
        at_mm[j] = 100.0 * (j + 1) / n;
    l.holders.at_mm = at_mm;
    l.holders.n = (size_t)n;
    return l;
}

/* The static BVP of load `l` at markers s[0..n) (x, y, th: their positions
 * and angles, th may be NULL); 0, or -1 with the error printed. */
static inline int solve(const model_bvp_load *l, double EJ_ref, size_t n, const double *s,
                        double *x, double *y, double *th, model_bvp_solution *sol)
{
    core_error err;
    core_error_clear(&err);
    int rc = model_beam_bvp_solve(L_M, EJ_ref, l, GRID, n, s, x, y, th, sol, &err);
    if (rc)
        printf("     %s\n", err.message);
    return rc;
}

#endif
