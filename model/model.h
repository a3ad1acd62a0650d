/* model.h — the physics of smalab (model-equations.md): the hybrid SMA
 * material model, heat transfer, the linear actuator, and the static and
 * dynamic Cosserat unimorphs.
 *
 * Physics functions are pure (state and parameters in, rates or residuals
 * out) and cite the seed's equation numbers; the solvers (CVODE, KINSOL)
 * are wired in one place per model. SI units unless a name says otherwise.
 */
#ifndef SMALAB_MODEL_H
#define SMALAB_MODEL_H

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================== */
/* Part 1 — SMA material, heat transfer, linear actuator (seed ch. 3,       */
/* spec §2.1-2.9, §3). Owned by the SMA/linear work (issue 5).              */
/* ======================================================================== */

/* --- Parameters -------------------------------------------------------- */

/* Everything the SMA laws need: the material (Tables 3.1, 3.2; SI, °C) and
 * the surroundings. Build it with model_sma_params_init. */
typedef struct model_sma_params {
    core_sma_params mat;  /* material constants (copied, core/core.h) */
    double ambient_C;     /* T_E, environment temperature, °C */
    double gravity_m_s2;  /* g, for buoyancy in the convection laws (9.81) */
} model_sma_params;

/* Copies `mat`, sets ambient_C and g = 9.81 m/s². */
void model_sma_params_init(model_sma_params *p, const core_sma_params *mat, double ambient_C);

/* --- Hybrid state ------------------------------------------------------ */

/* Discrete mode of the hybrid automaton (spec §2.5). */
typedef enum model_sma_mode {
    MODEL_SMA_MA = 0, /* martensite -> austenite (heating), curve (3.5) */
    MODEL_SMA_AM = 1  /* austenite -> martensite (cooling), curve (3.6) */
} model_sma_mode;

/* "MA" or "AM". */
const char *model_sma_mode_name(model_sma_mode mode);

/* The SMA wire's state. T and sigma are continuous states; mode and xi0 are
 * discrete (they change only in model_sma_jump); xi is NOT a state: it is
 * the mode's curve evaluated at (T, sigma, xi0), kept here for convenience
 * (model_sma_state_update refreshes it). */
typedef struct model_sma_state {
    double T_C;          /* wire temperature, °C */
    double sigma_Pa;     /* axial stress, Pa (tension > 0) */
    model_sma_mode mode;
    double xi0;          /* history variable of the current curve; may leave [0,1] (§2.5 iii) */
    double xi;           /* martensite fraction in [0, 1] */
} model_sma_state;

/* --- Pure laws (one function per equation) ------------------------------ */

/* (3.2) Reuss modulus E(xi), Pa. */
double model_sma_modulus(const model_sma_params *p, double xi);
/* (3.10) E_xi = dE/dxi = -E^2 (1/E_M - 1/E_A), Pa. */
double model_sma_modulus_dxi(const model_sma_params *p, double xi);
/* (3.1) sigma = E(xi) (eps - eps_tr xi), Pa. */
double model_sma_stress(const model_sma_params *p, double strain, double xi);

/* (3.8) stress-dependent growth rate k_A(sigma), 1/°C, and its sigma
 * derivative (1/(°C Pa)). Returns 0, or -1 when the A_s..A_f band
 * (A_f - A_s) + sigma (1/C_A - 1/C_As) is not positive at this stress. */
int model_sma_growth_rate_A(const model_sma_params *p, double sigma_Pa, double *k_A,
                            double *dk_A_dsigma);

/* The phase fraction of one curve and its partials (3.9a-d). */
typedef struct model_sma_fraction {
    double xi;       /* martensite fraction, clamped to [0, 1] */
    double xi_T;     /* dxi/dT, 1/°C (0 where xi was clamped) */
    double xi_sigma; /* dxi/dsigma, 1/Pa (0 where xi was clamped) */
} model_sma_fraction;

/* (3.5) with (3.9a,b): the M->A curve at (T, sigma) for history xi0.
 * Evaluated through log1p/softplus so that no exponent overflows.
 * Returns 0, or -1 when (3.8) fails (see model_sma_growth_rate_A). */
int model_sma_fraction_MA(const model_sma_params *p, double xi0, double T_C, double sigma_Pa,
                          model_sma_fraction *out);
/* (3.6) with (3.9c,d): the A->M curve. Always succeeds; returns 0. */
int model_sma_fraction_AM(const model_sma_params *p, double xi0, double T_C, double sigma_Pa,
                          model_sma_fraction *out);
/* The curve of `mode`. */
int model_sma_fraction_of(const model_sma_params *p, model_sma_mode mode, double xi0,
                          double T_C, double sigma_Pa, model_sma_fraction *out);

/* Refreshes s->xi from (mode, xi0, T, sigma). Returns 0 or -1 as above. */
int model_sma_state_update(const model_sma_params *p, model_sma_state *s);

/* Jump map (spec §2.5, corrected (3.11)/(3.12), by the mode ENTERED): sets
 * s->mode = to and a new xi0 such that xi is unchanged at the current
 * (T, sigma). xi itself is left exactly as it was. Returns 0, or -1 when the
 * new curve cannot pass through xi (its denominator |F-1| or |G-1| <= 1e-300). */
int model_sma_jump(const model_sma_params *p, model_sma_state *s, model_sma_mode to);

/* The well-posed switching rule of spec §2.5 with dead band `dead_band`
 * (°C/s, e.g. 1e-3). guard_A = dT/dt - (dsigma/dt)/C_A and
 * guard_M = dT/dt - (dsigma/dt)/C_M (see model_sma_rates). Returns the mode
 * the automaton should be in (`mode` itself when no jump is due). */
model_sma_mode model_sma_switch(const model_sma_params *p, model_sma_mode mode, double guard_A,
                                double guard_M, double dead_band);

/* (3.14)-(3.16) electrical resistivity, Ohm m (T in °C). */
double model_sma_resistivity(const model_sma_params *p, double xi, double T_C);

/* --- Air and free convection (spec §2.7, §3.1) ------------------------- */

/* Air at 1 atm, interpolated linearly in temperature in the Çengel & Ghajar
 * Table A-15 rows of spec §3.1 (clamped to 5..140 °C); beta = 1/T (K). */
