/* unimorph_dynamic.c — the dynamic Cosserat unimorph coupled monolithically
 * to the hybrid SMA model (spec §2.13-2.14): one KINSOL solve per time step
 * on z = (n1(0), n2(0), m(0), sigma, T). */
#include "unimorph_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The static rod with holders (q = omega = 0): the free-tip BCs under the tip
 * anchor's load and one residual per chord, on (n1, n2, m)(0) and the chord
 * angles. */
static int rest_residual(const double *zs, double *res, void *user)
{
    unimorph *u = user;
    model_cosserat *r = u->rod;
    double z[3], force[2], moment;
    cosserat_unscale(r, zs, z);
    memcpy(r->hphi, zs + 3, u->nh * sizeof *zs);
    cosserat_tip tip;
    cosserat_shoot(r, z, &tip);
    unimorph_holder_tip_load(u, tip.theta, force, &moment, res + 3);
    cosserat_tip_residual(r, &tip, force, moment, res);
    for (size_t i = 0; i < 3 + u->nh; i++)
        if (!isfinite(res[i]))
            return 1;
    return 0;
}

/* The rest state with discrete holders at the rest tension. The chord angles
 * are unknowns with the clamp reactions: with the chords held fixed instead,
 * the tip anchor's pull (~0.16 N at 10 MPa) would be a dead load above the
 * strip's buckling load (0.055 N), and a fixed point on the chords diverges.
 * Tension continuation from the straight strip when the direct solve fails. */
static int holders_rest(unimorph *u, double tension, core_error *err)
{
    model_cosserat *r = u->rod;
    beam_newton nw;
    if (beam_newton_create(&nw, 3 + u->nh, rest_residual, u, 0))
        return core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
    double zs[MAX_Z], res[MAX_Z];
    int rc = -1;
    r->quasi_static = 1;
    for (int steps = 1; steps <= 32 && rc; steps *= 2) {
        memset(zs, 0, sizeof zs);
        for (size_t j = 1; j <= u->nh; j++) { /* the straight strip's holder points */
            r->hP[2 * j] = r->ds * (double)r->hn[j - 1];
            r->hP[2 * j + 1] = r->hh[j - 1];
        }
        unimorph_holder_chords(u, zs + 3);
        rc = 0;
        for (int k = 1; k <= steps && !rc; k++) {
            r->hT = tension * k / steps;
            rc = beam_newton_solve(&nw, zs, 1e-11);
        }
    }
    if (!rc)
        rest_residual(zs, res, u); /* leave the solution in the rod */
    r->quasi_static = 0;
    beam_newton_destroy(&nw);
    if (rc)
        return core_error_set(err, CORE_EXIT_FAILURE, "unimorph: the rest state with holders "
                              "did not converge (tension %g N)", tension);
    cosserat_commit_rest(r);
    memcpy(u->phi_ok, r->hphi, u->nh * sizeof *u->phi_ok);
    return 0;
}

/* Initial state (spec §3.3): mode MA, xi0 = 1, the wire taut at the rest
 * shape with stress sigma0, eps0 from (3.1), the static beam under
 * n_w sigma0 A h, l0 = l_run(0)/(1 + eps0). */
static int initial_state(unimorph *u, const model_unimorph_options *o, core_error *err)
{
    const core_sma_params *m = &u->sp.mat;
    double T0 = isfinite(o->T0_C) ? o->T0_C : o->ambient_C;
    double sigma0 = o->sigma0_Pa;
    if (!isfinite(sigma0))
        sigma0 = fmax(0.0, m->E_M_Pa * (m->prestrain - m->eps_tr));
    model_sma_fraction f;
    if (model_sma_fraction_of(&u->sp, MODEL_SMA_MA, 1.0, T0, sigma0, &f))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "unimorph: phase kinetics undefined at the initial stress %g MPa",
                              sigma0 * 1e-6);
    double eps0 = m->eps_tr * f.xi + sigma0 / model_sma_modulus(&u->sp, f.xi);
    double force[2] = {0, 0}, sig[MAX_GROUPS], eps[MAX_GROUPS];
    for (size_t k = 0; k < u->n_groups; k++)
        sig[k] = sigma0, eps[k] = eps0;
    double tension = u->runs * sigma0 * unimorph_wire_area(u, eps0);
    unimorph_set_cut_tensions(u, sig, eps);
    double th = 0.0;
    if (u->nh ? holders_rest(u, tension, err)
              : model_cosserat_solve_static(u->rod, force, unimorph_wire_tip_moment(u, tension), err))
        return -1;
    model_cosserat_tip(u->rod, &th, NULL);
    for (size_t k = 0; k < u->n_groups; k++) {
        wire_group *g = &u->g[k];
        g->mode = MODEL_SMA_MA;
        g->xi0 = 1.0;
        g->eps_step = eps0;
        g->l0 = unimorph_wire_run_length(u, g, th) / (1.0 + eps0);
        g->eps = eps0, g->T = T0, g->sigma = sigma0, g->xi = f.xi;
        g->area = unimorph_wire_area(u, eps0);
        g->W = sigma0 * g->area * eps0 * g->l0;
        hist_rest(&g->hist[H_T], T0);
        hist_rest(&g->hist[H_SIGMA], sigma0);
        hist_rest(&g->hist[H_XI], f.xi);
        hist_rest(&g->hist[H_WORK], g->W);
    }
    hist_rest(&u->tip, th);
    unimorph_keep_rod_solution(u);
    unimorph_guess(u, u->z_init);
    return 0;
}

