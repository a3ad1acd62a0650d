/* beam_design.c — the static answer for every beam design (spec §1, §4.1-4.3):
 * the ch. 2 closed form where it holds, else the wire tension that makes the
 * wire law and the static BVP agree (one unknown, KINSOL). */
#include "beam_internal.h"
#include "model.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void model_static_design_options_default(model_static_design_options *o)
{
    memset(o, 0, sizeof *o);
    o->law = MODEL_STATIC_CH2;
    o->xi = 0.0;
    o->sigma0_Pa = NAN;
    o->ambient_C = 21.0;
}

int model_static_design_closed_form(const core_actuator *a, const model_static_design_options *o)
{
    return o->law == MODEL_STATIC_CH2 && !o->force_bvp && a->type == CORE_ACTUATOR_UNIMORPH &&
           !a->n_profile && !a->n_holders && !a->gravity;
}

/* The BVP of one design and the wire law it is closed with. */
typedef struct design_problem {
    const core_actuator *a;
    model_bvp_load load;
    double EJ_Nm2;   /* at the clamp: the residuals' scale */
    size_t steps;
    double scale_N;  /* the tension residual's scale */
    /* the wire law: CH2, T = k (eps_pre + 2 (l - l_straight)/L) (2.25 generalised);
     * AUSTENITE, T = q sigma A(eps), sigma = E(xi) (eps - eps_tr xi) (3.1),
     * eps = (l - l0)/l0 */
    model_static_law law;
    double k_N, l_straight_m, l0_m, xi, E_Pa;
    long solves;
    model_bvp_solution last;
} design_problem;

static int solve_at(design_problem *p, double T, size_t n, const double *s, double *x, double *y,
                    core_error *err)
{
    p->load.wire_tension_N = T;
    p->solves++;
    return model_beam_bvp_solve(p->a->length_m, p->EJ_Nm2, &p->load, p->steps, n, s, x, y, NULL,
                                &p->last, err);
}

static double wire_area(const core_actuator *a, double eps)
{
    double d = a->sma.diameter_m * (1.0 - a->sma.nu_P * eps); /* d = d0 (1 - nu_P eps) */
    return M_PI * d * d / 4.0;
}

/* The tension the wire law gives for the wire length l. */
static double law_tension(const design_problem *p, double l)
{
    const core_actuator *a = p->a;
    if (p->law == MODEL_STATIC_CH2) /* (2.19), (2.23) as the geometric change, (2.25) */
        return p->k_N * (a->sma.prestrain + 2.0 * (l - p->l_straight_m) / a->length_m);
    double eps = (l - p->l0_m) / p->l0_m;
    double sigma = p->E_Pa * (eps - a->sma.eps_tr * p->xi); /* (3.1) */
    return sigma > 0 ? a->sma.wires * sigma * wire_area(a, eps) : 0.0; /* slack: no tension */
}

static int tension_residual(const double *z, double *r, void *user)
{
    design_problem *p = user;
    core_error err;
    core_error_clear(&err);
    double T = z[0] * p->scale_N;
    if (!(T >= 0) || solve_at(p, T, 0, NULL, NULL, NULL, &err))
        return 1; /* KINSOL shortens the step */
    r[0] = (T - law_tension(p, p->last.wire_length_m)) / p->scale_N;
    return 0;
}

static int setup_load(design_problem *p, const core_actuator *a, core_error *err)
{
    model_bvp_load *l = &p->load;
    memset(l, 0, sizeof *l);
    p->EJ_Nm2 = model_beam_EJ(a->modulus_Pa, a->width_m, a->thickness_m);
    l->wire_offset_m = a->offset_m;
    if (a->n_profile) {
        double w, t;
        model_beam_profile_at(a->profile, a->n_profile, 0.0, &w, &t);
        p->EJ_Nm2 = model_beam_EJ(a->modulus_Pa, w, t);
        l->profile = a->profile;
        l->n_profile = a->n_profile;
        l->modulus_Pa = a->modulus_Pa;
    }
    if (a->type == CORE_ACTUATOR_SERIES) {
        if (a->wiring == CORE_WIRING_PER_SEGMENT)
            return core_error_set(err, CORE_EXIT_USAGE, "static: wiring: per_segment has one "
                                  "tension per segment, the static BVP one wire; simulate it "
                                  "with --waveform or --current");
        l->segments = a->segments;
        l->n_segments = a->n_segments;
    }
    model_wire_holders_from_actuator(&l->holders, a);
    if (a->gravity) { /* hanging from the clamp: g along +x (as the dynamic rod) */
        if (a->n_profile)
            return core_error_set(err, CORE_EXIT_USAGE, "static: gravity on a profiled beam "
                                  "(its weight varies along s, the BVP's line load is "
                                  "constant); simulate it with --waveform or --current");
        l->line_load_N_per_m[0] = a->density_kg_m3 * a->width_m * a->thickness_m * 9.81;
        l->tip_force_N[0] = a->payload_kg * 9.81;
    }
    return 0;
}

/* The wire law's constants: CH2, the straight beam's wire length; AUSTENITE,
 * l0 from the rest state (spec §3.3, as the dynamic model starts). */