typedef struct model_air {
    double k_W_mK;      /* thermal conductivity */
    double alpha_m2_s;  /* thermal diffusivity */
    double nu_m2_s;     /* kinematic viscosity */
    double Pr;          /* Prandtl number (tabulated) */
    double beta_per_K;  /* expansion coefficient 1/T_f */
} model_air;

void model_air_properties(double T_C, model_air *out);

/* (3.17)-(3.20) LeFevre-Ede vertical wire, length l, diameter d: h_c in
 * W/(m² K), air at the film temperature (T + T_E)/2. */
double model_convection_vertical(const model_sma_params *p, double T_C, double length_m,
                                 double diameter_m);
/* (3.17), (3.21)-(3.24) inclined wire, phi from the horizontal in [0, 85°]. */
double model_convection_inclined(const model_sma_params *p, double T_C, double phi_rad,
                                 double diameter_m);
/* The law chosen by inclination (spec §2.7): phi in [0, pi] is first folded
 * to 180° - phi above 95°; then the vertical law from 90°, the inclined law
 * up to 80°, and a linear blend between (the spec's optional blend: the two
 * laws differ by ~20 % at the 85° switch, and a jump in h_c in time costs a
 * stepper its order). `h_vertical_W_m2K` is model_convection_vertical at the
 * same T (passed in so that a caller averaging over a bent wire computes it
 * once). */
double model_convection_blend(const model_sma_params *p, double T_C, double phi_rad,
                              double h_vertical_W_m2K, double diameter_m);
/* model_convection_blend with the vertical law for a wire of length l. */
double model_convection(const model_sma_params *p, double T_C, double phi_rad, double length_m,
                        double diameter_m);

/* --- Rates of the SMA states for any wire kinematics -------------------- */

/* What the wire's host (linear mass, beam) imposes at this instant. */
typedef struct model_sma_wire {
    double l0_m;            /* unstrained (austenite) length l0 */
    double strain;          /* eps = (l - l0)/l0 */
    double strain_rate;     /* d eps/dt, 1/s (v = l0 d eps/dt, (3.4)) */
    double current_A;       /* I */
    double h_c_W_m2K;       /* convection coefficient for this wire */
} model_sma_wire;

/* Rates (3.26a,b), the guards and the heat-balance terms (3.13), all in W
 * for the whole wire. */
typedef struct model_sma_rates {
    double dT_dt;        /* °C/s (3.26b) */
    double dsigma_dt;    /* Pa/s (3.26a) */
    double dxi_dt;       /* 1/s  (3.7) */
    double xi;           /* the martensite fraction the rates were evaluated at */
    double guard_A;      /* dT/dt - (dsigma/dt)/C_A of the phase-frozen flow */
    double guard_M;      /* dT/dt - (dsigma/dt)/C_M of the phase-frozen flow */
    double P_joule_W;    /* rho_e l I²/A_cs */
    double P_conv_W;     /* h_c pi d l (T - T_E), heat lost */
    double P_latent_W;   /* A_cs l rho DeltaH dxi/dt, heat released */
    double P_work_W;     /* d(sigma A_cs Delta l)/dt, power term (3.25) with Delta l */
    double P_stored_W;   /* A_cs l rho c_p dT/dt */
    double area_m2;      /* A_cs = pi d²/4, d = d0 (1 - nu_P eps) */
    double length_m;     /* l = l0 (1 + eps) */
} model_sma_rates;

/* Evaluates (3.26a,b) with (3.27), (3.28) and the Delta-l power term
 * (spec §2.6, §2.9) at the state `s` (its xi is recomputed, not trusted).
 * The guards use the flow with the phase frozen (dxi/dt = 0): they do not
 * depend on the mode and vanish where the coupled guards of the current
 * mode vanish (dxi/dt = xi_T x guard, exactly for C_As = C_A; with a
 * stress-dependent k_A the M->A zero moves by the small dk_A/dsigma term),
 * so root-finding on them cannot chatter. Returns 0, or -1 with `err` naming the state when a
 * law fails or a rate is not finite. */
int model_sma_rates_eval(const model_sma_params *p, const model_sma_state *s,
                         const model_sma_wire *w, model_sma_rates *out, core_error *err);

/* --- Drive current (interfaces.md §2) ------------------------------------ */

typedef enum model_drive_kind {
    MODEL_DRIVE_STEP = 0,
    MODEL_DRIVE_SINE = 1,
    MODEL_DRIVE_TRAPEZOID = 2,
    MODEL_DRIVE_SERIES = 3 /* piecewise linear between samples, ends held */
} model_drive_kind;

/* A current I(t), A, on the model clock (s; the waveform start is `start_s`
 * for the synthetic kinds; the sync zero for a series). */
typedef struct model_drive {
    model_drive_kind kind;
    double floor_A, peak_A, start_s;
    double width_s;               /* step */
    double period_s, cycles;      /* sine: floor + (peak-floor)(1 - cos 2 pi t/period)/2 */
    double rise_s, hold_s, fall_s;/* trapezoid */
    const core_series *series;    /* MODEL_DRIVE_SERIES: borrowed, value in A */
} model_drive;

/* Parses "step:floor=0.038,peak=0.198,start=2,width=10",
 * "sine:floor=..,peak=..,start=..,period=40,cycles=0.8" or
 * "trapezoid:floor=..,peak=..,start=..,rise=8,hold=10,fall=8". Every key is
 * required; an unknown kind, key or bad number is an error (status 2)
 * naming the token. */
int model_drive_parse(model_drive *d, const char *spec, core_error *err);
/* Reads a current file (`--current FILE.csv`): a header naming the columns
 * time_s and current_A (in any order; other columns are ignored), then at
 * least 2 rows of numbers with strictly increasing time_s. Returns a new
 * series (value in A; the caller destroys it), or NULL with `err` naming
 * file:line (status 2 for a bad file, 1 for an unreadable one). */
core_series *model_drive_read_csv(const char *path, core_error *err);
/* The same from an open stream, errors naming `name` (fuzz_model_inputs
 * reads fmemopen'd bytes: no file system). */
