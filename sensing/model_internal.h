/* model_internal.h — the sensing model and its training data, shared by the
 * sources that build, validate, save and apply it (not for other stages). */
#ifndef SMALAB_SENSING_MODEL_INTERNAL_H
#define SMALAB_SENSING_MODEL_INTERNAL_H

#include "sensing.h"
#include "internal.h"
#include "observer_internal.h"

enum { MAX_COMPONENTS = 6, NAME_SIZE = 64, N_REQUIRED = 3, MAX_CALIBRATION = 8 };

struct sensing_model {
    sensing_algorithm algorithm;
    sensing_regressor *regressor;
    size_t n_features;
    char (*features)[NAME_SIZE];
    size_t n_voltages;
    char (*voltages)[NAME_SIZE];
    char total[NAME_SIZE];
    /* targets: tip x, y, (angle), then n_pc principal components of the
     * marker configuration (x0, y0, x1, y1, ...) about its mean */
    size_t n_markers;
    int has_angle;
    size_t n_pc;
    double *cfg_mean;   /* 2 n_markers */
    double *components; /* n_pc x 2 n_markers, orthonormal rows */
    size_t n_recordings;
    char (*recording_names)[256];
    char (*recording_groups)[NAME_SIZE];
    size_t *recording_frames;
    sensing_cv_row *rows;
    size_t n_rows;
    sensing_train_options options;
    /* hybrid: physics features of `actuator` at ambient_C; the tip outputs are
     * residuals about the model's tip (feature columns phys_col[0..2]) */
    int physics;
    core_actuator actuator; /* owned copy when physics */
    double ambient_C;
    size_t reg_first;       /* the regressor's inputs: features reg_first .. n_features - 1
                               (a fitted physics: its own columns only; else 0, all) */
    double moment_fab_Nm;   /* the fabrication moment the model runs with (2.26), fitted to
                               the training recordings' rest frames (0: models saved before) */
    long phys_col[3];
    /* hybrid: the linear calibration of the model's tip fitted before the
     * regressor (calibration.c): tip += coef[o] + sum_c coef[(1 + c) 3 + o] z_c,
     * z_c = (x[calib_col[c]] - calib_mean[c]) / calib_scale[c]; n_calib 0: none */
    size_t n_calib;
    long calib_col[MAX_CALIBRATION];
    double calib_mean[MAX_CALIBRATION], calib_scale[MAX_CALIBRATION];
    double calib_coef[(1 + MAX_CALIBRATION) * 3];
    /* uncertainty and range (fitted on every training row) */
    double *feature_min, *feature_max; /* n_features each */
    double heldout_tip_rmse_mm; /* the saved algorithm's worst held-out tip RMSE */
    sensing_observer_params observer; /* algorithm SENSING_OBSERVER: its parameters */
};

/* One row of predictions (SENSING_PREDICTION_COLUMNS, frame and time already
 * set) from the features x, the outputs y (tip restored here) and their
 * spreads s. */
void sensing_model_fill_row(const sensing_model *m, const double *x, double *y, const double *s,
                            double *row);

/* The regressor's inputs (features from m->reg_first on) of n full feature
 * rows X: into R (n x (n_features - reg_first)); R may be X when reg_first is 0. */
const double *sensing_model_regressor_inputs(const sensing_model *m, const double *X, size_t n,
                                             double *R);

/* Adds the model's tip (physics feature columns of row `x`) back to the tip
 * residuals in `y`; no-op without physics. */
void sensing_model_restore_tip(const sensing_model *m, const double *x, double *y);
/* Sets phys_col from the feature names; fails when one is missing. */
int sensing_model_find_physics(sensing_model *m, core_error *err);

