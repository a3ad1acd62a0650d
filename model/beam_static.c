/* beam_static.c — the ch. 2 unimorph in closed form (spec §1.4-1.7, 1.9). */
#include "model.h"

#include <math.h>

double model_beam_EJ(double modulus_Pa, double width_m, double thickness_m)
{
    return modulus_Pa * width_m * thickness_m * thickness_m * thickness_m / 12.0;
}

void model_beam_arc(double kappa_per_m, double s_m, double *x_m, double *y_m, double *theta_rad)
{
    double phi = kappa_per_m * s_m; /* (2.15) theta = M s/EJ */
    double x, y;
    if (fabs(phi) < 1e-4) {
        /* Series of (2.16) so that the straight beam (kappa -> 0) is exact. */
        double p2 = phi * phi;
        x = s_m * (1.0 - p2 / 6.0 + p2 * p2 / 120.0);
        y = s_m * phi * (0.5 - p2 / 24.0 + p2 * p2 / 720.0);
    } else {
        x = sin(phi) / kappa_per_m;         /* (2.16a) */
        y = (1.0 - cos(phi)) / kappa_per_m; /* (2.16b) */
    }
    if (x_m)
        *x_m = x;
    if (y_m)
        *y_m = y;
    if (theta_rad)
        *theta_rad = phi;
}

double model_beam_sma_force(double E_sma_Pa, double diameter_m, int runs, double offset_m,
                            double prestrain, double EJ_Nm2)
{
    /* (2.25) is linear in F: F = q E A_w (eps_pre - 2 F d^2/EJ). */
    double qEA = runs * E_sma_Pa * M_PI * diameter_m * diameter_m / 4.0;
    return qEA * prestrain / (1.0 + 2.0 * qEA * offset_m * offset_m / EJ_Nm2);
}

double model_beam_wire_length(double length_m, double kappa_per_m, double offset_m)
{
    return length_m * (1.0 - kappa_per_m * offset_m); /* (2.22) */
}

double model_beam_wire_strain(double wire_length_m, double length_m, double prestrain)
{
    return (wire_length_m - length_m) / length_m + prestrain; /* (2.19) */
}

double model_beam_transf_strain(double force_total_N, double offset_m, double EJ_Nm2)
{
    return force_total_N * offset_m * offset_m / EJ_Nm2; /* (2.23) */
}

void model_static_unimorph_solve(const core_actuator *a, double moment_fab_Nm,
                                 model_static_unimorph *out)
{
    const core_sma_params *sma = &a->sma;
    double EJ = model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m);
    /* glued holders on the uniform strip: the constant h = t/2 + holder height (§4.2) */
    double d = a->has_holder_height ? 0.5 * a->thickness_m + a->holder_height_m : a->offset_m;
    double F = model_beam_sma_force(sma->E_sma_ch2_Pa, sma->diameter_m, sma->wires, d,
                                    sma->prestrain, EJ);
    out->EJ_Nm2 = EJ;
    out->force_total_N = F;
    out->force_run_N = F / sma->wires;
    out->stress_Pa = out->force_run_N / (M_PI * sma->diameter_m * sma->diameter_m / 4.0);
    out->moment_sma_Nm = d * F; /* spec §1.9: q counted once, inside F */
    out->moment_fab_Nm = moment_fab_Nm;
    out->kappa_per_m = (out->moment_sma_Nm + moment_fab_Nm) / EJ;
    model_beam_arc(out->kappa_per_m, a->length_m, &out->tip_x_m, &out->tip_y_m,
                   &out->tip_theta_rad); /* (2.24) */
    double l_sma = model_beam_wire_length(a->length_m, out->moment_sma_Nm / EJ, d);
    out->wire_strain = model_beam_wire_strain(l_sma, a->length_m, sma->prestrain);
    out->transf_strain = model_beam_transf_strain(F, d, EJ);
}