core_series *model_drive_read_csv_stream(FILE *fp, const char *name, core_error *err);
/* A drive that follows `s` (borrowed: keep it alive while `d` is used). */
void model_drive_from_series(model_drive *d, const core_series *s);
/* I(t), A. */
double model_drive_current(const model_drive *d, double t_s);
/* Times where I(t) jumps or has a kink (synthetic kinds only; 0 for a
 * series), ascending; writes at most `max` and returns how many exist. */
size_t model_drive_breakpoints(const model_drive *d, double *t_s, size_t max);
/* When the waveform is back at its floor for good (series: last sample). */
double model_drive_end_s(const model_drive *d);

/* --- Recorded SMA trajectory and its CSV --------------------------------- */

/* SMA states at sample times; arrays owned by the trace. */
typedef struct model_sma_trace {
    size_t n;
    double *time_s, *temperature_C, *stress_Pa, *xi;
    model_sma_mode *mode;
} model_sma_trace;

model_sma_trace *model_sma_trace_create(size_t n);
void model_sma_trace_destroy(model_sma_trace *t);
/* sma_state.csv: time_s,temperature_C,stress_MPa,martensite_fraction,mode
 * (mode as "MA"/"AM"), written atomically. */
int model_sma_trace_write_csv(const model_sma_trace *t, const char *path, core_error *err);
/* The same for several wire groups (a series actuator wired per segment):
 * with n_traces > 1 a leading `segment` column (1 = clamp side) and the
 * groups' rows one after the other; n_traces = 1 is the file above. */
int model_sma_traces_write_csv(model_sma_trace *const *t, size_t n_traces,
                               const char *path, core_error *err);

/* --- Linear actuator (3.26a-d) -------------------------------------------- */

/* One straight vertical wire lifting a dead-weight bias mass. */
typedef struct model_linear_params {
    model_sma_params sma;
    double l0_m;          /* unstrained wire length */
    double mass_kg;       /* m_d */
    double damping_Ns_m;  /* B */
} model_linear_params;

/* From a CORE_ACTUATOR_LINEAR actuator and the ambient temperature. */
void model_linear_params_init(model_linear_params *p, const core_actuator *a, double ambient_C);

/* Continuous state (T, sigma, x, v) plus the discrete (mode, xi0). x is the
 * elongation from l0 (m, positive down), v = dx/dt. */
typedef struct model_linear_state {
    model_sma_state sma;
    double x_m, v_m_s;
} model_linear_state;

/* Initial conditions of spec §3.3 at temperature T0_C: mode MA, xi0 = 1,
 * sigma = m_d g/A_cs(eps0) and eps0 = eps_tr xi + sigma/E(xi) by fixed-point
 * iteration, v = 0. */
int model_linear_initial(const model_linear_params *p, double T0_C, model_linear_state *out,
                         core_error *err);

/* Right-hand side of (3.26a-d) at current I: fills r (SMA rates) and the
 * mechanical rates dx/dt (3.26c) and dv/dt (3.26d). h_c from the vertical law. */
int model_linear_rates(const model_linear_params *p, const model_linear_state *s,
                       double current_A, model_sma_rates *r, double *dx_dt, double *dv_dt,
                       core_error *err);

typedef struct model_linear_options {
    double rtol;          /* CVODE relative tolerance (default 1e-6) */
    double dead_band;     /* switching dead band, °C/s (default 1e-3, spec §2.5). A noisy
                             recorded current makes dT/dt flicker by ~0.5 °C/s at a steady
                             state: 1-5 °C/s then removes the (harmless) noise-driven
                             switches; measured on 58 s of a 10 kHz series with ±2 mA
                             noise: 59534 switches / 0.78 s at 1e-3, 1 switch / 0.10 s
                             at 5, the same stroke and temperatures */
    double t0_s;          /* start of the integration (<= first output time) */
    double T0_C;          /* initial temperature (default: ambient) */
    long max_steps;       /* CVODE steps allowed between two output times (default 10^5) */
} model_linear_options;

/* Fills the defaults (t0 = NaN: start at the first output time; T0 = NaN:
 * ambient). */
void model_linear_options_default(model_linear_options *o);

/* Result of a simulation, sampled at the requested times. */
typedef struct model_linear_result {
    size_t n;
    double *strain;            /* eps = x/l0 at each time */
    model_sma_trace *sma;      /* T, sigma, xi, mode at each time (times here too) */
    long cvode_steps;          /* internal CVODE steps */
    long mode_switches;        /* jumps applied */
    double max_stress_residual_Pa; /* max |sigma - E(xi)(eps - eps_tr xi)| at the samples */
    double max_jump_xi_change;     /* max |xi after - xi before| over all jumps (should be ~1e-16) */
} model_linear_result;

void model_linear_result_destroy(model_linear_result *r);

/* Integrates the linear actuator with CVODE (BDF, dense) from its §3.3
 * initial state at options->t0_s to the last of the `n` ascending `times_s`
 * and samples it there. Mode switches are located by root-finding on the
 * mode-independent guards; after each jump CVODE is reinitialised and the
 * rule re-checked by hand. Numerics (linear_solver.c): BDF order <= 2, so
 * the nanometre ringing of the bias mass is damped instead of resolved, and
 * sigma is relaxed onto (3.1) at 20/s (Baumgarte), so it cannot drift from
 * the algebraic law (max_stress_residual_Pa reports the check). The drive
 * is integrated piecewise between its breakpoints (CVodeReInit at each).
 * On failure returns -1 with `err` naming the time
 * and the state; *out is then NULL. The caller destroys *out. */
int model_linear_simulate(const model_linear_params *p, const model_drive *drive,
                          const double *times_s, size_t n, const model_linear_options *options,
                          model_linear_result **out, core_error *err);

/* model.csv for a linear actuator: frame,time_s,strain (frame = sample index). */
int model_linear_write_csv(const model_linear_result *r, const char *path, core_error *err);

/* (end of part 1) */

/* ======================================================================== */
/* Part 2 — static Cosserat unimorph (ch. 2, spec §1) and dynamic Cosserat  */
/* unimorph (ch. 3, spec §2.10-2.14). Owned by the beam work (issues 6, 7). */
/* ======================================================================== */

