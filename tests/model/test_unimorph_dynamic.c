/* test_unimorph_dynamic.c — the dynamic unimorph coupled to the hybrid SMA
 * model: the seed's step response against the independent quasi-static
 * reference of spec Appendix A / §2.17, return to rest, the convergence in
 * N and dt, and model.csv. */
#include "check.h"
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define N_T 1000 /* samples every 0.1 s over 100 s */

static model_unimorph_result *run(double h_m, size_t nodes, double dt, const char *wave,
                                  double *times, size_t n)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH); /* 100 mm, 12.7 x 0.102 mm, n_w = 2 */
    a.offset_m = h_m;
    core_error err;
    core_error_clear(&err);
    model_drive d;
    if (model_drive_parse(&d, wave, &err))
        printf("drive: %s\n", err.message);
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    o.nodes = nodes;
    o.dt_s = dt;
    o.ambient_C = 21.0;
    o.sigma0_Pa = 10e6; /* spec §2.17: the reference's taut wire, 10 MPa */
    model_unimorph_result *r = NULL;
    if (model_unimorph_simulate(&a, &d, times, n, &o, &r, &err))
        printf("simulate: %s\n", err.message);
    core_actuator_free(&a);
    return r;
}

static size_t at(double t)
{
    return (size_t)lround(t / 0.1);
}

/* 198 mA from 38 mA for 60 s (the seed's pulse), then 39 s at the floor, at the
 * seed's dt = 0.05 s (steady states are converged to 0.001 mm at it).
 * N = 51: the spatial error is below 0.01 mm (see the convergence test),
 * so the coarse grid keeps the test fast under ASan. */
static void test_step_response(double h_m, double want_deg, double *times)
{
    model_unimorph_result *r =
        run(h_m, 51, 0.05, "step:floor=0.038,peak=0.198,start=1,width=60", times, N_T);
    if (!check_true("simulation ran", r != NULL))
        return;
    char name[128];
    double rest = r->tip_angle_rad[0] * 180 / M_PI;
    double hot = r->tip_angle_rad[at(60.5)] * 180 / M_PI;
    double cold = r->tip_angle_rad[at(99.0)] * 180 / M_PI;
    printf("     h = %.3f mm: rest %.2f deg, t=60.5 s: %.2f deg, T %.1f C, sigma %.1f MPa, "
           "xi %.3f, tip (%.1f, %.1f) mm; after cooling %.2f deg; %ld steps, %ld Newton, "
           "%ld shooting passes, %ld switches\n", h_m * 1e3, rest, hot,
           r->sma->temperature_C[at(60.5)], r->sma->stress_Pa[at(60.5)] * 1e-6,
           r->sma->xi[at(60.5)], r->tip_x_mm[at(60.5)], r->tip_y_mm[at(60.5)], cold, r->steps,
           r->newton_iterations, r->evaluations, r->mode_switches);
    snprintf(name, sizeof name, "h = %.3f mm steady tip angle (deg) vs Appendix A", h_m * 1e3);
    check_near(name, hot, want_deg, 3.0);
    snprintf(name, sizeof name, "h = %.3f mm back to rest after cooling (deg)", h_m * 1e3);
    check_near(name, cold, rest, 1.0);
    check_true("mode AM after cooling", r->sma->mode[at(99.0)] == MODEL_SMA_AM);
    check_true("one switch MA -> AM on cooling", r->mode_switches >= 1);
    /* The tip sample equals the last node; the last marker sits at the tip. */
    size_t m = r->n_markers - 1;
    check_near("tip marker = tip (mm)", r->x_mm[at(60.5) * r->n_markers + m],
               r->tip_x_mm[at(60.5)], 1e-9);
    model_unimorph_result_destroy(r);
}

static double max_dev(const model_unimorph_result *a, const model_unimorph_result *b, double t0,
                      double t1, double *t_worst)
{
    double worst = 0;
    for (size_t k = at(t0); k <= at(t1); k++) {
        double e = hypot(a->tip_x_mm[k] - b->tip_x_mm[k], a->tip_y_mm[k] - b->tip_y_mm[k]);
        if (e > worst) {
            worst = e;
            if (t_worst)
                *t_worst = a->time_s[k];
        }
    }
    return worst;
}

/* Tip position at N = 51, 101, 201 and dt = 0.05, 0.025 s (the default)
 * for a 10 s pulse, against a fine reference (N = 101, dt = 0.05/16). */
