/* motion.c — the kinematic stand-in for the actuator (see samples.h).
 *
 * It is not physics: it is a smooth, plausible motion with the right
 * amplitude and time scales, used while (or where) the project's model is
 * not available or fails. */
#include "samples_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Lag time constants of the stand-in, s. Heating is faster than cooling,
 * as for a thin NiTi wire in still air. */
#define TAU_HEAT_S 0.6
#define TAU_COOL_S 1.5
/* Steady wire temperature at the peak current, °C (above A_f = 78 °C). */
#define T_PEAK_C 95.0

double samples_wave_current(const samples_wave *w, double t)
{
    return model_drive_current(&w->drive, t);
}

/* Normalised Joule drive: 0 at the floor current, 1 at the peak. */
static double joule_drive(const samples_wave *w, double current_A)
{
    double lo = w->floor_A * w->floor_A, hi = w->peak_A * w->peak_A;
    double u = (current_A * current_A - lo) / (hi - lo);
    return u < 0 ? 0 : u > 1 ? 1 : u;
}

int samples_motion_run(samples_motion *m, const samples_wave *w, double t0_s, double dt_s,
                       size_t n, double ambient_C, core_error *err)
{
    memset(m, 0, sizeof *m);
    m->activation = malloc(n * sizeof *m->activation);
    m->temperature_C = malloc(n * sizeof *m->temperature_C);
    if (!m->activation || !m->temperature_C) {
        samples_motion_free(m);
        return core_error_set(err, CORE_EXIT_FAILURE, "sample motion: out of memory");
    }
    m->n = n;
    m->t0_s = t0_s;
    m->dt_s = dt_s;
    m->ambient_C = ambient_C;
    const double heat = 1.0 - exp(-dt_s / TAU_HEAT_S), cool = 1.0 - exp(-dt_s / TAU_COOL_S);
    double a = 0.0, T = ambient_C;
    for (size_t i = 0; i < n; i++) {
        /* Exact update of da/dt = (u - a)/tau over a step with the drive held. */
        double t = t0_s + (double)i * dt_s;
        double I = samples_wave_current(w, t);
        double u = joule_drive(w, I);
        a += (u - a) * (u > a ? heat : cool);
        double T_ss = ambient_C + (I / w->peak_A) * (I / w->peak_A) * (T_PEAK_C - ambient_C);
        T += (T_ss - T) * (T_ss > T ? heat : cool);
        m->activation[i] = a;
        m->temperature_C[i] = T;
    }
    return 0;
}

void samples_motion_free(samples_motion *m)
{
    free(m->activation);
    free(m->temperature_C);
    memset(m, 0, sizeof *m);
}
