/* bench_linear — 100 s of the seed's linear actuator under the seed's
 * trapezoid (38 -> 200 mA, 8 s rise, 10 s hold, 8 s fall), sampled at
 * 100 Hz as the pipeline asks. Ours: CVODE BDF with root-found switches
 * (model_linear_simulate). Baseline in the same run: the spec's reference
 * method, fixed-step RK4 at dt = 1e-4 s on the same rates with the
 * switching rule tested after every step. Goal: <= 10 ms (>= 10^4 x real
 * time) on one core. Usage: bench_linear [REPS [RTOL]]. Prints times, the ratio, steps, switches, the strain
 * difference between the two, and peak memory. */
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts); /* CPU time: the machine is shared */
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct y4 {
    double T, s, x, v;
} y4;

static int rates(const model_linear_params *p, model_linear_state *st, y4 y, double I, y4 *dy,
                 model_sma_rates *r)
{
    st->sma.T_C = y.T, st->sma.sigma_Pa = y.s, st->x_m = y.x, st->v_m_s = y.v;
    core_error err;
    if (model_linear_rates(p, st, I, r, &dy->x, &dy->v, &err)) {
        fprintf(stderr, "bench_linear: %s\n", err.message);
        return -1;
    }
    dy->T = r->dT_dt, dy->s = r->dsigma_dt;
    return 0;
}

static y4 axpy(y4 a, double h, y4 b)
{
    return (y4){a.T + h * b.T, a.s + h * b.s, a.x + h * b.x, a.v + h * b.v};
}

/* Fixed-step RK4, the hybrid rule checked after each step (HyEQ-style). */
static int rk4(const model_linear_params *p, const model_drive *d, double t_end, double dt,
               const double *times, size_t n, double *strain, long *switches)
{
    model_linear_state st;
    core_error err;
    if (model_linear_initial(p, p->sma.ambient_C, &st, &err))
        return -1;
    y4 y = {st.sma.T_C, st.sma.sigma_Pa, st.x_m, st.v_m_s};
    long steps = (long)(t_end / dt + 0.5);
    size_t k = 0;
    *switches = 0;
    for (long i = 0; i < steps; i++) {
        double t = (double)i * dt;
        y4 k1, k2, k3, k4;
        model_sma_rates r;
        if (rates(p, &st, y, model_drive_current(d, t), &k1, &r)
            || rates(p, &st, axpy(y, 0.5 * dt, k1), model_drive_current(d, t + 0.5 * dt), &k2, &r)
            || rates(p, &st, axpy(y, 0.5 * dt, k2), model_drive_current(d, t + 0.5 * dt), &k3, &r)
            || rates(p, &st, axpy(y, dt, k3), model_drive_current(d, t + dt), &k4, &r))
            return -1;
        y4 yn = {y.T + dt / 6 * (k1.T + 2 * k2.T + 2 * k3.T + k4.T),
                 y.s + dt / 6 * (k1.s + 2 * k2.s + 2 * k3.s + k4.s),
                 y.x + dt / 6 * (k1.x + 2 * k2.x + 2 * k3.x + k4.x),
                 y.v + dt / 6 * (k1.v + 2 * k2.v + 2 * k3.v + k4.v)};
        double t1 = t + dt;
        while (k < n && times[k] <= t1 + 1e-12) { /* linear interpolation to the sample */
            double f = (times[k] - t) / dt;
            strain[k++] = (y.x + f * (yn.x - y.x)) / p->l0_m;
        }
        y = yn;
        y4 dy;
        if (rates(p, &st, y, model_drive_current(d, t1), &dy, &r))
            return -1;
        model_sma_mode to = model_sma_switch(&p->sma, st.sma.mode, r.guard_A, r.guard_M, 1e-3);
        if (to != st.sma.mode) {
            model_sma_state_update(&p->sma, &st.sma);
            model_sma_jump(&p->sma, &st.sma, to);
            (*switches)++;
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 20;
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_LINEAR);
    model_linear_params p;
    model_linear_params_init(&p, &a, 21.0);
    core_actuator_free(&a); /* the parameters hold copies */
    core_error err;
    core_error_clear(&err);
    model_drive d;
    model_drive_parse(&d, "trapezoid:floor=0.038,peak=0.2,start=2,rise=8,hold=10,fall=8", &err);
    const double T_end = 100.0;
    size_t n = 10000;
    double *t = malloc(n * sizeof *t), *rk = malloc(n * sizeof *rk);
    for (size_t i = 0; i < n; i++)
        t[i] = (double)(i + 1) * 0.01;
    model_linear_options o;
    model_linear_options_default(&o);
    o.t0_s = 0.0;
    if (argc > 2)
        o.rtol = atof(argv[2]);

    double best = INFINITY;
    model_linear_result *r = NULL;
    for (int k = 0; k < reps; k++) {
        model_linear_result_destroy(r);
        double t0 = now_s();
        if (model_linear_simulate(&p, &d, t, n, &o, &r, &err)) {
            fprintf(stderr, "bench_linear: %s\n", err.message);
            return 1;
        }
        double el = now_s() - t0;
        best = el < best ? el : best;
    }
    double t0 = now_s();
    long rk_switches;
    if (rk4(&p, &d, T_end, 1e-4, t, n, rk, &rk_switches))
        return 1;
    double rk_time = now_s() - t0;
    double ss = 0, stroke = 0;
    for (size_t i = 0; i < n; i++) {
        ss += (r->strain[i] - rk[i]) * (r->strain[i] - rk[i]);
        stroke = fmax(stroke, (r->strain[0] - r->strain[i]) * p.l0_m * 1e3);
    }
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("bench_linear: 100 s, trapezoid 38->200 mA, 10000 samples at 100 Hz\n");
    printf("  CVODE BDF (ours): %.3f ms (best of %d), real-time factor %.0fx, %ld steps, %ld mode switches\n",
           best * 1e3, reps, T_end / best, r->cvode_steps, r->mode_switches);
    printf("  RK4 dt=1e-4 (baseline): %.1f ms, real-time factor %.0fx, 1000000 steps, %ld mode switches\n",
           rk_time * 1e3, T_end / rk_time, rk_switches);
    printf("  speed-up vs RK4: %.1fx; strain RMS difference %.3g (%.4f mm); stroke %.3f mm\n",
           rk_time / best, sqrt(ss / (double)n), sqrt(ss / (double)n) * p.l0_m * 1e3, stroke);
    printf("  goal <= 10 ms: %s\n", best <= 0.010 ? "reached" : "NOT reached");
    printf("  peak memory (max RSS): %ld kB\n", ru.ru_maxrss);
    model_linear_result_destroy(r);
    free(t);
    free(rk);
    return 0;
}
