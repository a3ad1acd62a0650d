/* sensing.h — voltage self-sensing of an SMA actuator's configuration (seed ch. 5,
 * model-equations.md §4.4).
 *
 * Three layers, each usable alone:
 *   1. The length theory of a linear wire (§4.4): a probe pair spanning a known,
 *      deformation-independent wire length l_p gives the whole wire's length from
 *      two voltages, without knowing the resistivity, area, current or phase.
 *   2. Features and targets: per-frame features from a synced signals table
 *      (signals.csv, with the SMA's hysteresis history) and per-frame targets from
 *      tracked markers (markers.csv).
 *   3. Regressors behind one interface (least squares, ridge on a quadratic
 *      expansion, k nearest neighbours, gradient-boosted trees and a random
 *      forest through XGBoost), grouped cross-validation, and a saved sensing
 *      model that turns a signals table into sensing.csv rows.
 *
 * Units: lengths in the length-theory API are SI (m, V); features and targets are
 * in the output units of interfaces.md §3 (mm, degrees, s, A, V, Ohm).
 * Memory: every create, load or read result is owned by the caller and released
 * with the matching destroy or free function. Errors: functions return 0 on success and
 * -1 with `err` set (core.h conventions).
 */
#ifndef SMALAB_SENSING_H
#define SMALAB_SENSING_H

#include "core.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* 1. Length theory of a linear wire (§4.4)                                  */
/* ------------------------------------------------------------------------ */

/* l = l_p V_tot / V_p: the current wire length from the voltage over the whole
 * wire and over a probe pair spanning the known wire length l_p. NaN when
 * V_p is 0 or an input is not finite. */
double sensing_wire_length_m(double probe_length_m, double v_total_V, double v_probe_V);

/* eps = l_p V_tot / (V_p l0) - 1: the strain from the unstrained length l0. */
double sensing_wire_strain(double probe_length_m, double v_total_V, double v_probe_V,
                           double l0_m);

/* One probe pair: its known wire length and measured voltage, with 1-sigma
 * uncertainties (0 = exact). */
typedef struct sensing_probe {
    double length_m;        /* l_p, m */
    double length_sigma_m;  /* delta l_p, m */
    double voltage_V;       /* V_p, V */
    double voltage_sigma_V; /* delta V_p, V */
} sensing_probe;

typedef struct sensing_length_estimate {
    double length_m;       /* weighted mean l^ = sum_j w_j l_pj V_tot / V_pj, m */
    double length_sigma_m; /* 1-sigma uncertainty of l^, m */
    double strain;         /* l^/l0 - 1 (NaN when l0 <= 0) */
    double strain_sigma;   /* length_sigma_m / l0 */
    size_t probes_used;    /* pairs with V_p != 0 that entered the mean */
} sensing_length_estimate;

/* Combines several probe pairs. Each pair's estimate l_j = l_pj V_tot/V_pj has
 * the independent relative error r_j = sqrt((dl_p/l_p)^2 + (dV_p/V_p)^2); the
 * weights are w_j ∝ 1/r_j^2 (equal weights when every r_j is 0; only the exact
 * pairs when some are). The V_tot error is common to every pair, so it is added
 * once: (dl/l)^2 = (dV_tot/V_tot)^2 + 1/sum_j r_j^-2. For one pair this is the
 * propagation law of §4.4. Fails when no pair has a non-zero voltage. */
int sensing_length_weighted(const sensing_probe *probes, size_t n_probes, double v_total_V,
                            double v_total_sigma_V, double l0_m, sensing_length_estimate *out,
                            core_error *err);

/* ------------------------------------------------------------------------ */
/* 2. Tables, features and targets                                          */
/* ------------------------------------------------------------------------ */

/* A numeric CSV file held in memory (signals.csv and the like are small: one
 * row per video frame). Fields "NaN"/"nan" read as NaN. */
typedef struct sensing_table {
    size_t n_rows, n_cols;
    char **names;   /* n_cols column names, owned */
    double *values; /* n_rows x n_cols, row-major, owned */
} sensing_table;

/* Reads a CSV with a header line through core_csv_read. Every field must be a
 * number or NaN; errors name file:line and the column. */
int sensing_table_read(const char *path, sensing_table *t, core_error *err);
/* The same from an open stream, errors naming `name` (fuzz_sensing reads
 * fmemopen'd bytes: no file system). */
int sensing_table_read_stream(FILE *fp, const char *name, sensing_table *t, core_error *err);
void sensing_table_free(sensing_table *t);
/* Index of the column called `name`, or -1. */
long sensing_table_column(const sensing_table *t, const char *name);

