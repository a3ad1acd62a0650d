/* test_sma_jump.c — the hybrid automaton: the history jump keeps xi
 * continuous (<= 1e-12) in both directions over a grid of states, including
 * the extreme ones where xi0 leaves [0, 1]; the seed's printed (3.11)
 * denominator does not (spec §2.5 (i)); the switching rule's four regions;
 * and the curve values the spec quotes (§2.3, §3.3). */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>

int main(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_sma_params P;
    model_sma_params_init(&P, &a.sma, 21.0);
    core_actuator_free(&a); /* the parameters hold copies */

    /* Spec §2.3: sigma = 0, xi0 = 1: xi(A_s = 68) = 0.72, xi(A_f = 78) = 0.002. */
    model_sma_fraction f;
    model_sma_fraction_MA(&P, 1.0, 68.0, 0.0, &f);
    check_near("xi(68 C) on (3.5), spec 2.3", f.xi, 0.72, 0.005);
    model_sma_fraction_MA(&P, 1.0, 78.0, 0.0, &f);
    check_near("xi(78 C) on (3.5), spec 2.3", f.xi, 0.002, 0.0005);
    model_sma_fraction_MA(&P, 1.0, 21.0, 73.4e6, &f);
    check_near("1 - xi at 21 C, 73 MPa, spec 3.3 (5e-5)", 1.0 - f.xi, 5e-5, 1e-5);
    /* (3.6) at its midpoint with nu_M = 1: xi = (1 + xi0)/2 at T = M_pk + sigma/C_M. */
    model_sma_fraction_AM(&P, 0.0, P.mat.M_pk_C + 85e6 / P.mat.C_M_Pa_per_C, 85e6, &f);
    check_near("xi at the A->M midpoint (3.6)", f.xi, 0.5, 1e-12);

    double worst = 0.0, xi_lo = 1.0, xi_hi = 0.0;
    int jumps = 0, failed = 0, xi0_outside = 0;
    for (double T = 15.0; T <= 140.0; T += 2.5)
        for (double s = 0.0; s <= 300e6; s += 50e6)
            for (double x = 0.0; x <= 1.0; x += 0.125) {
                for (int to = 0; to < 2; to++) {
                    model_sma_state st = {.T_C = T, .sigma_Pa = s, .xi = x,
                                          .mode = to ? MODEL_SMA_MA : MODEL_SMA_AM, .xi0 = 0.5};
                    if (model_sma_jump(&P, &st, (model_sma_mode)to)) {
                        failed++;
                        continue;
                    }
                    jumps++;
                    xi0_outside += st.xi0 < 0.0 || st.xi0 > 1.0;
                    model_sma_state_update(&P, &st);
                    /* far outside the curve's range the jump is a no-op by
                     * construction (clamping); count only the rest */
                    worst = fmax(worst, fabs(st.xi - x));
                    xi_lo = fmin(xi_lo, st.xi);
                    xi_hi = fmax(xi_hi, st.xi);
                }
            }
    printf("%d jumps (%d impossible, %d with xi0 outside [0,1])\n", jumps, failed, xi0_outside);
    check_below("xi continuous across every jump", worst, 1e-12);
    check_true("xi stays in [0, 1]", xi_lo >= 0.0 && xi_hi <= 1.0);
    check_true("jumps with xi0 outside [0, 1] exercised", xi0_outside > 0);

    /* Spec §2.5 (i): with the printed denominator G (not G - 1) xi is not
     * preserved: xi- = 0.8, G = 2 gives xi0 = 0.3 and xi+ = 0.65. */
    {
        double xi_minus = 0.8, G = 2.0;
        double xi0_printed = (xi_minus * G - 1.0) / G;
        double xi0_fixed = (xi_minus * G - 1.0) / (G - 1.0);
        check_near("printed (3.11) breaks continuity (spec example)",
                   (1.0 - xi0_printed) / G + xi0_printed, 0.65, 1e-12);
        check_near("corrected (3.11) keeps it", (1.0 - xi0_fixed) / G + xi0_fixed, 0.8, 1e-12);
    }

    /* Switching rule (spec §2.5), delta = 1e-3. */
    double db = 1e-3;
    check_true("AM -> MA when heating beyond the band",
               model_sma_switch(&P, MODEL_SMA_AM, 0.5, 0.4, db) == MODEL_SMA_MA);
    check_true("AM stays inside the dead band",
               model_sma_switch(&P, MODEL_SMA_AM, 0.5e-3, 0.4e-3, db) == MODEL_SMA_AM);
    check_true("AM stays when both conditions hold",
               model_sma_switch(&P, MODEL_SMA_AM, 0.5, -0.1, db) == MODEL_SMA_AM);
    check_true("MA -> AM when cooling beyond the band",
               model_sma_switch(&P, MODEL_SMA_MA, -0.5, -0.6, db) == MODEL_SMA_AM);
    check_true("MA stays when both conditions hold",
               model_sma_switch(&P, MODEL_SMA_MA, 0.1, -0.5, db) == MODEL_SMA_MA);
    check_true("MA stays when neither holds",
               model_sma_switch(&P, MODEL_SMA_MA, 0.0, 0.0, db) == MODEL_SMA_MA);
    return check_exit_status();
}
