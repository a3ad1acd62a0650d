/* linear_actuator.c — the linear SMA actuator of seed ch. 3: a vertical
 * wire lifting a dead weight, (3.26a-d), its initial state (spec §3.3) and
 * its model.csv. */
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void model_linear_params_init(model_linear_params *p, const core_actuator *a, double ambient_C)
{
    model_sma_params_init(&p->sma, &a->sma, ambient_C);
    p->l0_m = a->wire_length_m;
    p->mass_kg = a->bias_mass_kg;
    p->damping_Ns_m = a->damping_Ns_m;
}

static double wire_area(const model_linear_params *p, double strain)
{
    double d = p->sma.mat.diameter_m * (1.0 - p->sma.mat.nu_P * strain);
    return 0.25 * M_PI * d * d;
}

/* Spec §3.3: the dead weight hangs on a martensitic wire at T0. sigma, xi
 * and eps depend on each other only weakly (Poisson thinning, the curve's
 * tail), so a fixed-point iteration converges in a few steps. */
int model_linear_initial(const model_linear_params *p, double T0_C, model_linear_state *out,
                         core_error *err)
{
    const core_sma_params *m = &p->sma.mat;
    memset(out, 0, sizeof *out);
    model_sma_state *s = &out->sma;
    s->T_C = T0_C;
    s->mode = MODEL_SMA_MA;
    s->xi0 = 1.0;
    double eps = m->eps_tr + p->mass_kg * p->sma.gravity_m_s2 / (wire_area(p, m->eps_tr) * m->E_M_Pa);
    for (int it = 0; it < 100; it++) {
        s->sigma_Pa = p->mass_kg * p->sma.gravity_m_s2 / wire_area(p, eps);
        if (model_sma_state_update(&p->sma, s))
            break;
        double next = m->eps_tr * s->xi + s->sigma_Pa / model_sma_modulus(&p->sma, s->xi);
        if (fabs(next - eps) < 1e-15) {
            out->x_m = next * p->l0_m;
            out->v_m_s = 0.0;
            return 0;
        }
        eps = next;
    }
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "linear actuator: no initial equilibrium (spec 3.3) at T0 = %g C, "
                          "mass %g kg, l0 %g m", T0_C, p->mass_kg, p->l0_m);
}

int model_linear_rates(const model_linear_params *p, const model_linear_state *s,
                       double current_A, model_sma_rates *r, double *dx_dt, double *dv_dt,
                       core_error *err)
{
    const model_sma_params *sp = &p->sma;
    model_sma_wire w;
    w.l0_m = p->l0_m;
    w.strain = s->x_m / p->l0_m;
    w.strain_rate = s->v_m_s / p->l0_m;
    w.current_A = current_A;
    double d = sp->mat.diameter_m * (1.0 - sp->mat.nu_P * w.strain);
    w.h_c_W_m2K = model_convection(sp, s->sma.T_C, 0.5 * M_PI, p->l0_m * (1.0 + w.strain), d);
    if (model_sma_rates_eval(sp, &s->sma, &w, r, err))
        return -1;
    *dx_dt = s->v_m_s;                                                         /* (3.26c) */
    *dv_dt = (p->mass_kg * sp->gravity_m_s2 - s->sma.sigma_Pa * r->area_m2
              - p->damping_Ns_m * s->v_m_s) / p->mass_kg;                      /* (3.26d) */
    return 0;
}

void model_linear_result_destroy(model_linear_result *r)
{
    if (!r)
        return;
    free(r->strain);
    model_sma_trace_destroy(r->sma);
    free(r);
}

int model_linear_write_csv(const model_linear_result *r, const char *path, core_error *err)
{
    static const char *const cols[] = {"frame", "time_s", "strain"};
    core_csv_writer w;
    if (core_csv_open(&w, path, cols, 3, err))
        return -1;
    for (size_t i = 0; i < r->n; i++) {
        core_csv_integer(&w, (long long)i);
        core_csv_number(&w, r->sma->time_s[i]);
        core_csv_number(&w, r->strain[i]);
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}