/* Per-frame features from a signals table `frame,time_s,current_A,<voltages>`
 * (interfaces.md §3). With V the voltage columns and V_tot the total (the
 * column labelled total/tot/v_tot/vtot/V_total, case-insensitive, else the one
 * of largest mean |V|), the features are, in this order:
 *   current_A; V:<name> for each voltage (V); R:<name> = V/I (Ohm);
 *   ratio:<name> = V/V_tot for each non-total voltage;
 *   R_tot@-0.1s, -0.2s, -0.5s, -1s and current_A@-0.1s ... -1s (lags, linear
 *   interpolation on the frame times; before the first frame its value is held);
 *   dR_tot/dt over the last 0.1 s (Ohm/s; its sign marks heating or cooling);
 *   energy_J: running electrical energy input I V_tot, leaky with tau = 1 s (a
 *   0.1 mm wire's thermal time scale) so it follows heat stored, not time;
 *   R_tot-max and R_tot-min: R_tot relative to its maximum and minimum since the
 *   last current change, and t_since_change_s. A "current change" is a frame
 *   where the trend of I over the last 0.2 s (dead band 2 mA) takes a sign
 *   different from the previous non-zero trend, or the first frame.
 * The history is the SMA's hysteresis: present voltages alone do not fix the
 * configuration. Rows where |I| < 1 mA (R undefined) are marked invalid. */
typedef struct sensing_features {
    size_t n_frames, n_features;
    char (*names)[64];  /* n_features feature names, owned */
    long *frame;        /* n_frames frame indices */
    double *time_s;     /* n_frames frame times, s */
    double *X;          /* n_frames x n_features, row-major */
    unsigned char *valid; /* 1 when every feature of the row is finite */
    char total_column[64]; /* the voltage used as V_tot ("" without voltages) */
} sensing_features;

/* Computes the features of `signals` (from file `source` for messages).
 * `total_column` names the voltage to use as V_tot (NULL: the rule above; a
 * trained model passes its own so that every recording is treated alike).
 * Fails when a required column (frame, time_s, current_A, the named total) is
 * missing, the times do not increase, or there are no voltage columns. */
int sensing_features_compute(const sensing_table *signals, const char *source,
                             const char *total_column, sensing_features *out,
                             core_error *err);
void sensing_features_free(sensing_features *f);

/* Physics-informed features (issue 16): the hybrid SMA + dynamic Cosserat
 * model of actuator `a` (model_unimorph_simulate, beam actuators) driven by
 * each frame's measured current (feature 0), pre-rolled 5 s at the first
 * frame's current as `smalab run` does, with the fabrication moment
 * `moment_fab_Nm` (2.26; a trained model's, fitted to its training recordings'
 * rest frames; 0: a straight strip). Appended to `f` in this order:
 *   model:tip_x_mm, model:tip_y_mm, model:tip_angle_deg (the model's tip),
 *   model:temperature_C, model:stress_MPa, model:martensite_fraction (its wire),
 *   model:R_ohm (its R_total), R_tot/model:R (measured over modelled resistance).
 * The length theory per tap segment is the ratio:<tap> feature already (under
 * one resistivity a segment's share of the wire length is V_k/V_tot, §4.4).
 * Rows where the model has no value become invalid. Fails with status 2 for a
 * linear actuator. */
enum { SENSING_N_PHYSICS = 8 };
extern const char *const SENSING_PHYSICS_NAMES[SENSING_N_PHYSICS];
int sensing_features_add_physics(sensing_features *f, const core_actuator *a, double ambient_C,
                                 double moment_fab_Nm, const char *source, core_error *err);

/* Tracked markers per frame (markers.csv), and the tip targets derived from
 * them: tip = the last marker (farthest from the clamp), tip angle = direction of
 * the last two markers, atan2(dy, dx) in degrees (NaN with fewer than 2 markers). */
typedef struct sensing_targets {
    size_t n_frames, n_markers;
    long *frame;          /* n_frames frame indices, increasing */
    double *time_s;       /* n_frames */
    double *x_mm, *y_mm;  /* n_frames x n_markers (beam frame), NaN when missing */
    double *tip_x_mm, *tip_y_mm, *tip_angle_deg; /* n_frames */
} sensing_targets;

int sensing_targets_read(const char *markers_csv, sensing_targets *out, core_error *err);
void sensing_targets_free(sensing_targets *t);

