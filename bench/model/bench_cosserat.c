/* bench_cosserat.c — the dynamic Cosserat unimorph coupled to the SMA model:
 * time per BDF-alpha step at N = 40, 100, 200 and the real-time factor of
 * the seed's 60 s step response (N = 101, dt = 0.05 s), against
 *  - the anchor: a published C++ implementation of the same BDF-alpha
 *    shooting method (3-D, 6 unknowns), 146 us per step at N = 100 on this
 *    class of machine (issue 7);
 *  - our own naive baseline in the same run: a fresh finite-difference
 *    Jacobian at every step and a cold start from the initial state.
 * Goal: <= 40 us per step at N = 100 and >= 200x real time. */
#include "model.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct measured {
    double seconds, us_per_step, newton_per_step, passes_per_step, tip_angle_deg;
    long steps;
} measured;

/* The seed's h = 0.675 mm unimorph, 38 -> 198 mA at t = 1 s for 60 s;
 * sampled at 100 Hz over 0..60 s (the simulated span). Best of `reps`. */
static int run(size_t nodes, double dt, int naive, int reps, measured *m)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=1,width=60", &err);
    size_t n = 6001;
    double *times = malloc(n * sizeof *times);
    for (size_t k = 0; k < n; k++)
        times[k] = 0.01 * (double)k;
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    o.nodes = nodes;
    o.dt_s = dt;
    o.sigma0_Pa = 10e6;
    o.naive_newton = naive;
    m->seconds = INFINITY;
    int rc = 0;
    for (int r = 0; r < reps && !rc; r++) {
        model_unimorph_result *res = NULL;
        double t0 = now_s();
        rc = model_unimorph_simulate(&a, &d, times, n, &o, &res, &err);
        double el = now_s() - t0;
        if (rc) {
            fprintf(stderr, "bench_cosserat: %s\n", err.message);
            break;
        }
        if (el < m->seconds) {
            m->seconds = el;
            m->steps = res->steps;
            m->us_per_step = 1e6 * el / (double)res->steps;
            m->newton_per_step = (double)res->newton_iterations / (double)res->steps;
            m->passes_per_step = (double)res->evaluations / (double)res->steps;
            m->tip_angle_deg = res->tip_angle_rad[n - 1] * 180 / M_PI;
        }
        model_unimorph_result_destroy(res);
    }
    free(times);
    core_actuator_free(&a);
    return rc;
}

int main(void)
{
    const double anchor_us = 146.0;
    static const size_t nodes[3] = {40, 100, 200};
    printf("bench_cosserat: seed unimorph (h 0.675 mm), 198 mA step, 60 s simulated, "
           "dt 0.05 s, BDF-alpha -0.2\n");
    printf("%6s %12s %10s %12s %10s %10s %12s %12s\n", "N", "us/step", "Newton/st",
           "passes/st", "naive us", "naive/ours", "anchor/ours", "tip deg");
    double us100 = NAN;
    for (int i = 0; i < 3; i++) {
        measured ours, naive;
        if (run(nodes[i], 0.05, 0, 7, &ours) || run(nodes[i], 0.05, 1, 1, &naive))
            return 1;
        printf("%6zu %12.2f %10.2f %12.2f %10.2f %10.2f %12.2f %12.3f\n", nodes[i],
               ours.us_per_step, ours.newton_per_step, ours.passes_per_step, naive.us_per_step,
               naive.us_per_step / ours.us_per_step, anchor_us / ours.us_per_step,
               ours.tip_angle_deg);
        if (nodes[i] == 100)
            us100 = ours.us_per_step;
    }
    measured seed, seed_naive;
    if (run(101, 0.05, 0, 7, &seed) || run(101, 0.05, 1, 1, &seed_naive))
        return 1;
    double rtf = 60.0 / seed.seconds, rtf_naive = 60.0 / seed_naive.seconds;
    printf("seed 60 s step response, N = 101, dt = 0.05 s: %.4f s wall (%ld steps, "
           "%.2f us/step) = %.0fx real time; naive baseline %.4f s = %.0fx (ours %.1fx faster)\n",
           seed.seconds, seed.steps, seed.us_per_step, rtf, seed_naive.seconds, rtf_naive,
           seed_naive.seconds / seed.seconds);
    printf("goal <= 40 us/step at N = 100: %s (%.2f us, %.1fx faster than the 146 us anchor)\n",
           us100 <= 40.0 ? "met" : "NOT met", us100, anchor_us / us100);
    printf("goal >= 200x real time: %s (%.0fx)\n", rtf >= 200 ? "met" : "NOT met", rtf);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("peak memory (max RSS): %.1f MB\n", (double)ru.ru_maxrss / 1024.0);
    return 0;
}
