#include "core.h"

#include <stdlib.h>
#include <string.h>

/* Seed values: model-equations.md Tables 2.1, 3.1, 3.2 and 3.3. */
static void sma_defaults(core_sma_params *s)
{
    s->diameter_m = 0.1e-3;
    s->prestrain = 0.0425;
    s->wires = 2;
    s->E_A_Pa = 80.9e9;
    s->E_M_Pa = 44.6e9;
    s->E_sma_ch2_Pa = 70e9;
    s->eps_tr = 0.044;
    s->C_A_Pa_per_C = 6.6e6;
    s->C_M_Pa_per_C = 8.5e6;
    s->C_As_Pa_per_C = 6.6e6; /* spec §3.2: default C_As = C_A */
    s->A_s_C = 68.0;
    s->A_f_C = 78.0;
    s->A_pk_C = 76.6;
    s->M_pk_C = 50.1;
    s->nu_A = 16.0;
    s->nu_M = 1.0;
    s->k_A0_per_C = 0.15;
    s->k_M_per_C = 0.5;
    s->rho_kg_m3 = 6450.0;
    s->c_p_J_kgK = 836.0;
    s->latent_J_kg = 20800.0;
    s->nu_P = 0.33;
    s->rho_eA0_Ohm_m = 70.7e-8;
    s->rho_eM0_Ohm_m = 76.9e-8;
    s->alpha_eA_Ohm_m_per_C = 0.034e-8;
    s->alpha_eM_Ohm_m_per_C = 0.134e-8;
    s->convection_scale = 1.0;
}

void core_actuator_defaults(core_actuator *a, core_actuator_type type)
{
    memset(a, 0, sizeof *a);
    a->type = type;
    sma_defaults(&a->sma);
    a->length_m = 0.100;
    a->width_m = 12.7e-3;
    a->thickness_m = 0.102e-3;
    a->modulus_Pa = 200e9;
    a->shear_modulus_Pa = 80e9;
    a->density_kg_m3 = 7850.0;
    a->damping_bend_Nm2s = 1e-5;
    a->offset_m = 0.675e-3;
    a->wire_length_m = 0.272;
    a->bias_mass_kg = 0.057;
    a->damping_Ns_m = 0.1;
    if (type == CORE_ACTUATOR_LINEAR) {
        /* Markers on both crimped wire ends; positions along the wire. */
        a->n_markers = 2;
        a->markers_mm = malloc(2 * sizeof *a->markers_mm);
        if (a->markers_mm) {
            a->markers_mm[0] = 0.0;
            a->markers_mm[1] = 272.0;
        } else {
            a->n_markers = 0;
        }
        return;
    }
    a->n_markers = 11;
    a->markers_mm = malloc(11 * sizeof *a->markers_mm);
    if (!a->markers_mm) {
        a->n_markers = 0;
        return;
    }
    for (size_t j = 0; j < 11; j++)
        a->markers_mm[j] = 10.0 * (double)j;
}

void core_actuator_free(core_actuator *a)
{
    free(a->profile);
    free(a->segments);
    free(a->markers_mm);
    free(a->taps_mm);
    free(a->holders_mm);
    a->holders_mm = NULL;
    a->n_holders = 0;
    a->profile = NULL;
    a->segments = NULL;
    a->markers_mm = NULL;
    a->taps_mm = NULL;
    a->n_profile = a->n_segments = a->n_markers = a->n_taps = 0;
}

static int copy_array(void **dst, const void *src, size_t n, size_t size)
{
    *dst = NULL;
    if (!n || !src)
        return 0;
    *dst = malloc(n * size);
    if (!*dst)
        return -1;
    memcpy(*dst, src, n * size);
    return 0;
}

int core_actuator_copy(core_actuator *dst, const core_actuator *src)
{
    *dst = *src;
    int rc = copy_array((void **)&dst->profile, src->profile, src->n_profile, sizeof *src->profile);
    rc |= copy_array((void **)&dst->segments, src->segments, src->n_segments, sizeof *src->segments);
    rc |= copy_array((void **)&dst->markers_mm, src->markers_mm, src->n_markers, sizeof(double));
    rc |= copy_array((void **)&dst->taps_mm, src->taps_mm, src->n_taps, sizeof(double));
    rc |= copy_array((void **)&dst->holders_mm, src->holders_mm, src->n_holders, sizeof(double));
    if (rc)
        core_actuator_free(dst);
    return rc ? -1 : 0;
}
