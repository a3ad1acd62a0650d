/* test_linear_step.c — the seed's step on the seed's linear actuator
 * (272 mm, 57 g, 21 °C; 38 -> 198 mA for 10 s) against the reference values
 * of model-equations.md §2.17 / Appendix A and the seed (about 12 mm in
 * about 1 s), and the partial stroke of a 160 mA step (Appendix A). */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct step_metrics {
    double stroke_mm, t_Af, t_90, T_on, back_mm, xi_min, xi_max, xi_on;
    size_t i_on_end;
} step_metrics;

/* Runs a 10 s step from 38 mA to `peak_A` starting at t = 0 and measures it. */
static model_linear_result *run_step(const model_linear_params *p, double peak_A, const double *t,
                                     size_t n, const model_linear_options *o, double eps0,
                                     step_metrics *m)
{
    char spec[128];
    snprintf(spec, sizeof spec, "step:floor=0.038,peak=%.6g,start=0,width=10", peak_A);
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_linear_result *r = NULL;
    if (model_drive_parse(&d, spec, &err) || model_linear_simulate(p, &d, t, n, o, &r, &err)) {
        printf("%s\n", err.message);
        return NULL;
    }
    double dt = t[1] - t[0];
    m->i_on_end = (size_t)(10.0 / dt + 0.5) - 1;
    m->stroke_mm = (eps0 - r->strain[m->i_on_end]) * p->l0_m * 1e3;
    m->t_Af = m->t_90 = NAN;
    m->xi_min = 1, m->xi_max = 0;
    for (size_t i = 0; i < n; i++) {
        double T = r->sma->temperature_C[i];
        if (isnan(m->t_Af) && T >= 78.0) {
            double Tp = i ? r->sma->temperature_C[i - 1] : 21.0, tp = i ? t[i - 1] : 0.0;
            m->t_Af = tp + (78.0 - Tp) / (T - Tp) * (t[i] - tp);
        }
        if (isnan(m->t_90) && (eps0 - r->strain[i]) * p->l0_m * 1e3 >= 0.9 * m->stroke_mm)
            m->t_90 = t[i];
        m->xi_min = fmin(m->xi_min, r->sma->xi[i]);
        m->xi_max = fmax(m->xi_max, r->sma->xi[i]);
    }
    m->T_on = r->sma->temperature_C[m->i_on_end];
    m->xi_on = r->sma->xi[m->i_on_end];
    m->back_mm = (r->strain[n - 1] - eps0) * p->l0_m * 1e3;
    return r;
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

    model_linear_state s0;
    check_true("initial state", model_linear_initial(&p, 21.0, &s0, &err) == 0);
    check_near("sigma0 (MPa, spec 3.3: 73.4)", s0.sma.sigma_Pa * 1e-6, 73.4, 0.1);
    check_near("x0 (mm, spec 2.17: 12.42)", s0.x_m * 1e3, 12.42, 0.02);

    const double dt = 1e-3, T_end = 25.0;
    size_t n = (size_t)(T_end / dt + 0.5);
    double *t = malloc(n * sizeof *t);
    for (size_t i = 0; i < n; i++)
        t[i] = (double)(i + 1) * dt;
    model_linear_options o;
    model_linear_options_default(&o);
    o.t0_s = 0.0;
    double eps0 = s0.x_m / p.l0_m;

    step_metrics m;
    model_linear_result *r = run_step(&p, 0.198, t, n, &o, eps0, &m);
    if (!check_true("simulate 38 -> 198 mA", r != NULL))
        return check_exit_status();
    printf("198 mA: stroke %.4f mm, A_f passed after %.4f s, 90 %% stroke after %.3f s, T(10 s) %.3f C, "
           "switches %ld, steps %ld, max |sigma - (3.1)| %.3g Pa\n", m.stroke_mm, m.t_Af, m.t_90,
           m.T_on, r->mode_switches, r->cvode_steps, r->max_stress_residual_Pa);
    check_near("stroke (mm, seed 12 +- 1)", m.stroke_mm, 12.0, 1.0);
    check_near("stroke (mm, Appendix A: 12.18)", m.stroke_mm, 12.18, 0.1);
    check_near("time to A_f (s, 0.9 +- 0.3)", m.t_Af, 0.9, 0.3);
    check_near("90 % of the stroke (s, Appendix A: 1.87)", m.t_90, 1.87, 0.15);
    check_near("steady T at 10 s (C, spec 2.17: 98.6)", m.T_on, 98.6, 1.5);
    check_near("strain back after cooling (mm)", m.back_mm, 0.0, 0.05);
    check_true("xi within [0, 1]", m.xi_min >= 0.0 && m.xi_max <= 1.0);
    check_true("xi fully transformed (< 0.01) while on", m.xi_on < 0.01);
    check_true("heating in M->A, cooled back in A->M",
               r->sma->mode[m.i_on_end / 2] == MODEL_SMA_MA && r->sma->mode[n - 1] == MODEL_SMA_AM
               && r->mode_switches >= 1);
    check_below("xi continuous across every jump", r->max_jump_xi_change, 1e-12);
    check_below("stress drift vs (3.1) (MPa)", r->max_stress_residual_Pa * 1e-6, 0.1);
    model_linear_result_destroy(r);

    /* Appendix A, 38 -> 160 mA: T_ss below the stress-shifted peak, so only
     * a partial stroke: T >= 78 C after 2.75 s, 4.29 mm, T(10 s) 80.7 C. */
    r = run_step(&p, 0.160, t, n, &o, eps0, &m);
    if (!check_true("simulate 38 -> 160 mA", r != NULL))
        return check_exit_status();
    printf("160 mA: stroke %.4f mm, 78 C passed after %.4f s, T(10 s) %.3f C\n", m.stroke_mm, m.t_Af, m.T_on);
    check_near("160 mA stroke (mm, Appendix A: 4.29)", m.stroke_mm, 4.29, 0.3);
    check_near("160 mA time to 78 C (s, Appendix A: 2.75)", m.t_Af, 2.75, 0.2);
    check_near("160 mA T at 10 s (C, Appendix A: 80.7)", m.T_on, 80.7, 1.0);
    check_near("160 mA strain back after cooling (mm)", m.back_mm, 0.0, 0.05);
    model_linear_result_destroy(r);

    /* A physics failure mid-run (a NaN current from 1 s on) is an error that
     * names the time and the state, and no result is returned. */
    core_series *bad = core_series_create(3);
    bad->time_s[0] = 0.0, bad->time_s[1] = 1.0, bad->time_s[2] = 2.0;
    bad->value[0] = 0.198, bad->value[1] = 0.198, bad->value[2] = NAN;
    model_drive bd;
    model_drive_from_series(&bd, bad);
    core_error_clear(&err);
    r = NULL;
    int rc = model_linear_simulate(&p, &bd, t, 3000, &o, &r, &err);
    printf("     %s\n", err.message);
    check_true("NaN input: an error, no result", rc != 0 && r == NULL && err.status == CORE_EXIT_FAILURE);
    check_true("the error names the time and the state",
               strstr(err.message, "at t = ") && strstr(err.message, "T = ") && strstr(err.message, "sigma = "));
    core_series_destroy(bad);
    free(t);
    return check_exit_status();
}
