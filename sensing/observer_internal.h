/* observer_internal.h — the hybrid model run sample by sample (the physics
 * features of a stream, and the observer: an extended Kalman filter of the
 * wire's temperature and martensite fraction), shared by the sensing sources
 * that train, save and apply it. Not for other stages. */
#ifndef SMALAB_SENSING_OBSERVER_INTERNAL_H
#define SMALAB_SENSING_OBSERVER_INTERNAL_H

#include "sensing.h"

#include <stddef.h>

/* ---- the filter's linear algebra (ekf.c), row-major, n, m <= SENSING_EKF_MAX */
enum { SENSING_EKF_MAX = 4 };
/* P = F P F' + Q (n x n). */
void sensing_ekf_predict(size_t n, const double *F, const double *Q, double *P);
/* C = J P J' (J: m x n), a covariance carried through a linear map. */
void sensing_ekf_project(size_t n, size_t m, const double *J, const double *P, double *C);
/* The measurement update for the innovation nu = z - h(x) with H = dh/dx (m x
 * n) and measurement covariance R (m x m): S = H P H' + R (Cholesky), K = P H'
 * S^-1, x += K nu, P = (I - K H) P (I - K H)' + K R K'; *nis (or NULL) gets
 * nu' S^-1 nu. -1 when S is not positive definite (x, P unchanged). */
int sensing_ekf_update(size_t n, size_t m, double *x, double *P, const double *H,
                       const double *innovation, const double *R, double *nis);

/* ---- the observer's parameters (estimated by sensing_observer_fit) */
typedef struct sensing_observer_params {
    int enabled;            /* 0: the open-loop model (physics features) */
    double r_var_ohm2;      /* measurement noise variance of R_tot = V_tot/I, Ohm^2 */
    double bias_ohm;        /* R_tot - model R (leads, contacts, what the resistance law
                               misses under deformation), Ohm */
    double q_T_C2_s;        /* process noise density of the wire temperature, °C^2/s */
    double q_scale_s;       /* ... of the convection scale, 1/s */
    double train_tip_rmse_mm; /* its tip RMSE on the training recordings: the shape
                               model's own error, which the state covariance lacks */
    double moment_fab_Nm;   /* the fabrication bend (2.26) the model runs with (observer:
                               fitted to the training rest frames; physics features: 0) */
    /* what the model's rest shape misses: mean tracked - model over the training
     * rest frames, tip x, y (mm), angle (deg), then the markers' x, y (mm) */
    double offset[3 + 2 * 64];
    size_t n_markers;       /* markers of the offsets (<= 64) */
    double current_min_A, current_max_A, r_min_ohm, r_max_ohm; /* training range */
} sensing_observer_params;

/* What the model (open loop or observed) gives at one sample. */
typedef struct sensing_physics_out {
    double tip_x_mm, tip_y_mm, tip_angle_deg;
    double temperature_C, stress_MPa, xi, resistance_ohm;
    double tip_sigma_mm; /* observer: sqrt of the trace of the tip's xy covariance
                            propagated from the state covariance (NaN open loop) */
    double nis;          /* normalised innovation squared summed over the updates
                            made at this sample (grid points since the last one) */
    int n_updates;       /* their number */
    double x_mm[64], y_mm[64]; /* the markers (n_markers of the stream) */
} sensing_physics_out;

typedef struct sensing_physics_stream sensing_physics_stream;

/* The hybrid model of `a` (borrowed) at `ambient_C`, without a fabrication
 * bend, pre-rolled MODEL_PREROLL_S at the first sample's current, then
 * stepped on its own grid (dt 25 ms) with the current of each step taken at
 * the step's start (interpolated between samples: causal, so a stream needs
 * no future sample), and read out at each sample by interpolation between
 * the grid levels around it. With `op->enabled` the observer corrects the
 * state at every grid point from R_tot (interpolated between samples).
 * `marker_s_m` (n_markers <= 64, may be 0) are the arc lengths to read out. */
sensing_physics_stream *sensing_physics_stream_create(const core_actuator *a, double ambient_C,
                                                      const sensing_observer_params *op,
                                                      const double *marker_s_m, size_t n_markers,
                                                      core_error *err);
void sensing_physics_stream_destroy(sensing_physics_stream *s);
/* One sample: time (s, increasing), current (A) and the measured R_tot
 * (Ohm, NaN: none). A sample without a finite time and current does not
 * drive the model and gets NaN outputs (returns 1); 0 for a prediction, -1
 * on a model failure. */
