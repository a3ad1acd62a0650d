/* score.c — a recording scored under an actuator (score/'s definitions:
 * the numbers `smalab run` puts in scores.json). */
#include "fit_internal.h"
#include "score.h"

#include <math.h>
#include <stdlib.h>

int fit_apply(const fit_param *params, size_t n, const double *values, core_actuator *a,
              double *ambient_C, core_error *err)
{
    for (size_t i = 0; i < n; i++)
        if (fit_param_set(params[i].def, a, ambient_C, values[i], err))
            return -1;
    return 0;
}

int fit_score(const fit_recording *r, const fit_param *params, size_t n, const double *values,
              fit_scores *out, core_error *err)
{
    size_t nf = r->n_frames, nm = r->n_markers;
    int linear = r->actuator.type == CORE_ACTUATOR_LINEAR;
    double *buf = malloc((linear ? 2 * nf : 2 * nf * nm) * sizeof *buf + 1);
    if (!buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    out->config_rmse_mm = out->ee_rmse_mm = out->strain_rmse = NAN;
    out->frames_scored = 0;
    int rc = linear ? fit_model_frames(r, params, n, values, NULL, NULL, buf, buf + nf, err)
                    : fit_model_frames(r, params, n, values, buf, buf + nf * nm, NULL, NULL, err);
    score_result *s = NULL;
    if (!rc)
        s = linear ? score_result_create_strain(nf, r->time_s, buf + nf, buf,
                                                r->actuator.wire_length_m * 1e3, err)
                   : score_result_create_beam(nf, nm, r->time_s, r->x_mm, r->y_mm, buf,
                                              buf + nf * nm, err);
    if (s) {
        out->frames_scored = s->frames_scored;
        if (linear)
            out->strain_rmse = s->strain_rmse;
        else {
            out->config_rmse_mm = s->config_rmse_mm_mean;
            out->ee_rmse_mm = s->end_effector_rmse_mm;
        }
    }
    score_result_destroy(s);
    free(buf);
    return rc || !s ? -1 : 0;
}