/* ------------------------------------------------------------------------ */
/* 3. Regressors (one interface, multi-output)                               */
/* ------------------------------------------------------------------------ */

typedef enum sensing_algorithm {
    SENSING_OLS = 0,      /* ordinary least squares with intercept (LAPACKE dgels) */
    SENSING_RIDGE = 1,    /* ridge regression on a degree-2 polynomial expansion */
    SENSING_KNN = 2,      /* k nearest neighbours on standardised features */
    SENSING_BOOSTING = 3, /* gradient-boosted trees (XGBoost) */
    SENSING_FOREST = 4,   /* random forest (XGBoost, num_parallel_tree, one round) */
    SENSING_OBSERVER = 5, /* no regressor: the hybrid model's state corrected from R_tot by
                             an extended Kalman filter (hybrid models only; observer.c) */
    SENSING_MODEL = 6,    /* the hybrid model alone: its (calibrated, unless fitted) tip plus
                             the training residual's mean (a least-squares fit of an
                             intercept; hybrid models only) */
    SENSING_N_ALGORITHMS = 7
} sensing_algorithm;

/* "ols", "ridge", "knn", "boosting", "forest", "observer", "model". */
const char *sensing_algorithm_name(sensing_algorithm a);
/* Parses a name as above; -1 when unknown. */
int sensing_algorithm_parse(const char *name);

typedef struct sensing_regressor_params {
    sensing_algorithm algorithm;
    unsigned seed;          /* every random generator (XGBoost `seed`) */
    int nthread;            /* XGBoost threads (2) */
    /* ridge */
    int poly_degree;        /* 1 or 2 (2): squares and pairwise products */
    double ridge_lambda;    /* penalty on standardised terms (1e-3 x rows) */
    /* knn */
    int knn_k;              /* neighbours averaged (5) */
    /* trees */
    int n_trees;            /* forest: trees (100), grown one per XGBoost round */
    int rounds;             /* boosting rounds (300; the forest ignores it) */
    double eta;             /* boosting: learning rate (0.1); forest: the weight of the
                               mean of its trees (1; each tree gets eta / n_trees) */
    int max_depth;          /* forest 20 (beyond what 5-row leaves reach on 10^5 rows), boosting 6 */
    double min_child_weight;/* min rows per leaf for squared error (forest 5, boosting 1) */
    double subsample;       /* rows per tree without replacement (forest 0.632, boosting 0.8) */
    double colsample_bynode;/* features tried per split (1.0, as sklearn) */
    double reg_lambda;      /* L2 on leaf values (forest 0: leaf = mean, as sklearn; boosting 1) */
    int max_bin;            /* quantile bins per feature when tree_method is "hist" (forest 32) */
    char tree_method[16];   /* "hist" (forest) or "exact" (boosting) */
} sensing_regressor_params;

/* The defaults above for `a`. The forest is scikit-learn's
 * RandomForestRegressor (100 trees, bootstrap, all features per split, grown
 * until the leaves are small) with the spec's min_samples_leaf 5 (4.4): 100
 * trees, each fitted to the labels in its own XGBoost round (constant
 * gradient, eta 1/100: the model's sum is the mean of the trees; one tree per
 * layer lets prediction walk them one at a time, 2.5x faster than
 * num_parallel_tree's single layer), subsample 0.632 (the expected
 * share of distinct rows in a bootstrap sample; XGBoost samples without
 * replacement), colsample_bynode 1, min_child_weight 5, lambda 0 (each leaf is
 * the mean of its rows, the prediction the mean of the trees), max_depth 20,
 * and histogram split search on 32 quantile bins. Against the one-to-one
 * mapping of sklearn's defaults (tree_method "exact", min_child_weight 1)
 * this trains 5-8x faster; it costs accuracy: bench_forest (10^5 rows x 12
 * features) test RMSE 1.044x sklearn's instead of 1.016x, and on the three
 * unimorph samples a held-out tip RMSE of 5.07-5.11 mm (seeds 1-3) instead
 * of 4.84 mm (64 bins: 4.83-4.94 mm). Set tree_method "exact" and
 * min_child_weight 1 for the one-to-one mapping. */
void sensing_regressor_defaults(sensing_regressor_params *p, sensing_algorithm a);

typedef struct sensing_regressor sensing_regressor;

sensing_regressor *sensing_regressor_create(const sensing_regressor_params *p,
                                            core_error *err);
