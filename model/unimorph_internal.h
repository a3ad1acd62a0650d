/* unimorph_internal.h — the coupled unimorph's state and its time stepping,
 * shared by the simulation (unimorph_dynamic.c), the coupled solver
 * (unimorph_coupled.c) and the incremental stepper (unimorph_stepper.c).
 * Not part of the stage's public interface. */
#ifndef SMALAB_MODEL_UNIMORPH_INTERNAL_H
#define SMALAB_MODEL_UNIMORPH_INTERNAL_H

#include "beam_internal.h"
#include "model.h"

/* BDF-alpha history of one scalar (3.42). */
/* BDF-alpha history of one scalar (3.42). */
typedef struct scalar_hist {
    double h1, h2, hr; /* y(i-1), y(i-2), y_t(i-1) */
} scalar_hist;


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
    double convection_scale; /* h_c = scale x the law (1; a state estimator's parameter) */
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

typedef struct counters {
    long steps, iterations, switches, retries, refined;
} counters;

/* The wire's path and its loads on the rod (unimorph_wire.c). */
/* The wire's section (m^2) at strain eps: d = d0 (1 - nu_P eps). */
double unimorph_wire_area(const unimorph *u, double eps);
/* Allocates and fills the glued-holder pieces of `u` (the nodes and the
 * segment junctions) from the rod's parameters; -1 when out of memory
 * (unimorph_close frees them). */
int unimorph_glued_pieces(unimorph *u, const model_cosserat_params *cp);
/* One run's length (m) of wire group g at the rod's last pass (§2.13, §4.1-4.3). */
double unimorph_wire_run_length(const unimorph *u, const wire_group *g, double tip_theta);
/* The wire's tip moment (N m) at tension `tension_N` (3.46); 0 when the
 * wire acts through the section cut. */
double unimorph_wire_tip_moment(const unimorph *u, double tension_N);
/* Hands the groups' tensions (stress sigma, Pa, at strain eps) to the rod's
 * section cut (§4.1) before a shooting pass. */
void unimorph_set_cut_tensions(unimorph *u, const double *sigma, const double *eps);
/* Discrete holders (§4.2): the tip anchor's force (N, 2), moment (N m) and
 * one residual per chord in res[0..nh-1]. */
void unimorph_holder_tip_load(const unimorph *u, double tip_theta, double *force,
                              double *moment, double *res);
/* The chord angles (rad, nh) of the holder points of the rod's last pass. */
void unimorph_holder_chords(const unimorph *u, double *phi);

/* Checks the actuator, the output times and the options (status 2 with the
 * reason). */
int unimorph_check_inputs(const core_actuator *a, const double *times, size_t n,
                          const model_unimorph_options *o, core_error *err);
/* Sets up `u` for actuator `a` (borrowed: it must outlive `u`) and options
 * `o`: the wire groups, the rod, the solver and the initial state (spec
 * §3.3). On failure `u` is released. */
int unimorph_open(unimorph *u, const core_actuator *a, const model_unimorph_options *o,
                  core_error *err);
void unimorph_close(unimorph *u);
/* One output step from t_prev to t_new: the convection coefficients lagged
 * one step, then the steps (split at the drive's breakpoints `bp`, halved
 * on failure). 0, or -1 with the failing time in *t_fail. */
int unimorph_advance_step(unimorph *u, const model_drive *drive, double t_prev, double t_new,
                          const double *bp, size_t n_bp, const model_unimorph_options *o,
                          counters *c, double *t_fail);

#endif