/* ------------------------------------------------------------------------ */
/* Static beam (seed ch. 2, spec §1). Beam frame: clamp at the origin, x    */
/* along the clamp tangent, y toward the SMA side; angles from x, + toward  */
/* y. SI units.                                                             */
/* ------------------------------------------------------------------------ */

/* Bending stiffness E J of a rectangular section, J = w t^3/12, N m^2
 * (Table 2.1: 2.2199e-4 N m^2). */
double model_beam_EJ(double modulus_Pa, double width_m, double thickness_m);

/* Pure-moment configuration (2.15)-(2.16): the arc of uniform curvature
 * `kappa_per_m` (= M/EJ) at arc length `s_m`. Any output may be NULL. */
void model_beam_arc(double kappa_per_m, double s_m, double *x_m, double *y_m, double *theta_rad);

/* SMA force (2.25) in closed form, with the wire count counted once
 * (spec §1.9): the TOTAL force of `runs` runs of diameter `diameter_m`,
 * modulus `E_sma_Pa`, prestrain `prestrain`, at offset `offset_m` on a beam
 * of stiffness `EJ_Nm2`:  F = q E A_w eps_pre / (1 + 2 q E A_w d^2/EJ).
 * The tip moment is offset_m * F (never q * offset_m * F). */
double model_beam_sma_force(double E_sma_Pa, double diameter_m, int runs, double offset_m,
                            double prestrain, double EJ_Nm2);
/* (2.22): wire length along a beam of length `length_m` bent to uniform
 * curvature `kappa_per_m`, at offset `offset_m`: L (1 - d kappa). */
double model_beam_wire_length(double length_m, double kappa_per_m, double offset_m);
/* (2.19): wire strain  (L_sma - L)/L + eps_pre. */
double model_beam_wire_strain(double wire_length_m, double length_m, double prestrain);
/* (2.23): the empirical unrecovered strain  F_total d^2 / EJ. */
double model_beam_transf_strain(double force_total_N, double offset_m, double EJ_Nm2);

/* The ch. 2 unimorph in closed form (2.17)-(2.25) for an actuator
 * description (E_sma_ch2_Pa, diameter, wires, prestrain, offset, beam; the
 * offset is t/2 + holder_height_mm when the holders are glued, §4.2). */
typedef struct model_static_unimorph {
    double EJ_Nm2;         /* E J of the beam */
    double force_total_N;  /* F_sma of all runs (2.25) */
    double force_run_N;    /* per run, F_w = F_total / q */
    double stress_Pa;      /* F_w / A_w */
    double moment_sma_Nm;  /* d F_total */
    double moment_fab_Nm;  /* the fabrication moment added (2.26) */
    double kappa_per_m;    /* (M_sma + M_fab)/EJ */
    double tip_x_m, tip_y_m, tip_theta_rad; /* (2.24) at s = L */
    double wire_strain;    /* (2.19) with (2.22), from the SMA moment alone */
    double transf_strain;  /* (2.23) */
} model_static_unimorph;

/* Fills `out` for actuator `a` with the fabrication moment `moment_fab_Nm`
 * (0 for none). */
void model_static_unimorph_solve(const core_actuator *a, double moment_fab_Nm,
                                 model_static_unimorph *out);

/* How the SMA wire is held on the beam (spec §4.1, §4.2). All zero: the
 * wire runs continuously at the constant offsets (offset_m of a unimorph,
 * side * offset_m of each series segment). */
typedef struct model_wire_holders {
    int glued;               /* 1: holders glued to the surface, the offset follows the
                                section: h(s) = side (t(s)/2 + holder_height_m) (§4.2
                                "Offset"), with t(s) from the profile or thickness_m */
    double holder_height_m;  /* glued: the holders' height above the surface */
    double thickness_m;      /* glued, uniform beam (no profile): its thickness */
    const double *at_mm;     /* discrete holders (borrowed): arc lengths, increasing, in
                                (0, L], mm; the wire is straight between holder points
                                and anchored at the tip (§4.2 last bullet). NULL: a
                                continuous wire */
    size_t n;
} model_wire_holders;

/* From actuator.yaml's holder_height_mm, beam.thickness_mm and holders_mm
 * (borrowed: `a` must outlive `w`). */
void model_wire_holders_from_actuator(model_wire_holders *w, const core_actuator *a);

/* The signed wire offset h(s) at arc length s (spec §4.1-4.2): glued,
 * side (t(s)/2 + holder_height_m); else side * offset of the segment that
 * holds s, or `offset_m` without segments (side = +1). `slope` (may be
 * NULL) receives h_s, the right-hand derivative (0 unless glued). */
double model_beam_wire_offset(const model_wire_holders *w, const core_profile_point *profile,
                              size_t n_profile, const core_segment *segments, size_t n_segments,
                              double offset_m, double s_m, double *slope);

/* Loads of the full continuous-force boundary-value problem (2.5)-(2.7),
 * generalised: any tip load and the SMA wire as a continuous force. */
typedef struct model_bvp_load {
    double tip_force_N[2];       /* dead load at the tip, global x, y components */
    double tip_moment_Nm;        /* applied tip moment (+: toward +y) */
    double wire_tension_N;       /* total tension T of the SMA runs; 0 for none. The
                                    wire runs parallel at offset d, loads the beam by
                                    T theta_s along b (holders) and -T a at the tip
                                    anchor at offset d (physical sign, spec §1.3) */
    double wire_offset_m;        /* d, on the +b side */
    double line_load_N_per_m[2]; /* distributed dead load (self-weight), global x, y */
    double rest_curvature_per_m; /* u0 = M_fab/EJ: a fabrication bend */
    /* Varying section (spec §4.2): when n_profile > 0, EJ(s) = modulus_Pa w(s) t(s)^3/12
     * from the piecewise-linear profile (borrowed); the EJ argument then only scales
     * the residuals. */
    const core_profile_point *profile;
    size_t n_profile;
    double modulus_Pa;
    /* Series wire (spec §4.1, §4.3): when n_segments > 0, one wire of tension
     * wire_tension_N runs at the signed offset side * offset_m of the segment that
     * holds s (borrowed; wire_offset_m is then unused), and the composite section
     * cut is solved: th_s = (m~ + T h(s))/EJ(s) + u0 with n~ and m~ free of wire
     * terms (the reported clamp force is then the composite reaction). */
    const core_segment *segments;
    size_t n_segments;
    /* How the wire is held (all zero: continuously at the constant offsets above).
     * holders.glued: the offset follows the section, h(s) = t(s)/2 + holder height,
     * and the composite section cut of §4.1 is solved with the wire tangent
     * tau = p_s/|p_s|, p = r + h b: th_s = (m~ + T h tau_a)/EJ + u0 (wire_offset_m is then
     * unused). holders.n > 0: discrete holders (§4.2 last bullet): the wire runs
     * straight from the clamp anchor (0, h(0)) through P_j = r(s_j) + h(s_j) b(s_j) to
     * the tip anchor at s = L; the beam takes the point loads F_j = T (e_j - e_{j-1})
     * at P_j, n and m are its own resultants, and the chord directions e_j are extra
     * shooting unknowns. */
    model_wire_holders holders;
} model_bvp_load;

