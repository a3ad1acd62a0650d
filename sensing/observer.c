/* The hybrid model sample by sample (sensing_physics_stream_*): the coupled
 * unimorph stepped on its own grid with a causal current, read out at each
 * sample; with the observer, an extended Kalman filter of the wire's state
 * x = (T, xi) corrects it at each grid point from the measured R_tot.
 *
 * The filter: between grid points the model itself is the state transition
 * (the Cosserat rod, the stress and the phase kinetics follow the state);
 * its Jacobian F = dx(g + dt)/dx(g) and the tip's J = dtip(g + dt)/dx(g) are
 * finite differences of two perturbed copies stepped alongside; the prior
 * covariance is F P F' + Q dt. The measurement is h(x) = R_model(T, xi) +
 * bias with H from the resistivity law (3.14)-(3.16) at the present geometry.
 * The tip's covariance is J P J' of the posterior it was stepped from. */
#include "observer_internal.h"

#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { N_STATE = 2, MAX_MARKERS = 64 };
/* x = (T °C, c): the wire temperature (the martensite fraction follows it
 * through the phase kinetics, its history variable kept) and c, the scale
 * of the convection coefficient, a parameter the as-built wire need not
 * share with the model (a random walk) */
static const double DELTA[N_STATE] = {0.1, 0.02}; /* finite-difference steps */
static const double P0[N_STATE] = {1.0, 0.04};    /* at rest: (1 °C)^2, (20 %)^2 */
static const double SCALE_MIN = 0.25, SCALE_MAX = 4.0;
static const double GATE_NIS = 9.0;

typedef struct level {
    model_unimorph_state st;
    double t, c; /* time, convection scale */
    double tip_cov[4]; /* tip x, y covariance, mm^2 (observer) */
    double x_mm[MAX_MARKERS], y_mm[MAX_MARKERS];
} level;

struct sensing_physics_stream {
    const core_actuator *a;
    model_unimorph_options opt;
    sensing_observer_params op;
    double marker_s[MAX_MARKERS];
    size_t nm;
    model_unimorph_stepper *cur, *next, *probe;
    int started;
    double t_prev, I_prev, R_prev; /* the last sample */
    double I_g;                    /* the current of the step from cur to next */
    level lc, ln;                  /* read-outs of cur and next */
    double x[N_STATE], P[N_STATE * N_STATE]; /* posterior at cur */
    double Pn[N_STATE * N_STATE];            /* prior at next */
};

sensing_physics_stream *sensing_physics_stream_create(const core_actuator *a, double ambient_C,
                                                      const sensing_observer_params *op,
                                                      const double *marker_s_m, size_t n_markers,
                                                      core_error *err)
{
    if (a->type == CORE_ACTUATOR_LINEAR || n_markers > MAX_MARKERS) {
        core_error_set(err, CORE_EXIT_USAGE, "sensing: the hybrid model needs a beam actuator "
                       "(unimorph or series) and at most %d markers", MAX_MARKERS);
        return NULL;
    }
    sensing_physics_stream *s = calloc(1, sizeof *s);
    if (!s) {
        core_error_set(err, CORE_EXIT_FAILURE, "sensing: out of memory");
        return NULL;
    }
    s->a = a;
    model_unimorph_options_default(&s->opt);
    s->opt.ambient_C = ambient_C;
    /* Physics features: no fabrication bend, the rest shape is left to the
     * learned residual, so that training and a camera-less prediction treat
     * it alike. */
    s->opt.moment_fab_Nm = 0.0;
    if (op)
        s->op = *op;
    s->opt.moment_fab_Nm = s->op.moment_fab_Nm; /* the observer's own, fitted */
    s->nm = n_markers;
    if (n_markers)
        memcpy(s->marker_s, marker_s_m, n_markers * sizeof *marker_s_m);
    return s;
}

void sensing_physics_stream_destroy(sensing_physics_stream *s)
{
    if (!s)
        return;
    model_unimorph_stepper_destroy(s->cur);
    model_unimorph_stepper_destroy(s->next);
    model_unimorph_stepper_destroy(s->probe);
    free(s);
}

static void read_level(const sensing_physics_stream *s, const model_unimorph_stepper *m,
                       level *lv)
{
    model_unimorph_stepper_state(m, &lv->st);
    lv->t = model_unimorph_stepper_time(m);
    lv->c = model_unimorph_stepper_convection_scale(m);
    model_unimorph_stepper_points(m, s->marker_s, s->nm, lv->x_mm, lv->y_mm);
}