/* The wire groups: the whole wire, or one per segment (spans end to end from
 * the clamp, the last to the tip), and the unknowns 3 + 2 per group. */
static void setup_groups(unimorph *u)
{
    u->n_groups = u->per_segment ? u->n_seg : 1;
    double s0 = 0.0;
    for (size_t k = 0; k < u->n_groups; k++) {
        wire_group *g = &u->g[k];
        g->s0 = s0;
        g->s1 = !u->per_segment || k + 1 == u->n_groups ? u->lb : s0 + u->seg[k].length_m;
        g->h = u->per_segment ? u->seg[k].side * u->seg[k].offset_m : u->h;
        s0 = g->s1;
    }
    u->nz = 3 + 2 * u->n_groups;
}

static int check_inputs(const core_actuator *a, const double *times, size_t n,
                        const model_unimorph_options *o, core_error *err)
{
    const char *src = a->source_path[0] ? a->source_path : "actuator";
    if (a->type != CORE_ACTUATOR_UNIMORPH && a->type != CORE_ACTUATOR_SERIES)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: the dynamic beam model needs type unimorph or series", src);
    if (a->type == CORE_ACTUATOR_SERIES && !a->n_segments)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: a series actuator needs segments",
                              src);
    if ((a->type == CORE_ACTUATOR_UNIMORPH && !(a->offset_m > 0)) || a->sma.wires < 1 ||
        !(a->sma.diameter_m > 0))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: unimorph needs offset_mm > 0, wires >= 1, diameter_mm > 0",
                              src);
    if (a->wiring == CORE_WIRING_PER_SEGMENT &&
        (a->type != CORE_ACTUATOR_SERIES || a->n_segments > MAX_GROUPS))
        return core_error_set(err, CORE_EXIT_USAGE, "%s: wiring: per_segment needs a series "
                              "actuator of at most %d segments", src, MAX_GROUPS);
    if (a->n_holders && a->wiring == CORE_WIRING_PER_SEGMENT)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: holders_mm needs wiring: continuous "
                              "(one wire through all holders)", src);
    if (!(o->dt_s > 0) || o->nodes < 3)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "unimorph: need dt > 0 and >= 3 nodes (got %g s, %zu)", o->dt_s,
                              o->nodes);
    for (size_t k = 0; k < n; k++)
        if (!isfinite(times[k]) || (k && times[k] < times[k - 1]))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "unimorph: output time %zu (%g s) is not finite and ascending",
                                  k, times[k]);
    for (size_t j = 0; j < a->n_markers; j++)
        if (!(a->markers_mm[j] >= 0 && a->markers_mm[j] <= a->length_m * 1e3 * (1 + 1e-9)))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "%s: marker %zu at %g mm is outside the beam [0, %g] mm",
                                  a->source_path[0] ? a->source_path : "actuator", j,
                                  a->markers_mm[j], a->length_m * 1e3);
    return 0;
}

/* Output k, and the caller told of it (options->on_sample). */
static void output(model_unimorph_result *res, const model_unimorph_options *o, size_t k,
                   double t, const level *a, const level *b)
{
    unimorph_emit(res, k, t, a, b);
    size_t nm = res->n_markers;
    if (o->on_sample)
        o->on_sample(o->on_sample_user, k, res->x_mm + k * nm, res->y_mm + k * nm, nm);
}