/* Width and thickness at arc length s of a piecewise-linear profile
 * (ascending s; values held beyond the ends), spec §4.2. */
void model_beam_profile_at(const core_profile_point *profile, size_t n, double s_m,
                           double *width_m, double *thickness_m);
/* The signed SMA offset side * offset_m of the series segment that holds s
 * (segments laid end to end from the clamp; the last one extends to the tip). */
double model_beam_segment_offset(const core_segment *segments, size_t n, double s_m);

/* What the shooting found. */
typedef struct model_bvp_solution {
    double clamp_force_N[2];  /* n1(0), n2(0): the shooting unknowns */
    double clamp_moment_Nm;   /* m(0) */
    double tip_x_m, tip_y_m, tip_theta_rad;
    long newton_iterations;   /* summed over continuation steps */
    int continuation_steps;   /* 1 when solved directly */
    double wire_length_m;     /* one run of the wire along the beam: int |p_s| ds (2.21a,
                                 §4.1; the crossing at a series junction left out), or
                                 sum |P_{j+1} - P_j| from the clamp anchor with discrete
                                 holders (§4.2) */
} model_bvp_solution;

/* Solves the planar inextensible elastica x_s = cos th, y_s = sin th,
 * th_s = m/EJ + u0, n_s = -T th_s b - f, m_s = n1 sin th - n2 cos th with
 * the clamp x = y = th = 0 and the free-tip conditions by shooting on
 * (n1, n2, m)(0): KINSOL (line search, dense) over a fixed-step RK4 in s of
 * `steps` steps (0: 2000), with load continuation when the direct solve
 * fails. The configuration at the `n_points` arc lengths `s_m` (ascending,
 * in [0, L]) goes to x_m, y_m, theta_rad (caller-owned arrays of n_points;
 * theta_rad may be NULL). The reference for every other beam solver. */
int model_beam_bvp_solve(double length_m, double EJ_Nm2, const model_bvp_load *load,
                         size_t steps, size_t n_points, const double *s_m, double *x_m,
                         double *y_m, double *theta_rad, model_bvp_solution *sol,
                         core_error *err);

/* Fits the fabrication moment M_fab (2.26) to rest-frame markers by least
 * squares: minimises sum_j |r_arc(s_j; M_fab/EJ) - r_j|^2 (Euclidean marker
 * distance, spec §1.6 proposal), markers at arc lengths s_j = markers_mm.
 * Markers with a NaN coordinate are skipped; at least one marker with
 * s > 0 is needed. Inputs in mm (beam frame); result in N m. */
int model_static_fit_fab(const core_actuator *a, const double *x_mm, const double *y_mm,
                         double *moment_fab_Nm, core_error *err);

/* The Table 2.2 comparison for one unimorph recording. */
typedef struct model_static_score {
    double moment_fab_Nm;       /* fitted to the first frame */
    double moment_sma_Nm;       /* d F_total (2.25) */
    /* per-marker errors, mm: rms = sqrt(mean |d|^2) (what Table 2.2 most
     * likely prints as "MSE" in mm), mean = mean |d|, mse = mean |d|^2 in mm^2 */
    double initial_rms_mm, initial_mean_mm, initial_mse_mm2, initial_percent;
    double deformed_rms_mm, deformed_mean_mm, deformed_mse_mm2, deformed_percent;
    size_t initial_markers, deformed_markers; /* markers compared (non-NaN) */
} model_static_score;

/* Predicted configurations at the markers' arc lengths (a->markers_mm):
 * initial = the arc of M_fab, deformed = the arc of M_sma + M_fab (2.24).
 * Outputs in mm, caller-owned arrays of a->n_markers; any may be NULL. */
void model_static_predict(const core_actuator *a, double moment_fab_Nm, double *initial_x_mm,
                          double *initial_y_mm, double *deformed_x_mm, double *deformed_y_mm);

/* The whole Table 2.2 row: fits M_fab to the first frame's markers
 * (first_*), predicts both configurations and scores them against the
 * first frame and the frame of maximum deformation (max_*). All arrays hold
 * a->n_markers values in mm (beam frame), NaN for a missing marker. */
int model_static_compare(const core_actuator *a, const double *first_x_mm,
                         const double *first_y_mm, const double *max_x_mm,
                         const double *max_y_mm, model_static_score *score, core_error *err);

/* The static answer for any beam design (`simulate --static`): uniform,
 * profiled (profile_mm), glued holders (holder_height_mm), discrete holders
 * (holders_mm), series with one continuous wire, payload under gravity. */
typedef enum model_static_law {
    MODEL_STATIC_CH2 = 0,      /* ch. 2 (2.19), (2.23), (2.25) generalised: total tension
                                  T = q E_sma_ch2 A_w (eps_pre + 2 (l - l_straight)/L), with
                                  l the wire length along the bent beam (the (2.23)
                                  closure taken as the geometric change, §1.9 item 2) */
    MODEL_STATIC_AUSTENITE = 1 /* ch. 3 (3.1) at a settled martensite fraction xi:
                                  T = q sigma A(eps), sigma = E(xi) (eps - eps_tr xi),
                                  eps = (l - l0)/l0 with l0 from the rest state of spec
                                  §3.3 (the wire taut at sigma0): where the dynamic model
                                  settles under a steady heating current */
} model_static_law;

