/* heat_step.h — the heating step the beam tests drive the dynamic unimorph
 * with (38 -> 198 mA from 0.5 s for 30 s, sigma0 = 10 MPa taut wire). */
#ifndef SMALAB_TESTS_HEAT_STEP_H
#define SMALAB_TESTS_HEAT_STEP_H

#include "model.h"

#include <stdio.h>

/* Simulates actuator `a` at `nodes` nodes and samples it at `times`; NULL
 * (the error printed) on failure. The caller destroys the result. */
static inline model_unimorph_result *heat_step(const core_actuator *a, const double *times,
                                               size_t n, size_t nodes)
{
    model_drive d;
    core_error err;
    core_error_clear(&err);
    model_drive_parse(&d, "step:floor=0.038,peak=0.198,start=0.5,width=30", &err);
    model_unimorph_options o;
    model_unimorph_options_default(&o);
    o.sigma0_Pa = 10e6;
    o.nodes = nodes;
    model_unimorph_result *res = NULL;
    if (model_unimorph_simulate(a, &d, times, n, &o, &res, &err))
        printf("     %s\n", err.message);
    return res;
}

#endif
