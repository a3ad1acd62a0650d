/* model.h — the physics of smalab (model-equations.md): the hybrid SMA
 * material model, heat transfer, the linear actuator, and the static and
 * dynamic Cosserat unimorphs.
 *
 * Physics functions are pure (state and parameters in, rates or residuals
 * out) and cite the seed's equation numbers; the solvers (CVODE, KINSOL)
 * are wired in one place per model. SI units unless a name says otherwise.
 */
#ifndef SMALAB_MODEL_H
#define SMALAB_MODEL_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================== */
/* Part 1 — SMA material, heat transfer, linear actuator (seed ch. 3,       */
/* spec §2.1-2.9, §3). Owned by the SMA/linear work (issue 5).              */
/* ======================================================================== */

/* (end of part 1) */

/* ======================================================================== */
/* Part 2 — static Cosserat unimorph (ch. 2, spec §1) and dynamic Cosserat  */
/* unimorph (ch. 3, spec §2.10-2.14). Owned by the beam work (issues 6, 7). */
/* ======================================================================== */

/* (end of part 2) */

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_MODEL_H */