static int setup_law(design_problem *p, const model_static_design_options *o, core_error *err)
{
    const core_actuator *a = p->a;
    model_bvp_load keep = p->load;
    p->load.tip_force_N[0] = p->load.line_load_N_per_m[0] = 0.0; /* the wire's own length */
    int rc = solve_at(p, 0.0, 0, NULL, NULL, NULL, err);
    p->load = keep;
    if (rc)
        return -1;
    p->l_straight_m = p->last.wire_length_m;
    p->law = o->law;
    if (o->law == MODEL_STATIC_CH2) {
        p->k_N = a->sma.wires * a->sma.E_sma_ch2_Pa * wire_area(a, 0.0);
        p->scale_N = p->k_N * a->sma.prestrain;
        return 0;
    }
    model_sma_params sp;
    model_sma_params_init(&sp, &a->sma, o->ambient_C);
    double sigma0 = isfinite(o->sigma0_Pa) ? o->sigma0_Pa
                                           : fmax(0.0, a->sma.E_M_Pa * (a->sma.prestrain -
                                                                         a->sma.eps_tr));
    model_sma_fraction f;
    if (model_sma_fraction_of(&sp, MODEL_SMA_MA, 1.0, o->ambient_C, sigma0, &f))
        return core_error_set(err, CORE_EXIT_FAILURE, "static: phase kinetics undefined at the "
                              "initial stress %g MPa", sigma0 * 1e-6);
    double eps0 = a->sma.eps_tr * f.xi + sigma0 / model_sma_modulus(&sp, f.xi); /* (3.1) */
    if (solve_at(p, a->sma.wires * sigma0 * wire_area(a, eps0), 0, NULL, NULL, NULL, err))
        return -1;
    p->l0_m = p->last.wire_length_m / (1.0 + eps0);
    p->xi = o->xi;
    p->E_Pa = model_sma_modulus(&sp, o->xi);
    p->scale_N = a->sma.wires * a->sma.E_A_Pa * wire_area(a, 0.0) * a->sma.eps_tr;
    return 0;
}

/* A first tension: the law against the compliance C = int ds/EJ of a
 * continuous wire at the clamp's offset (exact for a uniform unimorph). */
static double first_tension(const design_problem *p)
{
    const core_actuator *a = p->a;
    double C = 0.0, L = a->length_m, ds = L / 64;
    for (int i = 0; i < 64; i++) {
        double w = a->width_m, t = a->thickness_m;
        if (a->n_profile)
            model_beam_profile_at(a->profile, a->n_profile, (i + 0.5) * ds, &w, &t);
        C += ds / model_beam_EJ(a->modulus_Pa, w, t);
    }
    double h = fabs(model_beam_wire_offset(&p->load.holders, p->load.profile, p->load.n_profile,
                                           p->load.segments, p->load.n_segments,
                                           p->load.wire_offset_m, 0.0, NULL));
    double k = p->law == MODEL_STATIC_CH2 ? p->k_N : p->scale_N / a->sma.eps_tr;
    double strain = p->law == MODEL_STATIC_CH2 ? a->sma.prestrain
                                               : (p->l_straight_m - p->l0_m) / p->l0_m -
                                                     a->sma.eps_tr * p->xi;
    double gain = (p->law == MODEL_STATIC_CH2 ? 2.0 / L : 1.0 / p->l0_m) * k * h * h * C;
    return fmax(0.0, k * strain / (1.0 + gain));
}

int model_static_design_solve(const core_actuator *a, const model_static_design_options *o,
                              double *x_mm, double *y_mm, model_static_design *out,
                              core_error *err)
{
    memset(out, 0, sizeof *out);
    size_t n = a->n_markers;
    if (model_static_design_closed_form(a, o)) {
        model_static_unimorph st;
        model_static_unimorph_solve(a, 0.0, &st);
        if (x_mm && y_mm)
            model_static_predict(a, 0.0, NULL, NULL, x_mm, y_mm);
        out->closed_form = 1;
        out->tension_N = st.force_total_N;
        out->tip_x_m = st.tip_x_m;
        out->tip_y_m = st.tip_y_m;
        out->tip_theta_rad = st.tip_theta_rad;
        double d = a->has_holder_height ? 0.5 * a->thickness_m + a->holder_height_m : a->offset_m;
        out->wire_length_m = model_beam_wire_length(a->length_m, st.moment_sma_Nm / st.EJ_Nm2, d);
        out->stress_Pa = st.stress_Pa;
        return 0;
    }
    design_problem p;
    memset(&p, 0, sizeof p);
    p.a = a;
    p.steps = o->steps;
    if (setup_load(&p, a, err) || setup_law(&p, o, err))
        return -1;
    beam_newton nw;
    if (beam_newton_create(&nw, 1, tension_residual, &p, 1))
        return core_error_set(err, CORE_EXIT_FAILURE, "static: out of memory");
    double z = first_tension(&p) / p.scale_N;
    int rc = beam_newton_solve(&nw, &z, 1e-10);
    beam_newton_destroy(&nw);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "static: the wire law and the BVP found "
                              "no common tension (last %g N)", z * p.scale_N);
    double *s = malloc((n ? n : 1) * 3 * sizeof *s);
    if (!s)
        return core_error_set(err, CORE_EXIT_FAILURE, "static: out of memory");
    for (size_t j = 0; j < n; j++)
        s[j] = fmin(a->markers_mm[j] * 1e-3, a->length_m);
    rc = solve_at(&p, z * p.scale_N, n, s, s + n, s + 2 * n, err);
    for (size_t j = 0; !rc && x_mm && y_mm && j < n; j++) {
        x_mm[j] = s[n + j] * 1e3;
        y_mm[j] = s[2 * n + j] * 1e3;
    }
    free(s);
    if (rc)
        return -1;
    out->tension_N = p.load.wire_tension_N;
    out->tip_x_m = p.last.tip_x_m;
    out->tip_y_m = p.last.tip_y_m;
    out->tip_theta_rad = p.last.tip_theta_rad;
    out->wire_length_m = p.last.wire_length_m;
    out->stress_Pa = out->tension_N / (a->sma.wires * wire_area(a, 0.0));
    out->bvp_solves = p.solves;
    return 0;
}