int model_unimorph_simulate(const core_actuator *a, const model_drive *drive,
                            const double *times_s, size_t n,
                            const model_unimorph_options *options,
                            model_unimorph_result **out, core_error *err)
{
    model_unimorph_options o;
    if (options)
        o = *options;
    else
        model_unimorph_options_default(&o);
    *out = NULL;
    if (check_inputs(a, times_s, n, &o, err))
        return -1;
    unimorph u;
    memset(&u, 0, sizeof u);
    model_sma_params_init(&u.sp, &a->sma, o.ambient_C);
    u.h = a->offset_m;
    u.d0 = a->sma.diameter_m;
    u.lb = a->length_m;
    u.runs = a->sma.wires;
    if (a->type == CORE_ACTUATOR_SERIES) {
        u.seg = a->segments;
        u.n_seg = a->n_segments;
    }
    u.tol = 1e-9;
    model_cosserat_params cp;
    model_cosserat_params_from_layout(&cp, a);
    if (a->type != CORE_ACTUATOR_SERIES)
        cp.n_segments = 0;
    u.cut = (u.n_seg || cp.holders.glued) && !cp.holders.n; /* holders: explicit loads */
    u.per_segment = cp.wire_groups_per_segment;
    setup_groups(&u);
    cp.nodes = o.nodes;
    cp.alpha_B = o.alpha_B;
    cp.rest_curvature_per_m = o.moment_fab_Nm / cp.EJ_Nm2;
    model_unimorph_result *res = unimorph_result_create(n, a->n_markers, u.n_groups);
    size_t nm = a->n_markers;
    double *levels = malloc(4 * (nm + 1) * sizeof *levels);
    u.rod = res && levels ? model_cosserat_create(&cp, o.dt_s, err) : NULL;
    int rc = -1;
    if (res && levels && !u.rod)
        goto done; /* the rod said why */
    if (!res || !levels || (cp.holders.glued && unimorph_glued_pieces(&u, &cp))) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        goto done;
    }
    u.nh = u.rod->nh;
    u.nz += u.nh;
    if (beam_newton_create(&u.nw, u.nz, unimorph_coupled_residual, &u, 1)) {
        core_error_set(err, CORE_EXIT_FAILURE, "unimorph: out of memory");
        goto done;
    }
    for (size_t j = 0; j < nm; j++)
        res->marker_s_m[j] = a->markers_mm[j] * 1e-3;
    if (initial_state(&u, &o, err))
        goto done;
    u.naive = o.naive_newton; /* after initial_state: z_init is set */
    double t0 = isfinite(o.t0_s) ? o.t0_s : (n && times_s[0] < 0 ? times_s[0] : 0.0);
    double t_end = n ? times_s[n - 1] : t0;
    level prev = {.xy = levels}, cur = {.xy = levels + 2 * (nm + 1)};
    unimorph_sample_level(&u, res, t0, &prev);
    size_t k = 0;
    for (; k < n && times_s[k] <= t0; k++) {
        res->time_s[k] = times_s[k];
        output(res, &o, k, times_s[k], &prev, &prev);
    }
    counters c = {0, 0, 0, 0, 0};
    double bp[8];
    size_t n_bp = model_drive_breakpoints(drive, bp, 8);
    n_bp = n_bp > 8 ? 8 : n_bp;
    long total_steps = (long)ceil((t_end - t0) / o.dt_s - 1e-9);
    for (long i = 1; i <= total_steps; i++) {
        double t_prev = t0 + (double)(i - 1) * o.dt_s, t_new = t0 + (double)i * o.dt_s;
        for (size_t g = 0; g < u.n_groups; g++) /* lagged one step */
            u.g[g].h_c = unimorph_mean_convection(&u, &u.g[g], u.g[g].hist[H_T].h1);
        double t_fail = t_new;
        if (unimorph_advance_split(&u, drive, t_prev, t_new, bp, n_bp, &o, &c, &t_fail)) {
            core_error_set(err, CORE_EXIT_FAILURE,
                           "unimorph: time step did not converge at t = %.6g s (dt down to "
                           "%g s; I = %g A, T = %.6g C, sigma = %.6g MPa, mode %s)", t_fail,
                           o.dt_s / (double)(1 << o.max_halvings),
                           model_drive_current(drive, t_fail), u.g[0].hist[H_T].h1,
                           u.g[0].hist[H_SIGMA].h1 * 1e-6, model_sma_mode_name(u.g[0].mode));
            goto done;
        }
        unimorph_sample_level(&u, res, t_new, &cur);
        for (; k < n && times_s[k] <= t_new + 1e-12; k++) {
            res->time_s[k] = times_s[k];
            output(res, &o, k, times_s[k], &prev, &cur);
        }
        level tmp = prev;
        prev = cur;
        cur = tmp;
    }
    res->steps = c.steps;
    res->newton_iterations = c.iterations;
    res->mode_switches = c.switches;
    res->retries = c.retries;
    res->refined = c.refined;
    res->evaluations = model_cosserat_evaluations(u.rod);
    *out = res;
    res = NULL;
    rc = 0;
done:
    if (u.nw.kmem)
        beam_newton_destroy(&u.nw);
    model_cosserat_destroy(u.rod);
    model_unimorph_result_destroy(res);
    free(levels);
    free(u.piece_s);
    free(u.piece_h);
    free(u.piece_hs);
    return rc;
}
