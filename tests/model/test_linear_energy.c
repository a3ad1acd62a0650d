/* test_linear_energy.c — first law over a full heating/cooling cycle of the
 * linear actuator: the Joule input equals stored + convected + latent heat
 * + work within 1 %. Every term is formed here from the sampled trajectory
 * (T, xi, strain, sigma) with the pure laws and quadrature/differences, not
 * from the solver's rates, so the check covers the integration too. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>

typedef struct sample {
    double A, l, P_joule, P_conv, heat_cap, latent_cap, force_dl;
} sample;

static sample at(const model_linear_params *p, const model_drive *d, const model_linear_result *r,
                 size_t i)
{
    const core_sma_params *m = &p->sma.mat;
    double eps = r->strain[i], T = r->sma->temperature_C[i], xi = r->sma->xi[i];
    double dia = m->diameter_m * (1 - m->nu_P * eps);
    sample s;
    s.A = 0.25 * M_PI * dia * dia;
    s.l = p->l0_m * (1 + eps);
    double I = model_drive_current(d, r->sma->time_s[i]);
    s.P_joule = model_sma_resistivity(&p->sma, xi, T) * s.l * I * I / s.A;
    double h = model_convection(&p->sma, T, 0.5 * M_PI, s.l, dia);
    s.P_conv = h * M_PI * dia * s.l * (T - p->sma.ambient_C);
    s.heat_cap = s.A * s.l * m->rho_kg_m3 * m->c_p_J_kgK;
    s.latent_cap = s.A * s.l * m->rho_kg_m3 * m->latent_J_kg;
    s.force_dl = r->sma->stress_Pa[i] * s.A * eps * p->l0_m; /* sigma A_cs Delta l */
    return s;
}

int main(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_linear_params p;
    model_linear_params_init(&p, &a, 21.0);
    core_actuator_free(&a); /* the parameters hold copies */
    core_error err;
    core_error_clear(&err);
    model_drive d;
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=1,width=10", &err);
    const double dt = 2e-4, t_end = 26.0;
    size_t n = (size_t)(t_end / dt + 0.5) + 1;
    double *t = malloc(n * sizeof *t);
    for (size_t i = 0; i < n; i++)
        t[i] = (double)i * dt;
    model_linear_options o;
    model_linear_options_default(&o);
    o.rtol = 1e-7;
    model_linear_result *r = NULL;
    if (!check_true("simulate", model_linear_simulate(&p, &d, t, n, &o, &r, &err) == 0)) {
        printf("%s\n", err.message);
        return check_exit_status();
    }
    double joule = 0, conv = 0, stored = 0, latent = 0, work = 0;
    double heat_closure = NAN, heat_scale = NAN;
    size_t i_off = (size_t)(11.0 / dt + 0.5); /* end of the pulse */
    sample prev = at(&p, &d, r, 0);
    for (size_t i = 1; i < n; i++) {
        sample cur = at(&p, &d, r, i);
        double h = t[i] - t[i - 1];
        /* the current jumps at the step edges: integrate I² piecewise */
        joule += 0.5 * h * (prev.P_joule + cur.P_joule);
        conv += 0.5 * h * (prev.P_conv + cur.P_conv);
        stored += 0.5 * (prev.heat_cap + cur.heat_cap)
                  * (r->sma->temperature_C[i] - r->sma->temperature_C[i - 1]);
        latent -= 0.5 * (prev.latent_cap + cur.latent_cap) * (r->sma->xi[i] - r->sma->xi[i - 1]);
        work += cur.force_dl - prev.force_dl;
        prev = cur;
        if (i == i_off) {
            /* heating half: latent heat and stored heat are large here */
            heat_closure = joule - (stored + conv + latent + work);
            heat_scale = stored + fabs(latent) + fabs(work);
            printf("heating half: Joule %.5f J, stored %.5f J, convected %.5f J, latent %.5f J, "
                   "work %.3g J, closure %.3g J\n", joule, stored, conv, latent, work, heat_closure);
        }
    }
    double sum = stored + conv + latent + work;
    printf("over %.0f s: Joule %.5f J, stored %.5f J, convected %.5f J, latent %.6f J, work %.6f J; "
           "closure %.4f %%; T end %.3f C\n", t_end, joule, stored, conv, latent, work,
           100.0 * (joule - sum) / joule, r->sma->temperature_C[n - 1]);
    check_below("energy closure over the cycle |Joule - sum| / Joule", fabs(joule - sum) / joule, 0.01);
    check_below("heating half: closure / (stored + latent + work)", fabs(heat_closure) / heat_scale, 0.01);
    check_true("a full transformation and back happened",
               r->sma->xi[(size_t)(10.0 / dt)] < 0.01 && r->sma->xi[n - 1] > 0.99);
    model_linear_result_destroy(r);
    free(t);
    return check_exit_status();
}
