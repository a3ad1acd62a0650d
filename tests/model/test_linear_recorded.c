/* test_linear_recorded.c — the linear actuator driven by a recorded-style
 * current (a series with 1 ms edges, as a logger sees a step) must follow
 * the same path as the synthetic step it samples. Reference: the waveform
 * drive, which restarts CVODE exactly at the edges. Before the guards
 * covered every sign the switching rule reads, the series run never left
 * the heating mode: the bias mass rang, guard_A stayed positive while
 * guard_M passed the dead band, and the wire "cooled" back along the
 * heating curve (stress ringing 68-78 MPa, xi 0.73 at 78 °C). */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>

int main(void)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_linear_params p;
    model_linear_params_init(&p, &a, 21.0);
    core_actuator_free(&a);
    core_error err;
    core_error_clear(&err);

    core_series *s = core_series_create(6);
    const double ts[6] = {0.0, 1.0, 1.001, 4.0, 4.001, 8.0};
    const double is[6] = {0.038, 0.038, 0.198, 0.198, 0.038, 0.038};
    for (size_t k = 0; k < 6; k++) {
        s->time_s[k] = ts[k];
        s->value[k] = is[k];
    }
    model_drive recorded, step;
    model_drive_from_series(&recorded, s);
    model_drive_parse(&step, "step:floor=0.038,peak=0.198,start=1.0005,width=3", &err);

    const size_t n = 800;
    double *t = malloc(n * sizeof *t);
    for (size_t i = 0; i < n; i++)
        t[i] = 0.01 * (double)(i + 1);
    model_linear_options o;
    model_linear_options_default(&o);
    o.t0_s = 0.0;
    model_linear_result *rr = NULL, *rs = NULL;
    check_true("recorded drive runs", model_linear_simulate(&p, &recorded, t, n, &o, &rr, &err) == 0);
    check_true("step drive runs", model_linear_simulate(&p, &step, t, n, &o, &rs, &err) == 0);
    if (!rr || !rs) {
        printf("%s\n", err.message);
        return 1;
    }
    double max_strain = 0.0, max_xi = 0.0;
    for (size_t i = 0; i < n; i++) {
        max_strain = fmax(max_strain, fabs(rr->strain[i] - rs->strain[i]));
        max_xi = fmax(max_xi, fabs(rr->sma->xi[i] - rs->sma->xi[i]));
    }
    check_true("recorded drive leaves the heating mode", rr->mode_switches >= 1);
    check_below("max |strain difference| (1 ms edges vs exact step)", max_strain, 2e-5);
    check_below("max |xi difference|", max_xi, 5e-3);
    check_near("martensite again after cooling", rr->sma->xi[n - 1], 1.0, 1e-3);

    model_linear_result_destroy(rr);
    model_linear_result_destroy(rs);
    core_series_destroy(s);
    free(t);
    return check_exit_status();
}