/* Fits X (n_rows x n_features, row-major, finite) to Y (n_rows x n_outputs). */
int sensing_regressor_fit(sensing_regressor *r, const double *X, size_t n_rows,
                          size_t n_features, const double *Y, size_t n_outputs,
                          core_error *err);
/* Predicts Y_out (n_rows x n_outputs of the fit) for X (n_rows x n_features). */
int sensing_regressor_predict(const sensing_regressor *r, const double *X, size_t n_rows,
                              double *Y_out, core_error *err);
/* As sensing_regressor_predict, with S_out (n_rows x n_outputs, or NULL) the
 * spread of each prediction in output units: the standard deviation of the
 * forest's trees, or of the k nearest neighbours' targets; NaN for ols,
 * ridge and boosting (no ensemble to spread). */
int sensing_regressor_predict_spread(const sensing_regressor *r, const double *X, size_t n_rows,
                                     double *Y_out, double *S_out, core_error *err);
size_t sensing_regressor_n_features(const sensing_regressor *r);
size_t sensing_regressor_n_outputs(const sensing_regressor *r);
const sensing_regressor_params *sensing_regressor_get_params(const sensing_regressor *r);
/* Writes a fitted regressor to `path` atomically: an XGBoost UBJ model file
 * (XGBoosterSaveModelToBuffer) for the tree models, a JSON file for the others.
 * Loading gives bit-identical predictions. */
int sensing_regressor_save(const sensing_regressor *r, const char *path, core_error *err);
sensing_regressor *sensing_regressor_load(const char *path, sensing_algorithm a,
                                          core_error *err);
void sensing_regressor_destroy(sensing_regressor *r);

/* ------------------------------------------------------------------------ */
/* Grouped cross-validation                                                 */
/* ------------------------------------------------------------------------ */

/* Splits rows by group: test = rows of group `held_out`, train = every other
 * row, each in increasing order. `train`/`test` hold n_rows entries; the counts
 * are returned. Never a random split. */
void sensing_grouped_split(const int *group_of_row, size_t n_rows, int held_out,
                           size_t *train, size_t *n_train, size_t *test, size_t *n_test);

/* The waveform label of a recording: "step", "sine" or "trapezoid" when its
 * name contains step, sin (sine, sinus, sinusoidal) or trap (trapezoid,
 * trapezoidal), case-insensitive, first match in that order; else the whole
 * name (each unlabelled recording is then its own group). Writes at most
 * size-1 characters. */
void sensing_waveform_label(const char *recording_name, char *label, size_t size);

/* ------------------------------------------------------------------------ */
/* Scores (model-equations.md §2.16)                                        */
/* ------------------------------------------------------------------------ */

typedef struct sensing_scores {
    double tip_rmse_mm;    /* RMSE_EE = sqrt(mean ||tip_pred - tip_true||^2), mm */
    double angle_rmse_deg; /* RMSE of the tip angle, degrees (NaN without angles) */
    double config_rmse_mm; /* mean over frames of RMSE_cfg(t_k), mm */
    size_t frames;         /* frames scored */
    double tip_max_mm;     /* largest frame tip error ||tip_pred - tip_true||, mm */
} sensing_scores;

/* The physics baseline for a linear recording: from signals.csv and
 * markers.csv in `out_dir`, the length theory per frame, l^(t) from the
 * voltages `tapK` (K = 1 .. n_taps-1) over the probe spans taps_mm[K-1] ..
 * taps_mm[K] (the convention of `smalab sample`: voltages total, tap1,
 * tap2...) and `total`, weighted for a fixed voltage resolution (w ∝ V_p^2);
 * the predicted tip is the first usable frame's tracked tip moved along x by
 * l^(t) - l^(first frame) (x points from the clamp along the wire). The spans
 * are taken as known, deformation-independent lengths, as with probes fixed in
 * space; taps crimped to the wire stretch with it, and then l^ stays constant
 * and the baseline scores the whole motion as error (§4.4). Writes the
 * scores (angle NaN, config = tip). */
int sensing_linear_baseline(const char *out_dir, const double *taps_mm, size_t n_taps,
                            sensing_scores *out, core_error *err);

/* ------------------------------------------------------------------------ */
/* Sensing model: train, save, load, predict                                */
/* ------------------------------------------------------------------------ */

/* One recording's output folder as training data: OUT/signals.csv and
 * OUT/markers.csv, with a name (for the waveform group). */
typedef struct sensing_recording_ref {
    const char *name;    /* recording name (manifest `name`) */
    const char *out_dir; /* folder holding signals.csv and markers.csv */
    const char *group;   /* cross-validation group (manifest `group`); NULL or "": the
                            waveform label of `name` (sensing_waveform_label) */
} sensing_recording_ref;