/* Every usable frame of every recording: features, tip and configuration. */
typedef struct dataset {
    size_t n, capacity, n_features, n_markers;
    int has_angle;
    double *X, *tip, *cfg; /* n x p, n x 3, n x 2 n_markers */
    int *group;
    unsigned char *for_training; /* decimated to train_rate_hz */
    char (*features)[NAME_SIZE];
    size_t n_voltages;
    char (*voltages)[NAME_SIZE];
    char total[NAME_SIZE];
    size_t n_groups;
    char groups[64][NAME_SIZE];
    const core_actuator *actuator; /* physics features when non-NULL */
    double ambient_C, moment_fab_Nm; /* ... at this room temperature and M_fab */
    size_t phys_first;    /* the first physics column (physics: n_features - SENSING_N_PHYSICS) */
    /* per recording, what drives its physics: every frame's time, current and
     * R_tot, and its rows row0 .. row0 + n_rows - 1 with their frame indices */
    size_t n_drives;
    struct dataset_drive {
        size_t n_frames, row0, n_rows;
        double *time_s, *current_A, *r_ohm;
        size_t *frame;
    } *drives;
} dataset;

void sensing_dataset_free(dataset *d);
/* Appends the usable frames of one recording (its signals.csv and markers.csv);
 * the first recording fixes the columns. Rows are marked for training at most
 * at `rate_hz`; `*frames_used` gets the recording's row count. */
int sensing_dataset_append(dataset *d, const sensing_recording_ref *rec, double rate_hz,
                           size_t *frames_used, core_error *err);
/* Recomputes every row's physics columns with actuator `a` and fabrication
 * moment M_fab (a cross-validation fold's, fitted to its training recordings
 * only); fails when a row's features are no longer finite. */
int sensing_dataset_physics(dataset *d, const core_actuator *a, double moment_fab_Nm,
                            core_error *err);

/* The hybrid calibration (calibration.c): sets calib_col from the feature
 * names (fails when one is missing); fits it by least squares to the tip
 * residuals of dataset rows `rows` (no-op without physics); adds it to the
 * tip outputs y[0..2) (and y[2] with an angle) of feature row x; the name of
 * calibration feature c. */
int sensing_calibration_columns(sensing_model *m, core_error *err);
int sensing_calibration_fit(sensing_model *m, const dataset *d, const size_t *rows, size_t n,
                            core_error *err);
void sensing_calibration_apply(const sensing_model *m, const double *x, double *y);
const char *sensing_calibration_feature(size_t c);

/* Regressor outputs: tip x, y, (angle), then the principal components. */
size_t sensing_model_n_outputs(const sensing_model *m);
/* The regressor's file name inside a model folder. */
const char *sensing_regressor_file(sensing_algorithm a);

/* The observer as a sensing model (observer_model.c): its rows of the
 * comparison table (one per held-out group of `groups`, then "all"), with
 * the pooled and worst held-out tip RMSE, and its refit on every recording
 * into m->observer; needs m->actuator, m->total, m->ambient_C. The fold that
 * holds out groups[g] runs fold_actuators[g] (n_groups entries). */
int sensing_observer_cross_validate(sensing_model *m, const sensing_recording_ref *recs,
                                    size_t n_recs, const char (*groups)[NAME_SIZE],
                                    size_t n_groups, const core_actuator *const *fold_actuators,
                                    sensing_cv_row *rows, size_t *n_rows, double *pooled,
                                    double *worst, core_error *err);
/* Every frame of `signals` (rows: n_rows x SENSING_PREDICTION_COLUMNS). */
int sensing_observer_predict(const sensing_model *m, const sensing_table *signals,
                             const char *source, double *rows, core_error *err);
/* One sample at a time, as sensing_observer_predict (identical rows). */
typedef struct sensing_observer_stream sensing_observer_stream;
sensing_observer_stream *sensing_observer_stream_create(const sensing_model *m, core_error *err);
void sensing_observer_stream_destroy(sensing_observer_stream *os);
/* row[1..6] from one sample (row[0] is the caller's); 0, or -1 on a model failure. */
int sensing_observer_stream_push(sensing_observer_stream *os, double t, double current_A,
                                 double v_total_V, double *row, core_error *err);
/* sensing_model.json's "observer" object. */
void sensing_observer_to_json(const sensing_observer_params *op, struct cJSON *root);
int sensing_observer_from_json(sensing_observer_params *op, const struct cJSON *root,
                               const char *path, core_error *err);

#endif