typedef struct model_static_design_options {
    model_static_law law; /* default MODEL_STATIC_CH2 */
    double xi;            /* AUSTENITE: the settled martensite fraction (default 0) */
    double sigma0_Pa;     /* AUSTENITE: rest stress (NaN, the default: spec §3.3's
                             max(0, E_M (eps_pre - eps_tr)), as the dynamic model) */
    double ambient_C;     /* AUSTENITE: rest temperature for the rest fraction (21) */
    size_t steps;         /* RK4 steps of the BVP (0: 2000) */
    int force_bvp;        /* 1: the BVP even where the closed form holds (tests) */
} model_static_design_options;

void model_static_design_options_default(model_static_design_options *o);

/* 1 when the ch. 2 closed form (2.24)-(2.25) is exact for `a`: law CH2, a
 * unimorph without profile, discrete holders or gravity (a payload only
 * loads the beam under gravity). Else the BVP is solved. */
int model_static_design_closed_form(const core_actuator *a, const model_static_design_options *o);

typedef struct model_static_design {
    int closed_form;       /* 1: (2.24)-(2.25); 0: the static BVP (KINSOL) */
    double tension_N;      /* total wire tension, all runs */
    double stress_Pa;      /* tension / (q pi d0^2/4) */
    double tip_x_m, tip_y_m, tip_theta_rad;
    double wire_length_m;  /* one run along the beam at that state */
    long bvp_solves;       /* BVP solves spent (0 for the closed form) */
} model_static_design;

/* Solves the static state of actuator `a` (type unimorph or series; wiring:
 * per_segment and gravity on a profiled beam are refused with status 2):
 * the BVP's tension is the one unknown of a KINSOL solve whose residual is
 * the wire law at the BVP's wire length. The markers' positions (a->markers_mm,
 * beam frame, mm) go to x_mm, y_mm (caller-owned, a->n_markers; both may be
 * NULL). No fabrication bend (M_fab = 0): the beam starts straight. */
int model_static_design_solve(const core_actuator *a, const model_static_design_options *o,
                              double *x_mm, double *y_mm, model_static_design *out,
                              core_error *err);

/* ------------------------------------------------------------------------ */
/* Dynamic planar Cosserat rod (seed ch. 3, spec §2.10-2.12, §2.14)         */
/* ------------------------------------------------------------------------ */

/* The rod's constants (inextensible, unshearable: nu = (1, 0)). */
typedef struct model_cosserat_params {
    double length_m;             /* l_b */
    size_t nodes;                /* N_nodes, >= 3 (seed: 101, ds = 1 mm) */
    double EJ_Nm2;               /* K_k = E_b J_b (3.41b) */
    double rhoA_kg_m;            /* rho_b A_b */
    double rhoJ_kg_m;            /* rho_b J_b (rotary inertia per length) */
    double damping_Nm2s;         /* B_k, Kelvin-Voigt bending damping (3.40) */
    double rest_curvature_per_m; /* u3^0 (uniform), e.g. M_fab/EJ */
    double gravity_m_s2[2];      /* gvec, global; (+g, 0) for a beam hanging from
                                    its clamp; (0, 0) = off (the seed) */
    double payload_kg;           /* point mass at the tip (0: none) */
    double alpha_B;              /* BDF-alpha parameter (seed -0.2; -0.5 is the
                                    trapezoidal rule, 0 is BDF2) */
    /* Varying section (spec §4.2; borrowed, n_profile = 0: uniform): at every node
     * K_k = modulus_Pa J(s), rho A(s), rho J(s) with density_kg_m3, and
     * B_k(s) = damping_Nm2s J(s)/J(0). */
    const core_profile_point *profile;
    size_t n_profile;
    double modulus_Pa, density_kg_m3;
    /* Series wire groups (spec §4.1, §4.3; borrowed, n_segments = 0: none): the
     * signed offset h(s) = side * offset_m of the segment holding s enters the
     * constitutive law as the section-cut moment T h(s) of the wire tension T set
     * by the coupled model (0 for the rod alone). */
    const core_segment *segments;
    size_t n_segments;
    /* holders.glued (borrowed profile/thickness as in model_bvp_load): the signed offset
     * follows the section, h(s) = side (t(s)/2 + holder height), and enters as the
     * section-cut moment T h tau_a with tau_a = tau . a from h_s (§4.1). Discrete
     * holders (holders.n, at most 64): point loads T (e_j - e_{j-1}) and their moments
     * at the nodes nearest the holders (§4.2), from the tension and chord angles the
     * coupled model sets; holders must be at least ds/2 from the clamp and on distinct
     * nodes. */
    model_wire_holders holders;
    double wire_offset_m;        /* a unimorph's constant wire offset (discrete holders
                                    without glue or segments) */
    int wire_groups_per_segment; /* 1: each segment's wire group has its own tension
                                    (wiring: per_segment, spec §4.3), set by the coupled
                                    model; 0: one tension along all segments */
} model_cosserat_params;

/* From a unimorph actuator: l_b, E_b w t^3/12, rho_b w t, rho_b w t^3/12,
 * B_k, payload, gravity (+g along the clamp axis when a->gravity), nodes
 * 101, alpha_B -0.2, no rest curvature. */
void model_cosserat_params_from_actuator(model_cosserat_params *p, const core_actuator *a);

/* From an actuator with a varying profile or series segments: as
 * model_cosserat_params_from_actuator, plus the borrowed profile/segments and
 * holders (holder_height_mm, holders_mm; the actuator must outlive the rod),
 * wiring: per_segment, and, for a profile, EJ, rho A, rho J at s = 0 in the
 * scalar fields (the residual scales). */
void model_cosserat_params_from_layout(model_cosserat_params *p, const core_actuator *a);

/* A rod with its state and BDF-alpha histories (opaque). */
typedef struct model_cosserat model_cosserat;

/* Creates a straight rod at rest, time step `dt_s`. NULL with `err` set on
 * bad parameters or allocation failure. */
model_cosserat *model_cosserat_create(const model_cosserat_params *p, double dt_s,
                                      core_error *err);
void model_cosserat_destroy(model_cosserat *r);

