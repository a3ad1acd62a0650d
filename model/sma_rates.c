/* sma_rates.c — the coupled thermo-mechanical rates of one SMA wire,
 * (3.13) and (3.26a,b) with (3.27), (3.28), for any host kinematics. */
#include "model.h"

#include <math.h>

static int bad_state(const model_sma_state *s, const model_sma_wire *w, const char *what,
                     core_error *err)
{
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "SMA model: %s at T = %.6g C, sigma = %.6g MPa, strain = %.6g, "
                          "strain rate = %.6g 1/s, mode %s, xi0 = %.6g, I = %.6g A",
                          what, s->T_C, s->sigma_Pa * 1e-6, w->strain, w->strain_rate,
                          model_sma_mode_name(s->mode), s->xi0, w->current_A);
}

int model_sma_rates_eval(const model_sma_params *p, const model_sma_state *s,
                         const model_sma_wire *w, model_sma_rates *out, core_error *err)
{
    const core_sma_params *m = &p->mat;
    model_sma_fraction f;
    if (model_sma_fraction_of(p, s->mode, s->xi0, s->T_C, s->sigma_Pa, &f))
        return bad_state(s, w, "the A_s-A_f band of (3.8) is not positive", err);

    double eps = w->strain, l0 = w->l0_m, T = s->T_C, sigma = s->sigma_Pa;
    double v = l0 * w->strain_rate;                         /* (3.4) */
    double d0 = m->diameter_m, nuP = m->nu_P;
    double d = d0 * (1.0 - nuP * eps);
    double A = 0.25 * M_PI * d * d;
    double l = l0 * (1.0 + eps);
    double dA_dt = -0.5 * M_PI * d0 * d0 * nuP * (1.0 - nuP * eps) * v / l0; /* (3.28) */

    double xi = f.xi, xi_T = f.xi_T, xi_s = f.xi_sigma;
    double E = model_sma_modulus(p, xi);
    double E_xi = model_sma_modulus_dxi(p, xi);
    double rho = m->rho_kg_m3, cp = m->c_p_J_kgK, dH = m->latent_J_kg, etr = m->eps_tr;

    double Phi_sigma = eps * E_xi * xi_T - E * etr * xi_T - xi * etr * E_xi * xi_T; /* (3.27a) */
    double Phi_T = rho * cp - rho * dH * xi_T;                                      /* (3.27b) */

    double rho_e = model_sma_resistivity(p, xi, T);
    double P_joule = rho_e * l * w->current_A * w->current_A / A;
    double P_conv = w->h_c_W_m2K * M_PI * d * l * (T - p->ambient_C);
    double P = P_joule - P_conv - sigma * eps * l0 * dA_dt - sigma * A * v; /* spec §2.9 */

    double num = (E / l0) * v + Phi_sigma / (l * A * Phi_T) * P;
    double den = 1.0 - eps * E_xi * xi_s + E * etr * xi_s + xi * E_xi * etr * xi_s
                 - Phi_sigma / (l * Phi_T) * (l * rho * dH * xi_s - eps * l0);
    double dsigma = num / den;                                                       /* (3.26a) */
    double dT = (P + (rho * A * l * dH * xi_s - A * eps * l0) * dsigma) / (l * A * Phi_T); /* (3.26b) */
    double dxi = xi_T * dT + xi_s * dsigma;                                          /* (3.7) */

    /* Phase-frozen flow (dxi/dt = 0): (3.3) gives dsigma/dt = E v/l0 and
     * (3.13) the temperature rate. With k_A independent of stress
     * (C_As = C_A) dxi/dt = xi_T (dT/dt - (dsigma/dt)/C) in either mode, so
     * these guards vanish exactly where the coupled ones do. */
    double dsigma0 = E * v / l0;
    double dT0 = (P - A * eps * l0 * dsigma0) / (l * A * rho * cp);

    out->dT_dt = dT;
    out->dsigma_dt = dsigma;
    out->dxi_dt = dxi;
    out->xi = xi;
    out->guard_A = dT0 - dsigma0 / m->C_A_Pa_per_C;
    out->guard_M = dT0 - dsigma0 / m->C_M_Pa_per_C;
    out->P_joule_W = P_joule;
    out->P_conv_W = P_conv;
    out->P_latent_W = A * l * rho * dH * dxi;
    out->P_work_W = dsigma * A * eps * l0 + sigma * dA_dt * eps * l0 + sigma * A * v; /* (3.25), Delta l */
    out->P_stored_W = A * l * rho * cp * dT;
    out->area_m2 = A;
    out->length_m = l;

    if (!(isfinite(dT) && isfinite(dsigma) && isfinite(dxi) && isfinite(out->guard_A)
          && isfinite(out->guard_M) && d > 0.0))
        return bad_state(s, w, "non-finite rate in (3.26a,b)", err);
    return 0;
}