static void test_convergence(double *times)
{
    const char *wave = "step:floor=0.038,peak=0.198,start=1,width=10";
    size_t n = at(20.0) + 1;
    model_unimorph_options def;
    model_unimorph_options_default(&def);
    check_near("default dt (s)", def.dt_s, 0.025, 0);
    model_unimorph_result *r51 = run(0.675e-3, 51, 0.025, wave, times, n);
    model_unimorph_result *r101 = run(0.675e-3, 101, 0.025, wave, times, n);
    model_unimorph_result *r201 = run(0.675e-3, 201, 0.025, wave, times, n);
    model_unimorph_result *s101 = run(0.675e-3, 101, 0.05, wave, times, n);
    model_unimorph_result *ref = run(0.675e-3, 101, 0.05 / 16, wave, times, n);
    if (!check_true("convergence runs", r51 && r101 && r201 && s101 && ref))
        return;
    double s1 = max_dev(r51, r201, 0, 20, NULL), s2 = max_dev(r101, r201, 0, 20, NULL);
    printf("     space (dt 0.025 s): max |tip(N) - tip(201)| N=51 %.4f mm, N=101 %.4f mm\n", s1,
           s2);
    check_below("N=101 vs N=201, max tip deviation over the run (mm)", s2, 0.1);
    double tw_seed = 0, tw_def = 0;
    double e_seed = max_dev(s101, ref, 0, 20, &tw_seed);
    double e_def = max_dev(r101, ref, 0, 20, &tw_def);
    double e_halved = max_dev(s101, r101, 0, 20, NULL);
    double e_hold = max_dev(s101, ref, 9, 11, NULL), e_rest = max_dev(s101, ref, 18, 20, NULL);
    printf("     time (N=101), max |tip - tip(dt/16)|: dt=0.05 %.3f mm (t = %.1f s), dt=0.025 "
           "%.3f mm (t = %.1f s); |tip(0.05) - tip(0.025)| %.3f mm; dt=0.05 in the hold %.4f mm, "
           "at rest %.4f mm\n", e_seed, tw_seed, e_def, tw_def, e_halved, e_hold, e_rest);
    check_below("default (N=101, dt=0.025) vs converged, max over the run (mm)", e_def, 0.1);
    check_below("seed dt=0.05 in the hold (mm)", e_hold, 0.1);
    check_below("seed dt=0.05 after cooling (mm)", e_rest, 0.1);
    /* Convergent in time (kinks restart with backward Euler; measured 0.56). */
    check_below("temporal error ratio (dt/2 vs dt)", e_def / e_seed, 0.75);
    model_unimorph_result_destroy(r51);
    model_unimorph_result_destroy(r101);
    model_unimorph_result_destroy(r201);
    model_unimorph_result_destroy(s101);
    model_unimorph_result_destroy(ref);
}

static int count_rows(void *user, size_t line, size_t n_fields, const char *const *fields,
                      core_error *err)
{
    (void)line, (void)fields, (void)err;
    size_t *c = user;
    c[0]++;
    c[1] = n_fields;
    return 0;
}

static void test_csv(double *times)
{
    model_unimorph_result *r = run(0.675e-3, 21, 0.05,
                                   "step:floor=0.038,peak=0.198,start=0.2,width=0.5", times, 11);
    if (!check_true("short run", r != NULL))
        return;
    char dir[] = "/tmp/smalab_unimorph_XXXXXX";
    if (!mkdtemp(dir))
        return;
    char path[256];
    snprintf(path, sizeof path, "%s/model.csv", dir);
    core_error err;
    core_error_clear(&err);
    check_true("model.csv written", model_unimorph_write_csv(r, path, &err) == 0);
    size_t c[2] = {0, 0};
    core_csv_read(path, count_rows, c, &err);
    check_true("model.csv rows = 1 + times x markers", c[0] == 1 + 11 * r->n_markers);
    check_true("model.csv has 5 columns", c[1] == 5);
    unlink(path);
    rmdir(dir);
    model_unimorph_result_destroy(r);
}

static void test_bad_input(double *times)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    a.markers_mm[3] = 150.0; /* beyond the 100 mm beam */
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=1,width=1", &err);
    model_unimorph_result *r = NULL;
    int rc = model_unimorph_simulate(&a, &d, times, 5, NULL, &r, &err);
    check_true("marker beyond the beam is a usage error", rc != 0 && err.status == 2 && !r);
    core_actuator_free(&a);
}

/* A current that turns NaN at t > 1 s (a broken log): the step cannot
 * converge at any dt; it is retried with smaller steps, then the failure
 * names its time and leaves no result. */
static void test_failure_reported(double *times)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    core_series *cur = core_series_create(3);
    cur->time_s[0] = 0, cur->time_s[1] = 1, cur->time_s[2] = 2;
    cur->value[0] = cur->value[1] = 0.038;
    cur->value[2] = NAN;
    model_drive d;
    model_drive_from_series(&d, cur);
    core_error err;
    core_error_clear(&err);
    model_unimorph_result *r = NULL;
    int rc = model_unimorph_simulate(&a, &d, times, 30, NULL, &r, &err);
    printf("     %s\n", err.message);
    check_true("non-converging step is an error with no result", rc != 0 && !r &&
                                                                     err.status == 1);
    /* Retried down to dt/16 = 1.5625 ms: the first failing substep ends at
     * 1 + 0.025/16 s. */
    check_true("the error names the failing (sub)step's time",
               strstr(err.message, "t = 1.00156 s") != NULL);
    core_series_destroy(cur);
    core_actuator_free(&a);
}

int main(void)
{
    double *times = malloc(N_T * sizeof *times);
    for (int k = 0; k < N_T; k++)
        times[k] = 0.1 * k;
    test_step_response(0.675e-3, 78.7, times);
    test_step_response(1.00e-3, 99.3, times);
    test_convergence(times);
    test_csv(times);
    test_bad_input(times);
    test_failure_reported(times);
    free(times);
    return check_exit_status();
}