/* Static equilibrium (q = omega = 0) under the external tip force (global,
 * N) and tip moment (N m); the rod is then at rest there: y(-1) = y(-2) =
 * y(0), y_t(-1) = 0 (spec §2.14). */
int model_cosserat_solve_static(model_cosserat *r, const double tip_force_N[2],
                                double tip_moment_Nm, core_error *err);
/* One BDF-alpha time step (3.42)-(3.44) of dt under the given tip loads:
 * shooting on (n1, n2, m)(0) with KINSOL (line search, dense, Jacobian
 * reused between steps), warm-started from the previous step. */
int model_cosserat_step(model_cosserat *r, const double tip_force_N[2], double tip_moment_Nm,
                        core_error *err);

/* Position (m) and angle (rad) at arc length s in [0, L], interpolated
 * between nodes (second order); any output may be NULL. */
void model_cosserat_point(const model_cosserat *r, double s_m, double *x_m, double *y_m,
                          double *theta_rad);
/* Tip angle theta(L) and angular velocity omega3(L). */
void model_cosserat_tip(const model_cosserat *r, double *theta_rad, double *omega_rad_s);
/* Shooting passes (residual evaluations) since creation. */
long model_cosserat_evaluations(const model_cosserat *r);

/* ------------------------------------------------------------------------ */
/* Dynamic unimorph: the rod coupled to the hybrid SMA model (spec §2.13-14) */
/* ------------------------------------------------------------------------ */

typedef struct model_unimorph_options {
    size_t nodes;       /* N_nodes (default 101) */
    double dt_s;        /* time step (default 0.025 s: the tip is then within 0.1 mm of
                           the dt -> 0 solution through the switch-on/off transients; the
                           seed's 0.05 s leaves up to 0.16 mm there, 0.0003 mm in holds) */
    double alpha_B;     /* BDF-alpha (default -0.2) */
    double ambient_C;   /* T_E (default 21) */
    double T0_C;        /* initial wire temperature (NaN: ambient) */
    double sigma0_Pa;   /* initial stress (NaN: spec §3.3, max(0, E_M (eps_pre - eps_tr))) */
    double moment_fab_Nm; /* fabrication bend (2.26) as the rest curvature u3^0 = M_fab/EJ
                             (spec §3.2; 0: none). Spec §3.3's alternative, the rest bend
                             as wire prestress, is sigma0_Pa = M_fab/(n_w A_cs h) with
                             moment_fab_Nm = 0: use one or the other, not both */
    double t0_s;        /* start time (NaN: min(first output time, 0)) */
    double dead_band;   /* switching dead band, °C/s (default 1e-3) */
    int max_halvings;   /* step retries/refinements with dt/2, dt/4, ... (default 4) */
    double tol_mm;      /* local error control: a step whose tip leaves the extrapolation
                           of its history by more than tol_mm (as an arc, L |d theta|) is
                           redone as two half steps (default 0: fixed steps, as the
                           seed; 0.02 cuts the transient error at dt 0.05 s from 0.16
                           to 0.11 mm for 1.6x the steps) */
    int naive_newton;   /* 1: a fresh Jacobian at every solve and a cold start from the
                           initial state instead of the previous step (the benchmark's
                           baseline); 0 (default): warm start, Jacobian reused */
    /* Called on the simulating thread as each requested time is sampled, in order
     * k = 0, 1, ..., n - 1, with that sample's marker positions (n_markers each, mm,
     * beam frame): the values the result will hold, valid during the call only. Lets
     * the caller write model.csv while the model runs. NULL (default): not called. */
    void (*on_sample)(void *user, size_t k, const double *x_mm, const double *y_mm,
                      size_t n_markers);
    void *on_sample_user;
} model_unimorph_options;

void model_unimorph_options_default(model_unimorph_options *o);

/* Samples of a simulation at the requested times. */
typedef struct model_unimorph_result {
    size_t n_times, n_markers;
    double *time_s;           /* n_times, as requested */
    double *marker_s_m;       /* n_markers arc lengths */
    double *x_mm, *y_mm;      /* n_times x n_markers, beam frame (index t*n_markers + j) */
    double *tip_x_mm, *tip_y_mm, *tip_angle_rad; /* n_times */
    double *max_curvature_per_m; /* n_times: max |u3| over the nodes */
    model_sma_trace *sma;     /* T, sigma, xi, mode at each time (the first wire group) */
    size_t n_groups;          /* wire groups: 1, or one per segment (wiring: per_segment) */
    model_sma_trace **group_sma; /* n_groups traces, clamp first; group_sma[0] is sma */
    double *resistance_ohm;   /* n_times: R_total = sum over the groups of n_w rho_e l_run/A_cs
                                 (the groups and runs in series, spec §4.3) */
    long steps;               /* accepted time steps (substeps included) */
    long evaluations;         /* shooting passes (residual evaluations) */
    long newton_iterations;   /* summed over steps */
    long mode_switches;       /* hybrid jumps applied */
    long retries;             /* steps that did not converge and were redone with dt/2 */
    long refined;             /* steps split in two by the local error control */
} model_unimorph_result;

void model_unimorph_result_destroy(model_unimorph_result *r);

/* Simulates the dynamic unimorph of actuator `a` (type unimorph, or series
 * with one continuous wire along its segments, spec §4.3, or with wiring:
 * per_segment one wire group per segment, each anchored at its segment's ends
 * with its own hybrid SMA state (T, sigma, xi0, mode), convection averaged over
 * its segment and the same current (electrically in series), at most 16; a
 * beam.profile_mm gives the varying section of §4.2, holder_height_mm the
 * offset following it) driven by
 * `drive` from options->t0_s to the last of the `n` ascending `times_s`.
 * One time step solves beam and SMA together (monolithic): KINSOL on
 * z = (n1(0), n2(0), m(0), then sigma, T of each wire group) with the free-tip BCs (3.46), the
 * algebraic constitutive law (3.1) for sigma (no stress drift, spec §2.14)
 * with the wire strain from the tip angle (§2.13), and the heat balance
 * (3.13) (Delta-l power term) discretised by BDF-alpha; h_c is the
 * length-average of the local law over the previous step's shape (lagged
 * one step). After each step the switching rule is checked; on a jump the
 * step is re-solved from the jumped state. Non-converging steps are retried
 * with dt/2^k; a failure is reported with its time. The result holds the
 * configuration at every marker's arc length (a->markers_mm) at every
 * requested time (linear interpolation between steps). The caller destroys
 * *out. */