/* The group of a recording: its declared group, else its name's waveform label. */
void sensing_recording_group(const sensing_recording_ref *rec, char *label, size_t size);

typedef struct sensing_train_options {
    unsigned seed;            /* (1) */
    double train_rate_hz;     /* training rows are taken at most at this rate of
                                 recording time, as adjacent frames are nearly
                                 identical (25); scoring uses every frame */
    unsigned algorithms;      /* bit mask of (1u << sensing_algorithm); 0 = all */
    int quiet;                /* 1: no progress on stderr */
    const core_actuator *actuator; /* borrowed; non-NULL: hybrid training, the physics
                                 features of this actuator's model are added and the tip
                                 targets are the residual tracked - model (every algorithm),
                                 less a linear calibration of the model's tip on its own
                                 state (tip, T, xi; least squares, refitted per fold) */
    const char *actuator_file;/* the file `actuator` was loaded from (copied into the
                                 saved model as actuator.yaml) */
    size_t n_fold_actuators;  /* per-fold actuators, e.g. fitted by `smalab fit` to each
                                 fold's training recordings only: the fold that holds out
                                 group fold_groups[i] runs the physics of fold_actuators[i];
                                 the other folds and the refit on every recording run
                                 `actuator` (borrowed arrays; 0: none) */
    const char *const *fold_groups;
    const core_actuator *const *fold_actuators;
    int physics_fitted;       /* 1: the actuators are fitted to the recordings (`sensing
                                 train --fit`): the model also carries the fabrication bend
                                 fitted to each fold's training rest frames, and the
                                 regressors learn its tip residual from the model's state
                                 alone (the physics features; no linear calibration) */
    double ambient_C;         /* the model's ambient temperature (21) */
    int select_pooled;        /* 1: save the algorithm of lowest pooled tip RMSE; 0
                                 (default): the lowest worst held-out-waveform tip RMSE
                                 among the algorithms without outlier frames (on every
                                 held-out waveform the largest frame error within
                                 SENSING_OUTLIER_RATIO x its RMSE), else among all */
    int select_max;           /* 1: save the algorithm of lowest worst held-out max frame
                                 tip error (the minimax choice, for control; overrides
                                 select_pooled) */
} sensing_train_options;

void sensing_train_defaults(sensing_train_options *o);

/* The default selection's outlier rule: a held-out waveform whose largest
 * frame tip error exceeds this many times its tip RMSE (issue 16's goal). */
#define SENSING_OUTLIER_RATIO 4.0

/* One line of the comparison table: `algorithm` tested on the recordings of
 * waveform `held_out` after training on all the others ("all" = mean over folds). */
typedef struct sensing_cv_row {
    sensing_algorithm algorithm;
    char held_out[64];
    sensing_scores scores;
} sensing_cv_row;

typedef struct sensing_model sensing_model;

/* Reads the recordings, runs leave-one-waveform-out cross-validation for every
 * selected algorithm (at least two waveforms are needed), picks the algorithm of
 * lowest worst-case tip RMSE over the held-out waveforms (o->select_pooled: of
 * lowest tip RMSE pooled over every held-out frame), refits it on all recordings
 * and returns the model. The table rows (per algorithm: one per held-out
 * waveform, then "all", pooled) are returned in *rows (caller frees), *n_rows.
 * Rows used: frames with finite features and every marker tracked; training
 * takes them at most at train_rate_hz, scoring takes all.
 * Outputs regressed (one multi-output fit): tip x, tip y, tip angle, and the
 * leading principal components (at most 6, 99.9 % of the variance, fitted on
 * the training rows of each fold) of the whole marker configuration
 * (x0, y0, x1, y1, ...), from which every marker's position is rebuilt for
 * RMSE_cfg; this keeps tree models small (one forest per output). */
sensing_model *sensing_train(const sensing_recording_ref *recordings, size_t n_recordings,
                             const sensing_train_options *o, sensing_cv_row **rows,
                             size_t *n_rows, core_error *err);

/* Writes the model folder `dir` (created): sensing_model.json (features,
 * targets, training recordings, scores, version, the regressor file name) and
 * the regressor (regressor.ubj for XGBoost models, regressor.json otherwise). */
int sensing_model_save(const sensing_model *m, const char *dir, core_error *err);
/* Loads a model folder, or the sensing_model.json inside one. */
sensing_model *sensing_model_load(const char *path, core_error *err);
void sensing_model_destroy(sensing_model *m);
sensing_algorithm sensing_model_algorithm(const sensing_model *m);