int sensing_physics_stream_push(sensing_physics_stream *s, double t, double current_A,
                                double r_measured_ohm, sensing_physics_out *out,
                                core_error *err);

/* The open-loop model of `a` with fabrication moment M_fab (2.26) driven
 * by n samples (time, current; the measured R_tot for the ratio column, NaN:
 * none): the SENSING_PHYSICS_NAMES columns of sample k at out + k stride.
 * Returns how many samples drove the model (a time and a current), or -1. */
int sensing_physics_drive(const core_actuator *a, double ambient_C, double moment_fab_Nm,
                          size_t n, const double *time_s, const double *current_A,
                          const double *r_measured_ohm, double *out, size_t stride,
                          core_error *err);

/* The SENSING_PHYSICS_NAMES columns of one sample (x: SENSING_N_PHYSICS)
 * from the model's read-out and the measured R_tot. */
void sensing_physics_row(const sensing_physics_out *o, double r_measured_ohm, double *x);

/* ---- training (observer_train.c) */

/* One recording's log and tracked markers, frame by frame, as the observer
 * uses them. */
typedef struct sensing_observer_data {
    size_t n, n_markers;
    double *time_s, *current_A, *r_ohm; /* R_tot = V_tot/I (NaN below 1 mA) */
    unsigned char *tracked; /* every marker and R_tot finite: a frame to score or fit */
    double *tip;            /* n x 3: tracked tip x, y (mm), angle (deg) */
    double *cfg;            /* n x 2 n_markers: x0, y0, x1, y1, ... (mm) */
    int group;              /* the waveform group */
} sensing_observer_data;

/* Reads OUT/signals.csv (V_tot = the column `total`) and OUT/markers.csv. */
int sensing_observer_data_read(const sensing_recording_ref *rec, const char *total,
                               sensing_observer_data *d, core_error *err);
void sensing_observer_data_free(sensing_observer_data *d);

/* The fabrication moment M_fab (2.26; model_unimorph_fit_rest_moment, as
 * `smalab fit`) of the first tracked rest frame (the current within 2 mA of
 * the first frame's) of each recording data[i] with use[i] != 0, averaged;
 * 0 for a series actuator (it bends both ways: it starts straight) or
 * without a rest frame. */
int sensing_rest_moment(const core_actuator *a, double ambient_C, const sensing_observer_data *data,
                        size_t n, const unsigned char *use, double *moment, core_error *err);

/* The observer's parameters from the recordings `data[i]` with use[i] != 0
 * (documented at the definition); filter 0: the open-loop model's (its
 * offsets and ranges only, enabled 0). */
int sensing_observer_fit(const core_actuator *a, double ambient_C,
                         const sensing_observer_data *data, size_t n, const unsigned char *use,
                         int filter, sensing_observer_params *op, core_error *err);
/* Runs the model (open loop or observed) over every frame of d: outs[k]
 * (d->n) get the read-outs, *nis / *n_nis (may be NULL) the innovation sums. */
int sensing_observer_run(const core_actuator *a, double ambient_C,
                         const sensing_observer_params *op, const sensing_observer_data *d,
                         sensing_physics_out *outs, double *nis, size_t *n_nis, core_error *err);
/* Running sums of held-out scores (tip squared error, angle squared error,
 * config RMSE sum, max, frames), their merge and the scores (spec §2.16;
 * train.c), shared by the regressors' and the observer's cross-validation. */
typedef struct sensing_score_sums {
    double tip_se, angle_se, cfg_sum, tip_max;
    size_t n;
} sensing_score_sums;
void sensing_score_merge(sensing_score_sums *all, const sensing_score_sums *fold);
sensing_scores sensing_score_final(const sensing_score_sums *s, int has_angle);
/* Adds the scores of the observer on recording `d` to the running sums. */
int sensing_observer_score(const core_actuator *a, double ambient_C,
                           const sensing_observer_params *op, const sensing_observer_data *d,
                           sensing_score_sums *sums, core_error *err);
/* One frame's prediction row (SENSING_PREDICTION_COLUMNS from column 2 on:
 * tip x, y, angle, sigma, out_of_range) from the observer's read-out:
 * tip_sigma_mm = sqrt(sigma_cov^2 + train_tip_rmse_mm^2), the state
 * covariance carried to the tip and the shape model's training error. */
void sensing_observer_fill_row(const sensing_observer_params *op, const sensing_physics_out *o,
                               double current_A, double r_ohm, double *row);

#endif