int model_unimorph_simulate(const core_actuator *a, const model_drive *drive,
                            const double *times_s, size_t n,
                            const model_unimorph_options *options,
                            model_unimorph_result **out, core_error *err);

/* model.csv for a beam: frame,time_s,marker,x_mm,y_mm (frame = sample
 * index), one row per time per marker, written atomically. */
int model_unimorph_write_csv(const model_unimorph_result *r, const char *path, core_error *err);

/* The same file in parts: model_unimorph_csv_open opens it (temporary name
 * until core_csv_close) with its header; model_unimorph_csv_rows writes
 * samples k0..k1-1, time_s[k] and the n_markers positions x_mm, y_mm at
 * [k * n_markers + j]. On an error the caller aborts the writer. */
int model_unimorph_csv_open(core_csv_writer *w, const char *path, core_error *err);
int model_unimorph_csv_rows(core_csv_writer *w, const double *time_s, const double *x_mm,
                            const double *y_mm, size_t n_markers, size_t k0, size_t k1,
                            core_error *err);

/* How long a model driven by a recording runs before its first frame, at
 * that frame's current, s: several thermal time constants of a 0.1 mm wire,
 * so the wire has settled under the floor current (spec §3.3: "pre-roll a
 * few seconds at the recorded initial current"). */
#define MODEL_PREROLL_S 5.0

/* The fabrication moment M_fab (rest curvature M_fab/EJ) that makes the
 * dynamic model's settled rest state match a tracked rest frame (markers
 * x_mm, y_mm at a->markers_mm, beam frame). (2.26) fits the whole rest bend
 * as M_fab, but at rest the prestrained wire already bends the strip, so
 * counting that bend twice would put the model's rest shape off by the
 * wire's moment: the (2.26) arc's tip angle is the target, and M_fab is
 * found by the secant method on the model's tip angle at `t_rest_s` after
 * `preroll_s` of simulation under `drive` (spec §3.3: pre-roll at the
 * recorded initial current). `options` as for model_unimorph_simulate
 * (its moment_fab_Nm and t0_s are replaced). */
int model_unimorph_fit_rest_moment(const core_actuator *a, const double *x_mm, const double *y_mm,
                                   const model_drive *drive, double t_rest_s, double preroll_s,
                                   const model_unimorph_options *options, double *moment_Nm,
                                   core_error *err);

/* --- Incremental stepper (issue 16: streaming sensing and the observer) --- */

/* The coupled unimorph of model_unimorph_simulate stepped one fixed step at
 * a time under a current the caller gives per step, so that a stream of log
 * samples can drive it without knowing the future, and so that a state
 * estimator can copy it, correct its thermal/phase state and step the copies
 * (finite-difference Jacobians). Opaque; create/destroy. */
typedef struct model_unimorph_stepper model_unimorph_stepper;

/* The model of actuator `a` (borrowed: keep it alive) at rest at time t0_s
 * (spec §3.3 initial state), with `options` (NULL: defaults; t0_s is
 * ignored; the step is options->dt_s). NULL with `err` set on failure. */
model_unimorph_stepper *model_unimorph_stepper_create(const core_actuator *a,
                                                      const model_unimorph_options *options,
                                                      double t0_s, core_error *err);
void model_unimorph_stepper_destroy(model_unimorph_stepper *s);
/* Copies the whole state (time, wire, rod and its histories) of `src` into
 * `dst`, a stepper created with the same actuator and options. The solvers'
 * reused Jacobians are not copied: a copy's next step agrees with the
 * source's to the solver tolerance (1e-9), not bit for bit. */
void model_unimorph_stepper_copy(model_unimorph_stepper *dst, const model_unimorph_stepper *src);
/* One step of dt_s from time() under the constant current `current_A` (the
 * caller's zero-order hold); halved up to max_halvings times on failure. */
int model_unimorph_stepper_step(model_unimorph_stepper *s, double current_A, core_error *err);
/* The time of the state, s, and the step, s. */
double model_unimorph_stepper_time(const model_unimorph_stepper *s);
double model_unimorph_stepper_dt(const model_unimorph_stepper *s);

/* The state read out after a step (the first wire group). */
typedef struct model_unimorph_state {
    double tip_x_mm, tip_y_mm, tip_angle_rad; /* beam frame */
    double temperature_C, stress_Pa, xi;      /* the wire's hybrid SMA state */
    double xi0;                               /* its phase history variable */
    model_sma_mode mode;
    double resistance_ohm;                    /* R_total as model_unimorph_result's */
} model_unimorph_state;

void model_unimorph_stepper_state(const model_unimorph_stepper *s, model_unimorph_state *out);
/* Positions (mm, beam frame) at arc lengths s_m[0..n-1]. */
void model_unimorph_stepper_points(const model_unimorph_stepper *s, const double *s_m, size_t n,
                                   double *x_mm, double *y_mm);
/* Sets the first wire group's temperature and martensite fraction (a state
 * estimator's correction): T shifts the temperature history as a whole (its
 * rate is kept), xi is reached through the phase history variable xi0 at the
 * current mode, T and stress (xi is affine in xi0 there; where xi does not
 * depend on xi0, e.g. deep in austenite, xi stays what T and the stress give);
 * xi NaN: xi0 is kept and xi follows the kinetics at the new T. The rod and
 * the stress follow at the next step. */
void model_unimorph_stepper_set_thermal(model_unimorph_stepper *s, double temperature_C,
                                        double xi);
/* The factor on the convection coefficient h_c of every later step (1: the
 * law of spec §2.7 as it is), and its present value. */
void model_unimorph_stepper_set_convection_scale(model_unimorph_stepper *s, double scale);
double model_unimorph_stepper_convection_scale(const model_unimorph_stepper *s);
/* R_total at the present geometry and stress with the wire at (T, xi), Ohm
 * (xi NaN: the kinetics' xi at T, xi0 kept). */
double model_unimorph_stepper_resistance_at(const model_unimorph_stepper *s,
                                            double temperature_C, double xi);

/* (end of part 2) */

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_MODEL_H */