static void state_of(const level *lv, double *x)
{
    x[0] = lv->st.temperature_C;
    x[1] = lv->c;
}

/* One probe of the filter: cur with state component i moved by DELTA[i],
 * stepped like next; the columns i of F and J. */
static void probe_column(sensing_physics_stream *s, int i, double *F, double *J)
{
    double actual = DELTA[i];
    model_unimorph_stepper_copy(s->probe, s->cur);
    if (i == 0)
        model_unimorph_stepper_set_thermal(s->probe, s->x[0] + actual, NAN);
    else
        model_unimorph_stepper_set_convection_scale(s->probe, s->x[1] + actual);
    core_error err;
    core_error_clear(&err);
    for (int r = 0; r < N_STATE; r++)
        F[r * N_STATE + i] = 0.0;
    J[i] = J[N_STATE + i] = 0.0;
    if (model_unimorph_stepper_step(s->probe, s->I_g, &err))
        return; /* no column */
    level lp;
    read_level(s, s->probe, &lp);
    double xp[N_STATE], xn[N_STATE];
    state_of(&lp, xp);
    state_of(&s->ln, xn);
    for (int r = 0; r < N_STATE; r++)
        F[r * N_STATE + i] = (xp[r] - xn[r]) / actual;
    J[i] = (lp.st.tip_x_mm - s->ln.st.tip_x_mm) / actual;
    J[N_STATE + i] = (lp.st.tip_y_mm - s->ln.st.tip_y_mm) / actual;
}

/* next = cur stepped with I_g; with the observer the prior covariance and
 * the tip's covariance there. */
static int predict_next(sensing_physics_stream *s, core_error *err)
{
    model_unimorph_stepper_copy(s->next, s->cur);
    if (model_unimorph_stepper_step(s->next, s->I_g, err))
        return -1;
    read_level(s, s->next, &s->ln);
    if (!s->op.enabled)
        return 0;
    double F[N_STATE * N_STATE], J[2 * N_STATE];
    for (int i = 0; i < N_STATE; i++)
        probe_column(s, i, F, J);
    double dt = model_unimorph_stepper_dt(s->cur);
    double Q[N_STATE * N_STATE] = {s->op.q_T_C2_s * dt, 0.0, 0.0, s->op.q_scale_s * dt};
    memcpy(s->Pn, s->P, sizeof s->Pn);
    sensing_ekf_predict(N_STATE, F, Q, s->Pn);
    sensing_ekf_project(N_STATE, 2, J, s->P, s->ln.tip_cov);
    return 0;
}

static double lerp_at(double t0, double y0, double t1, double y1, double t)
{
    return t1 > t0 ? y0 + (y1 - y0) * (t - t0) / (t1 - t0) : y1;
}

/* The measurement update at cur's grid point from R_tot there. */
static void correct(sensing_physics_stream *s, double z, sensing_physics_out *out)
{
    const model_unimorph_state *st = &s->lc.st;
    double T = st->temperature_C;
    /* (3.14)-(3.16) with xi from the kinetics at T; h_c acts through the
     * dynamics only */
    double H[N_STATE] = {model_unimorph_stepper_resistance_at(s->cur, T + 0.5, NAN) -
                             model_unimorph_stepper_resistance_at(s->cur, T - 0.5, NAN),
                         0.0};
    double nu = z - (st->resistance_ohm + s->op.bias_ohm), R = s->op.r_var_ohm2, nis;
    state_of(&s->lc, s->x);
    double S = H[0] * H[0] * s->P[0] + R; /* H = (H_T, 0) */
    /* innovation gate: beyond 3 sigma the linearisation is not to be trusted
     * (R(T) along the kinetics has two branches); the step is the model's */
    if (!isfinite(nu) || nu * nu > GATE_NIS * S ||
        sensing_ekf_update(N_STATE, 1, s->x, s->P, H, &nu, &R, &nis))
        return;
    s->x[1] = fmin(SCALE_MAX, fmax(SCALE_MIN, s->x[1]));
    model_unimorph_stepper_set_thermal(s->cur, s->x[0], NAN);
    model_unimorph_stepper_set_convection_scale(s->cur, s->x[1]);
    model_unimorph_stepper_state(s->cur, &s->lc.st);
    s->lc.c = s->x[1];
    state_of(&s->lc, s->x); /* what the model could take */
    out->nis += nis;
    out->n_updates++;
}

