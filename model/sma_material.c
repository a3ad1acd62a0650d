/* sma_material.c — the SMA material laws of seed ch. 3 as reconstructed in
 * model-equations.md §2.2-2.5: constitutive law, Richards-type kinetics,
 * their partials, the switching rule and the history jump. All pure. */
#include "model.h"

#include <math.h>

void model_sma_params_init(model_sma_params *p, const core_sma_params *mat, double ambient_C)
{
    p->mat = *mat;
    p->ambient_C = ambient_C;
    p->gravity_m_s2 = 9.81;
}

const char *model_sma_mode_name(model_sma_mode mode)
{
    return mode == MODEL_SMA_MA ? "MA" : "AM";
}

/* (3.2) */
double model_sma_modulus(const model_sma_params *p, double xi)
{
    return 1.0 / (xi / p->mat.E_M_Pa + (1.0 - xi) / p->mat.E_A_Pa);
}

/* (3.10) */
double model_sma_modulus_dxi(const model_sma_params *p, double xi)
{
    double E = model_sma_modulus(p, xi);
    return -E * E * (1.0 / p->mat.E_M_Pa - 1.0 / p->mat.E_A_Pa);
}

/* (3.1) */
double model_sma_stress(const model_sma_params *p, double strain, double xi)
{
    return model_sma_modulus(p, xi) * (strain - p->mat.eps_tr * xi);
}

/* (3.8) */
int model_sma_growth_rate_A(const model_sma_params *p, double sigma_Pa, double *k_A,
                            double *dk_A_dsigma)
{
    const core_sma_params *m = &p->mat;
    double band0 = m->A_f_C - m->A_s_C;
    double slope = 1.0 / m->C_A_Pa_per_C - 1.0 / m->C_As_Pa_per_C;
    double band = band0 + sigma_Pa * slope;
    if (!(band > 0.0))
        return -1;
    *k_A = m->k_A0_per_C * band0 / band;
    *dk_A_dsigma = -(*k_A) * slope / band;
    return 0;
}

/* log(1 + e^z) without overflow or loss for any z. */
static double softplus(double z)
{
    return z > 0.0 ? z + log1p(exp(-z)) : log1p(exp(z));
}

static double clamp01(model_sma_fraction *f)
{
    if (f->xi < 0.0 || f->xi > 1.0) {
        f->xi = f->xi < 0.0 ? 0.0 : 1.0;
        f->xi_T = 0.0;
        f->xi_sigma = 0.0;
    }
    return f->xi;
}

/* (3.5), (3.9a,b). With z = -nu_A k_A X_A and L = log(1 + e^z):
 * [1 + u]^(-1/nu) = e^(-L/nu) and u (1 + u)^(-(nu+1)/nu) = e^(z - L (nu+1)/nu). */
int model_sma_fraction_MA(const model_sma_params *p, double xi0, double T_C, double sigma_Pa,
                          model_sma_fraction *out)
{
    const core_sma_params *m = &p->mat;
    double k, dk;
    if (model_sma_growth_rate_A(p, sigma_Pa, &k, &dk))
        return -1;
    double nu = m->nu_A;
    double X = T_C - m->A_pk_C - sigma_Pa / m->C_A_Pa_per_C;
    double z = -nu * k * X;
    double L = softplus(z);
    double D = exp(z - L * (nu + 1.0) / nu);
    out->xi = -xi0 * expm1(-L / nu);                 /* xi0 (1 - [1+u]^(-1/nu)) */
    out->xi_T = -k * xi0 * D;                         /* (3.9a) */
    out->xi_sigma = (k / m->C_A_Pa_per_C - dk * X) * xi0 * D; /* (3.9b) */
    clamp01(out);
    return 0;
}

/* (3.6), (3.9c,d). With y = k_M (T - M_pk - sigma/C_M) and
 * L = log(1 + nu_M e^y): g = [1 + nu w]^(-1/nu) = e^(-L/nu). */
