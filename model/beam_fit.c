/* beam_fit.c — the fabrication bend M_fab (2.26) and the Table 2.2
 * comparison (spec §1.6, §1.8). */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>

/* d/dkappa of the arc (2.16) at s, with the small-angle series near 0. */
static void arc_dkappa(double kappa, double s, double *dx, double *dy)
{
    double phi = kappa * s;
    if (fabs(phi) < 1e-3) {
        double s2 = s * s;
        *dx = -kappa * s2 * s / 3.0;
        *dy = s2 / 2.0 - kappa * kappa * s2 * s2 / 8.0;
        return;
    }
    double k2 = kappa * kappa;
    *dx = (phi * cos(phi) - sin(phi)) / k2;
    *dy = (phi * sin(phi) - (1.0 - cos(phi))) / k2;
}

typedef struct fit_data {
    size_t n;
    const double *s, *x, *y; /* m */
    double length;
} fit_data;

/* The least-squares stationarity condition d/dkappa sum |r_arc - r_j|^2 / 2 = 0,
 * made dimensionless with the beam length (unknown: kappa L). */
static int fit_gradient(const double *z, double *r, void *user)
{
    const fit_data *f = user;
    double kappa = z[0] / f->length, g = 0.0;
    for (size_t j = 0; j < f->n; j++) {
        double xm, ym, dx, dy;
        model_beam_arc(kappa, f->s[j], &xm, &ym, NULL);
        arc_dkappa(kappa, f->s[j], &dx, &dy);
        g += (xm - f->x[j]) * dx + (ym - f->y[j]) * dy;
    }
    r[0] = g / (f->length * f->length * f->length);
    return 0;
}

int model_static_fit_fab(const core_actuator *a, const double *x_mm, const double *y_mm,
                         double *moment_fab_Nm, core_error *err)
{
    size_t n = a->n_markers, used = 0;
    double *buf = malloc(3 * (n ? n : 1) * sizeof *buf);
    if (!buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "M_fab fit: out of memory");
    fit_data f = {0, buf, buf + n, buf + 2 * n, a->length_m};
    double num = 0.0, den = 0.0;
    for (size_t j = 0; j < n; j++) {
        double s = a->markers_mm[j] * 1e-3;
        if (!isfinite(x_mm[j]) || !isfinite(y_mm[j]) || s <= 0.0)
            continue;
        buf[used] = s;
        buf[n + used] = x_mm[j] * 1e-3;
        buf[2 * n + used] = y_mm[j] * 1e-3;
        /* Small-bend guess: y = kappa s^2/2 fitted linearly. */
        num += buf[2 * n + used] * s * s / 2.0;
        den += s * s * s * s / 4.0;
        used++;
    }
    f.n = used;
    if (!used) {
        free(buf);
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "M_fab fit: no tracked marker beyond the clamp in the first frame");
    }
    double z[1] = {num / den * a->length_m};
    beam_newton nw;
    int rc = beam_newton_create(&nw, 1, fit_gradient, &f, 0);
    if (!rc)
        rc = beam_newton_solve(&nw, z, 1e-13);
    beam_newton_destroy(&nw);
    free(buf);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "M_fab fit: KINSOL did not converge");
    double EJ = model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m);
    *moment_fab_Nm = EJ * z[0] / a->length_m;
    return 0;
}

void model_static_predict(const core_actuator *a, double moment_fab_Nm, double *initial_x_mm,
                          double *initial_y_mm, double *deformed_x_mm, double *deformed_y_mm)
{
    model_static_unimorph st;
    model_static_unimorph_solve(a, moment_fab_Nm, &st);
    double k_init = moment_fab_Nm / st.EJ_Nm2;
    for (size_t j = 0; j < a->n_markers; j++) {
        double s = a->markers_mm[j] * 1e-3, x, y;
        model_beam_arc(k_init, s, &x, &y, NULL);
        if (initial_x_mm)
            initial_x_mm[j] = x * 1e3;
        if (initial_y_mm)
            initial_y_mm[j] = y * 1e3;
        model_beam_arc(st.kappa_per_m, s, &x, &y, NULL);
        if (deformed_x_mm)
            deformed_x_mm[j] = x * 1e3;
        if (deformed_y_mm)
            deformed_y_mm[j] = y * 1e3;
    }
}

/* Per-marker distances between model and tracked markers (NaN skipped). */
static size_t marker_errors(size_t n, const double *mx, const double *my, const double *x,
                            const double *y, double *rms, double *mean, double *mse)
{
    size_t used = 0;
    double sum = 0.0, sum2 = 0.0;
    for (size_t j = 0; j < n; j++) {
        if (!isfinite(x[j]) || !isfinite(y[j]))
            continue;
        double d2 = (mx[j] - x[j]) * (mx[j] - x[j]) + (my[j] - y[j]) * (my[j] - y[j]);
        sum += sqrt(d2);
        sum2 += d2;
        used++;
    }
    *mean = used ? sum / used : NAN;
    *mse = used ? sum2 / used : NAN;
    *rms = used ? sqrt(sum2 / used) : NAN;
    return used;
}

int model_static_compare(const core_actuator *a, const double *first_x_mm,
                         const double *first_y_mm, const double *max_x_mm,
                         const double *max_y_mm, model_static_score *score, core_error *err)
{
    size_t n = a->n_markers;
    double m_fab;
    if (model_static_fit_fab(a, first_x_mm, first_y_mm, &m_fab, err))
        return -1;
    double *buf = malloc(4 * (n ? n : 1) * sizeof *buf);
    if (!buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "static comparison: out of memory");
    model_static_predict(a, m_fab, buf, buf + n, buf + 2 * n, buf + 3 * n);
    model_static_unimorph st;
    model_static_unimorph_solve(a, m_fab, &st);
    score->moment_fab_Nm = m_fab;
    score->moment_sma_Nm = st.moment_sma_Nm;
    double L_mm = a->length_m * 1e3;
    score->initial_markers = marker_errors(n, buf, buf + n, first_x_mm, first_y_mm,
                                           &score->initial_rms_mm, &score->initial_mean_mm,
                                           &score->initial_mse_mm2);
    score->deformed_markers = marker_errors(n, buf + 2 * n, buf + 3 * n, max_x_mm, max_y_mm,
                                            &score->deformed_rms_mm, &score->deformed_mean_mm,
                                            &score->deformed_mse_mm2);
    score->initial_percent = 100.0 * score->initial_rms_mm / L_mm;
    score->deformed_percent = 100.0 * score->deformed_rms_mm / L_mm;
    free(buf);
    return 0;
}