/* Moves cur to every grid point up to t (the new sample), updating there. */
static int advance(sensing_physics_stream *s, double t, double I, double Rm,
                   sensing_physics_out *out, core_error *err)
{
    double dt = model_unimorph_stepper_dt(s->cur);
    while (s->ln.t <= t + 1e-9 * dt) {
        model_unimorph_stepper *tmp = s->cur;
        s->cur = s->next;
        s->next = tmp;
        s->lc = s->ln;
        double g = s->lc.t;
        if (s->op.enabled) {
            memcpy(s->P, s->Pn, sizeof s->P);
            correct(s, lerp_at(s->t_prev, s->R_prev, t, Rm, g), out);
        }
        s->I_g = lerp_at(s->t_prev, s->I_prev, t, I, g);
        if (predict_next(s, err))
            return -1;
    }
    return 0;
}

static int start(sensing_physics_stream *s, double t, double I, core_error *err)
{
    s->cur = model_unimorph_stepper_create(s->a, &s->opt, t - MODEL_PREROLL_S, err);
    s->next = s->cur ? model_unimorph_stepper_create(s->a, &s->opt, t - MODEL_PREROLL_S, err)
                     : NULL;
    s->probe = s->next && s->op.enabled
                   ? model_unimorph_stepper_create(s->a, &s->opt, t - MODEL_PREROLL_S, err)
                   : NULL;
    if (!s->next || (s->op.enabled && !s->probe))
        return -1;
    double dt = model_unimorph_stepper_dt(s->cur);
    while (model_unimorph_stepper_time(s->cur) + dt <= t + 1e-9 * dt)
        if (model_unimorph_stepper_step(s->cur, I, err))
            return -1;
    read_level(s, s->cur, &s->lc);
    state_of(&s->lc, s->x);
    memset(s->P, 0, sizeof s->P);
    for (int i = 0; i < N_STATE; i++)
        s->P[i * N_STATE + i] = P0[i];
    s->I_g = I;
    s->started = 1;
    return predict_next(s, err);
}

/* The read-out between two grid levels, as model_unimorph_simulate's. */
static double mix(double a, double b, double w)
{
    return (1 - w) * a + w * b;
}

static void nan_out(sensing_physics_out *out, size_t nm)
{
    out->tip_x_mm = out->tip_y_mm = out->tip_angle_deg = NAN;
    out->temperature_C = out->stress_MPa = out->xi = out->resistance_ohm = NAN;
    out->tip_sigma_mm = NAN;
    for (size_t j = 0; j < nm; j++)
        out->x_mm[j] = out->y_mm[j] = NAN;
}

int sensing_physics_stream_push(sensing_physics_stream *s, double t, double current_A,
                                double r_measured_ohm, sensing_physics_out *out,
                                core_error *err)
{
    out->nis = 0.0;
    out->n_updates = 0;
    nan_out(out, s->nm);
    if (!isfinite(t) || !isfinite(current_A) || (s->started && !(t > s->t_prev)))
        return 1;
    if (!s->started ? start(s, t, current_A, err)
                    : advance(s, t, current_A, r_measured_ohm, out, err))
        return -1;
    s->t_prev = t, s->I_prev = current_A, s->R_prev = r_measured_ohm;
    const level *a = &s->lc, *b = &s->ln;
    double w = b->t > a->t ? (t - a->t) / (b->t - a->t) : 1.0;
    w = w < 0 ? 0 : (w > 1 ? 1 : w);
    out->tip_x_mm = mix(a->st.tip_x_mm, b->st.tip_x_mm, w);
    out->tip_y_mm = mix(a->st.tip_y_mm, b->st.tip_y_mm, w);
    out->tip_angle_deg = mix(a->st.tip_angle_rad, b->st.tip_angle_rad, w) * 180.0 / M_PI;
    out->temperature_C = mix(a->st.temperature_C, b->st.temperature_C, w);
    out->stress_MPa = mix(a->st.stress_Pa, b->st.stress_Pa, w) * 1e-6;
    out->xi = mix(a->st.xi, b->st.xi, w);
    out->resistance_ohm = mix(a->st.resistance_ohm, b->st.resistance_ohm, w);
    if (s->op.enabled)
        out->tip_sigma_mm = sqrt(fmax(0.0, mix(a->tip_cov[0], b->tip_cov[0], w) +
                                               mix(a->tip_cov[3], b->tip_cov[3], w)));
    for (size_t j = 0; j < s->nm; j++) {
        out->x_mm[j] = mix(a->x_mm[j], b->x_mm[j], w);
        out->y_mm[j] = mix(a->y_mm[j], b->y_mm[j], w);
    }
    return 0;
}
