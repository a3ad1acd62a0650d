/* unimorph_rest.c — the fabrication moment fitted against the dynamic
 * model's own rest state (model_unimorph_fit_rest_moment). */
#include "model.h"

#include <math.h>

/* The model's tip angle at `t_s`, after `preroll_s` of simulation, for the
 * fabrication moment `moment_Nm`. */
static int rest_tip_angle(const core_actuator *a, const model_drive *drive,
                          const model_unimorph_options *base, double t_s, double preroll_s,
                          double moment_Nm, double *theta_rad, core_error *err)
{
    model_unimorph_options opt = *base;
    opt.moment_fab_Nm = moment_Nm;
    opt.t0_s = t_s - preroll_s;
    model_unimorph_result *r = NULL;
    if (model_unimorph_simulate(a, drive, &t_s, 1, &opt, &r, err))
        return -1;
    *theta_rad = r->tip_angle_rad[0];
    model_unimorph_result_destroy(r);
    return 0;
}

int model_unimorph_fit_rest_moment(const core_actuator *a, const double *x_mm, const double *y_mm,
                                   const model_drive *drive, double t_rest_s, double preroll_s,
                                   const model_unimorph_options *options, double *moment_Nm,
                                   core_error *err)
{
    double fitted;
    if (model_static_fit_fab(a, x_mm, y_mm, &fitted, err)) /* (2.26) */
        return -1;
    double EJ = model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m);
    double target = fitted * a->length_m / EJ; /* (2.15): tip angle of the fitted arc */
    double m0 = 0, m1 = fitted, g0, g1;
    if (rest_tip_angle(a, drive, options, t_rest_s, preroll_s, m0, &g0, err) ||
        rest_tip_angle(a, drive, options, t_rest_s, preroll_s, m1, &g1, err))
        return -1;
    g0 -= target;
    g1 -= target;
    for (int i = 0; i < 12 && fabs(g1) > 1e-6 && g1 != g0; i++) {
        double m2 = m1 - g1 * (m1 - m0) / (g1 - g0), g2;
        if (rest_tip_angle(a, drive, options, t_rest_s, preroll_s, m2, &g2, err))
            return -1;
        m0 = m1;
        g0 = g1;
        m1 = m2;
        g1 = g2 - target;
    }
    *moment_Nm = m1;
    return 0;
}
