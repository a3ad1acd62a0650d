/* unimorph_internal.h — what the dynamic unimorph's files share (model/
 * internal): the state of one simulation and the functions of its parts,
 *   unimorph_residual.c  the coupled residual: wire geometry, SMA law, heat
 *   unimorph_step.c      the time step: predictor, solve, switching, refinement
 *   unimorph_result.c    the sampled outputs and model.csv
 *   unimorph_dynamic.c   the initial state and model_unimorph_simulate. */
#ifndef SMALAB_MODEL_UNIMORPH_INTERNAL_H
#define SMALAB_MODEL_UNIMORPH_INTERNAL_H

#include "beam_internal.h"
#include "model.h"

/* BDF-alpha history of one scalar (3.42). */
typedef struct scalar_hist {
    double h1, h2, hr; /* y(i-1), y(i-2), y_t(i-1) */
} scalar_hist;

static inline double hist_rate(const model_cosserat *r, const scalar_hist *h, double y)
{
    return r->c0 * y + r->c1 * h->h1 + r->c2 * h->h2 + r->d1 * h->hr;
}

static inline void hist_push(const model_cosserat *r, scalar_hist *h, double y)
{
    double y_t = hist_rate(r, h, y);
    h->h2 = h->h1;
    h->h1 = y;
    h->hr = y_t;
}

static inline void hist_rest(scalar_hist *h, double y)
{
    h->h1 = h->h2 = y;
    h->hr = 0.0;
}

enum { H_T, H_SIGMA, H_XI, H_WORK, N_HIST }; /* per wire group */
#define SIGMA_SCALE 1e8 /* Pa: KINSOL's unknowns are O(1) */
#define TEMP_SCALE 10.0 /* °C */
#define MAX_GROUPS CORE_ACTUATOR_MAX_WIRE_GROUPS /* wire groups (wiring: per_segment) */
#define MAX_HOLDERS (CORE_ACTUATOR_MAX_HOLDERS + 1) /* wire points: the holders and the tip anchor */
#define MAX_Z (3 + 2 * MAX_GROUPS + MAX_HOLDERS)

/* One wire group with its own hybrid SMA state: the whole wire (unimorph, or
 * one continuous series wire), or one segment's group (wiring: per_segment,
 * spec §4.3 alternative), anchored at both ends of its span. */
typedef struct wire_group {
    double s0, s1;           /* span along the beam */
    double h;                /* constant signed offset (per-segment groups, unimorph) */
    double l0;               /* unstrained length of one run */
    double eps_step;         /* wire strain of the last committed step */
    model_sma_mode mode;
    double xi0;
    scalar_hist hist[N_HIST];
    double h_c;              /* convection coefficient over the span (lagged one step) */
    double eps, area, xi, T, sigma, W; /* the last residual evaluation */
} wire_group;

typedef struct unimorph {
    model_cosserat *rod;
    model_sma_params sp;
    double h, d0, lb;
    int runs;
    const core_segment *seg; /* series wire (spec §4.3): segments, or NULL */
    size_t n_seg;
    int cut;                 /* the wire acts through the section cut of §4.1 inside the
                                rod (series, or glued holders), not as a tip moment */
    int per_segment;         /* one wire group per segment (wiring: per_segment) */
    /* glued holders (§4.2 "Offset"): the wire path in pieces between the nodes and the
     * segment junctions, [piece_s[i], piece_s[i+1]] with h and h_s at the midpoint */
    size_t n_piece;
    double *piece_s, *piece_h, *piece_hs;
    size_t n_groups;
    wire_group g[MAX_GROUPS];
    size_t nh;               /* discrete holders: wire points (rod->nh), 0 for none */
    double phi_ok[MAX_HOLDERS]; /* the chord angles of the last committed step */
    scalar_hist tip;         /* tip angle history (local error control) */
    double current_A;        /* the same current through every group (in series) */
    beam_newton nw;
    size_t nz;               /* unknowns: n1(0), n2(0), m(0), (sigma, T) per group, then
                                the chord angles with discrete holders */
    double tol;
    int naive;        /* baseline: cold start, fresh Jacobian */
    double z_last[MAX_Z]; /* unknowns of the last residual evaluation */
    double z_prev[2][MAX_Z]; /* solutions of the last two steps (predictor) */
    int n_prev;
    double z_init[MAX_Z]; /* the initial state's unknowns (cold start) */
    double rod_ok[3];     /* the rod's scaled clamp unknowns of the last solution: a failed
                             solve leaves its last trial (maybe NaN) in the rod */
} unimorph;

/* One sampled level: marker positions, tip, SMA state. */
typedef struct level {
    double t;
    double *xy; /* 2 * (n_markers + 1): markers then the tip */
    double tip_angle, max_curvature, resistance;
    double T[MAX_GROUPS], sigma[MAX_GROUPS], xi[MAX_GROUPS];
    model_sma_mode mode[MAX_GROUPS];
} level;

typedef struct counters {
    long steps, iterations, switches, retries, refined;
} counters;


/* unimorph_residual.c */
double unimorph_wire_area(const unimorph *u, double eps);
int unimorph_glued_pieces(unimorph *u, const model_cosserat_params *cp);
double unimorph_wire_run_length(const unimorph *u, const wire_group *g, double tip_theta);
double unimorph_wire_tip_moment(const unimorph *u, double tension_N);
void unimorph_set_cut_tensions(unimorph *u, const double *sigma, const double *eps);
void unimorph_holder_tip_load(const unimorph *u, double tip_theta, double *force, double *moment,
                              double *res);
void unimorph_holder_chords(const unimorph *u, double *phi);
int unimorph_coupled_residual(const double *zs, double *res, void *user);
double unimorph_mean_convection(const unimorph *u, const wire_group *g, double T);

/* unimorph_step.c */
void unimorph_keep_rod_solution(unimorph *u);
void unimorph_guess(const unimorph *u, double *zs);
int unimorph_advance_split(unimorph *u, const model_drive *drive, double t_prev, double t_new,
                           const double *bp, size_t n_bp, const model_unimorph_options *o,
                           counters *c, double *t_fail);

/* unimorph_result.c */
model_unimorph_result *unimorph_result_create(size_t n, size_t n_markers, size_t n_groups);
void unimorph_sample_level(const unimorph *u, const model_unimorph_result *res, double t,
                           level *lv);
void unimorph_emit(model_unimorph_result *res, size_t k, double t, const level *a,
                   const level *b);

#endif