/* The voltage columns a model needs that `signals` lacks, as one comma
 * separated string in `missing` (empty when none). Returns their number. */
size_t sensing_model_missing_columns(const sensing_model *m, const sensing_table *signals,
                                     char *missing, size_t size);

/* Columns of a prediction row: frame, time_s, tip_x_mm, tip_y_mm,
 * tip_angle_deg, tip_sigma_mm, out_of_range. tip_sigma_mm is the 1-sigma
 * uncertainty of the tip: the ensemble's spread (forest trees, the k nearest
 * neighbours' targets) combined over x and y, never below the saved
 * algorithm's worst held-out tip RMSE (the only figure for ols, ridge and
 * boosting); the observer's: its state covariance carried to the tip and its
 * training tip RMSE, in quadrature. out_of_range is 1 when a feature (the
 * observer: the current or R_tot) lies beyond its training range by more than
 * 5 % of that range, or the row cannot be predicted (then the numbers are
 * NaN), else 0. */
enum { SENSING_PREDICTION_COLUMNS = 7 };

/* Predicts every frame of a signals table: n_frames rows of
 * SENSING_PREDICTION_COLUMNS in `rows` (caller frees). Refuses (status 2) a
 * table lacking a column the model's features need, naming the missing
 * columns. */
int sensing_model_predict(const sensing_model *m, const sensing_table *signals,
                          const char *source, double **rows, size_t *n_frames,
                          core_error *err);

/* For the pipeline (`smalab run`): loads the model at `model_path`, reads
 * `signals_csv` and writes `sensing_csv` (the prediction columns) atomically;
 * `flagged_share` (or NULL) gets the share of frames flagged out_of_range. */
int sensing_predict_file(const char *model_path, const char *signals_csv,
                         const char *sensing_csv, double *flagged_share, core_error *err);

/* The streaming predictor (`sensing predict MODEL --stream`): the features of
 * sensing_features_compute computed one sample at a time (identical values
 * for the same samples), keeping the last second of samples. `columns` names
 * the input columns (time_s, current_A and the model's voltages are needed,
 * others are ignored); a missing one fails with status 2 naming it. A hybrid
 * model's physics features and the observer step the actuator model sample by
 * sample (causal: each 25 ms step takes the current at its start), as the
 * batch does, so their rows equal sensing_model_predict's on the same samples. */
typedef struct sensing_stream sensing_stream;
sensing_stream *sensing_stream_create(const sensing_model *m, const char *const *columns,
                                      size_t n_columns, core_error *err);
/* One sample (`values` in the order of `columns`) -> one prediction row
 * (SENSING_PREDICTION_COLUMNS; frame = sample index). The tip is the batch's
 * (a forest's trees summed in float: 1e-7 relative); tip_sigma_mm has no
 * ensemble spread (one predictor call per sample), only the held-out floor. A NaN sample gives NaN
 * numbers with out_of_range 1 and returns 0; a time that does not increase is
 * refused (-1, the sample is not used). */
int sensing_stream_push(sensing_stream *s, const double *values, double *row, core_error *err);
void sensing_stream_destroy(sensing_stream *s);

/* A hybrid model's actuator (NULL for a plain regressor). */
const core_actuator *sensing_model_actuator(const sensing_model *m);

/* The comparison table as CSV: algorithm,held_out,tip_rmse_mm,tip_angle_rmse_deg,
 * config_rmse_mm,frames,tip_max_mm (atomic), and as aligned text on `out`. */
int sensing_cv_table_write(const char *path, const sensing_cv_row *rows, size_t n_rows,
                           core_error *err);
void sensing_cv_table_print(FILE *out, const sensing_cv_row *rows, size_t n_rows);
/* The largest ratio, over the held-out waveforms, of algorithm a's largest
 * frame tip error to its tip RMSE (NaN-safe: NaN is worst; -inf without rows). */
double sensing_cv_worst_ratio(const sensing_cv_row *rows, size_t n_rows, sensing_algorithm a);
/* The ranking behind model selection: per algorithm its pooled tip RMSE
 * (every held-out frame), its worst held-out waveform's, the largest
 * held-out frame error and the worst max / RMSE ratio, marking `selected`. */
void sensing_cv_ranking_print(FILE *out, const sensing_cv_row *rows, size_t n_rows,
                              sensing_algorithm selected);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_SENSING_H */