int model_sma_fraction_AM(const model_sma_params *p, double xi0, double T_C, double sigma_Pa,
                          model_sma_fraction *out)
{
    const core_sma_params *m = &p->mat;
    double k = m->k_M_per_C, nu = m->nu_M;
    double y = k * (T_C - m->M_pk_C - sigma_Pa / m->C_M_Pa_per_C);
    double L = softplus(y + log(nu));
    double g = exp(-L / nu);
    double D = exp(y - L * (nu + 1.0) / nu);
    /* (1 - xi0) g + xi0 written as g + xi0 (1 - g) so that a large |xi0|
     * (legitimate after a jump, §2.5 iii) loses no digits. */
    out->xi = g - xi0 * expm1(-L / nu);
    out->xi_T = k * (xi0 - 1.0) * D;                           /* (3.9c) */
    out->xi_sigma = -(k / m->C_M_Pa_per_C) * (xi0 - 1.0) * D;  /* (3.9d) */
    clamp01(out);
    return 0;
}

int model_sma_fraction_of(const model_sma_params *p, model_sma_mode mode, double xi0,
                          double T_C, double sigma_Pa, model_sma_fraction *out)
{
    if (mode == MODEL_SMA_MA)
        return model_sma_fraction_MA(p, xi0, T_C, sigma_Pa, out);
    return model_sma_fraction_AM(p, xi0, T_C, sigma_Pa, out);
}

int model_sma_state_update(const model_sma_params *p, model_sma_state *s)
{
    model_sma_fraction f;
    if (model_sma_fraction_of(p, s->mode, s->xi0, s->T_C, s->sigma_Pa, &f))
        return -1;
    s->xi = f.xi;
    return 0;
}

/* Jump map of spec §2.5. Entering M->A: xi0 = xi F/(F - 1) with
 * F = [1 + u_A]^(1/nu_A) (the seed's (3.12)); entering A->M:
 * xi0 = (xi G - 1)/(G - 1) with G = [1 + nu_M w_M]^(1/nu_M) (the seed's
 * (3.11) with its denominator corrected to G - 1). Both are written with
 * 1/F = e^(-L/nu) so that F near 1 keeps its digits. */
int model_sma_jump(const model_sma_params *p, model_sma_state *s, model_sma_mode to)
{
    const core_sma_params *m = &p->mat;
    double L, nu;
    if (to == MODEL_SMA_MA) {
        double k, dk;
        if (model_sma_growth_rate_A(p, s->sigma_Pa, &k, &dk))
            return -1;
        nu = m->nu_A;
        L = softplus(-nu * k * (s->T_C - m->A_pk_C - s->sigma_Pa / m->C_A_Pa_per_C));
    } else {
        nu = m->nu_M;
        L = softplus(m->k_M_per_C * (s->T_C - m->M_pk_C - s->sigma_Pa / m->C_M_Pa_per_C) + log(nu));
    }
    double inv = exp(-L / nu);           /* 1/F_A or 1/G_M */
    double one_minus_inv = -expm1(-L / nu);
    if (!(fabs(one_minus_inv) > 1e-300))
        return -1;
    /* xi F/(F - 1) = xi/(1 - 1/F); (xi G - 1)/(G - 1) = (xi - 1/G)/(1 - 1/G) */
    s->xi0 = to == MODEL_SMA_MA ? s->xi / one_minus_inv : (s->xi - inv) / one_minus_inv;
    s->mode = to;
    return 0;
}

/* Spec §2.5: the printed conditions can both hold (or neither) because
 * C_A != C_M; jump only when the entering condition holds beyond the dead
 * band and the leaving mode's own condition does not. */
model_sma_mode model_sma_switch(const model_sma_params *p, model_sma_mode mode, double guard_A,
                                double guard_M, double dead_band)
{
    (void)p;
    if (mode == MODEL_SMA_AM && guard_A > dead_band && !(guard_M < 0.0))
        return MODEL_SMA_MA;
    if (mode == MODEL_SMA_MA && guard_M < -dead_band && !(guard_A > 0.0))
        return MODEL_SMA_AM;
    return mode;
}

/* (3.14)-(3.16) */
double model_sma_resistivity(const model_sma_params *p, double xi, double T_C)
{
    const core_sma_params *m = &p->mat;
    double rho_A = m->rho_eA0_Ohm_m + m->alpha_eA_Ohm_m_per_C * T_C; /* (3.15) */
    double rho_M = m->rho_eM0_Ohm_m + m->alpha_eM_Ohm_m_per_C * T_C; /* (3.16) */
    return xi * rho_M + (1.0 - xi) * rho_A;                          /* (3.14) */
}
