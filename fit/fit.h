/* fit.h — identification of an actuator's parameters from its recordings
 * (`smalab fit`, docs/fit.md).
 *
 * A fit minimises the weighted squared distance between the model, driven
 * by each recording's synced current exactly as `smalab run` drives it
 * (fit_predict), and what was tracked: every marker of every modelled frame
 * in the beam frame, weighted by the tracker's `quality` (a beam), or the
 * tracked wire strain (a linear actuator). The optimiser is GSL's
 * trust-region Levenberg-Marquardt (gsl_multifit_nlinear) on bounded
 * parameters through a logistic transform; the Jacobian is by forward
 * differences whose simulations run in parallel threads. Intervals come from
 * the Jacobian at the optimum as a block sandwich over whole frames, so
 * that the residuals' correlation across markers and time is counted.
 *
 * Memory: every struct owns its arrays; free with the matching _free.
 */
#ifndef SMALAB_FIT_H
#define SMALAB_FIT_H

#include "core.h"
#include "model.h"

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* The model at a recording's frames (what `smalab run` computes)           */
/* ------------------------------------------------------------------------ */

/* One recording's measured frames (arrays borrowed from the caller). */
typedef struct fit_frames {
    size_t n_frames, n_markers;
    const double *time_s;      /* per frame, from the sync zero, s (NaN: not synced) */
    const double *current_A;   /* per frame, the log over the exposure, A (NaN: outside) */
    const double *x_mm, *y_mm; /* tracked, beam frame, n_frames x n_markers (NaN: missing) */
    size_t rest_end;           /* the rest frame lies before this frame (one past the
                                  tracker's still rest window); 0: no bound */
} fit_frames;

/* The model's samples: one per frame with a time and a current. */
typedef struct fit_prediction {
    size_t n_samples;
    size_t *frame_of_sample;        /* their frame indices */
    size_t rest_frame;              /* last complete frame before the sync zero (and before
                                       rest_end), else the first complete one; (size_t)-1: none */
    double moment_fab_Nm;           /* unimorph: M_fab fitted to the rest frame */
    model_unimorph_result *beam;    /* beam actuators (else NULL) */
    model_linear_result *linear;    /* linear actuator (else NULL) */
} fit_prediction;

/* The rest frame fit_predict uses. */
size_t fit_rest_frame(const fit_frames *f);

/* Runs actuator `a`'s model (linear, unimorph or series, by a->type) at the
 * frames of `f` with room temperature `ambient_C`: the drive is the synced
 * current at the frames, the unimorph's M_fab is fitted to the rest frame
 * after a 5 s pre-roll, and the simulation starts 5 s before the first
 * frame. Pure: no shared state, safe to call from several threads. */
int fit_predict(const core_actuator *a, double ambient_C, const fit_frames *f,
                fit_prediction *p, core_error *err);
void fit_prediction_free(fit_prediction *p);

/* The prediction at every frame of `f` (NaN where not modelled): x_mm/y_mm
 * n_frames x n_markers for a beam (may be NULL), strain n_frames for a
 * linear actuator (may be NULL). */
void fit_prediction_frames(const fit_prediction *p, const fit_frames *f, double *x_mm,
                           double *y_mm, double *strain);

/* A linear wire's tracked strain per frame: the end markers' distance,
 * anchored at the model's strain in the last usable frame before the sync
 * zero (the video measures length changes; the absolute length is the
 * model's l0). NaN where not measured. */
void fit_measured_strain(const fit_frames *f, const double *model_strain, double wire_length_mm,
                         double *measured);

/* ------------------------------------------------------------------------ */
/* A recording, as the fit reads it                                         */
/* ------------------------------------------------------------------------ */

typedef struct fit_recording {
    char name[256];            /* recording.yaml's name */
    core_actuator actuator;    /* its actuator.yaml (owned copy) */
    double ambient_C;          /* recording.yaml's ambient_C */
    size_t n_frames, n_markers;
    double *time_s, *current_A;/* per frame (signals.csv) */
    double *x_mm, *y_mm;       /* n_frames x n_markers (markers.csv) */
    double *quality_px;        /* n_frames x n_markers, 1-sigma centroid uncertainty (NaN: none) */
    double calib_sigma;        /* 1-sigma relative error of the image scale, and of the beam
                                  axis angle (rad): the AprilTag corners' error, 0.05 px
                                  (50 px / edge)^2, over the tag's edge in px
                                  (calibration.json; 0.001 without a tag) */
} fit_recording;

/* Reads OUT/markers.csv and OUT/signals.csv (written by `smalab track`/`sync`
 * or `run`) for recording `rec`. A file that does not parse: status 1
 * naming it and the line. */
int fit_recording_load(fit_recording *r, const core_recording *rec, const char *out_dir,
                       core_error *err);
void fit_recording_free(fit_recording *r);
/* The frames view of a recording (borrows its arrays). */
fit_frames fit_recording_frames(const fit_recording *r);

/* ------------------------------------------------------------------------ */
/* Parameters                                                               */
/* ------------------------------------------------------------------------ */

/* A fittable parameter: its name (as -p takes it), the actuator.yaml key it
 * sets (NULL for ambient_C and the A shift, which are not one key), its
 * unit, the default bounds, the physical range a bound must lie in, and a
 * line saying what it is. */
typedef struct fit_param_def {
    const char *name;
    const char *key;
    const char *unit;
    double lo, hi;           /* default bounds, in `unit` */
    double phys_lo, phys_hi; /* a bound outside this range is refused */
    const char *what;
} fit_param_def;

/* The parameters, NULL-name terminated. */
const fit_param_def *fit_param_defs(void);
const fit_param_def *fit_param_find(const char *name);
/* The default set, comma separated, for an actuator type. */
const char *fit_default_params(core_actuator_type type);

/* A chosen parameter with its bounds and start. */
typedef struct fit_param {
    const fit_param_def *def;
    double lo, hi;           /* bounds, `def->unit` */
    double start;            /* the nominal value (from the actuator and recording) */
} fit_param;

/* The parameter's value in actuator `a` (ambient_C: `ambient_C`). */
double fit_param_get(const fit_param_def *d, const core_actuator *a, double ambient_C);
/* Sets it into `a` / `*ambient_C`; -1 with `err` (status 2) when refused. */
int fit_param_set(const fit_param_def *d, core_actuator *a, double *ambient_C, double value,
                  core_error *err);

/* Parses "-p" text: "NAME,NAME[=LO:HI],..." (bounds in the unit). Unknown
 * name, a bound outside the physical range, LO >= HI, or a start (the
 * nominal from `a`) outside the bounds: status 2 naming it. */
int fit_params_parse(const char *text, const core_actuator *a, double ambient_C,
                     fit_param *out, size_t *n_out, size_t max, core_error *err);

/* ------------------------------------------------------------------------ */
/* The fit                                                                  */
/* ------------------------------------------------------------------------ */

#define FIT_MAX_PARAMS 12

typedef struct fit_options {
    int max_iterations;  /* trust-region iterations (default 40) */
    int threads;         /* simulations at once (default 2, the machine's cores) */
    double xtol, gtol;   /* GSL's convergence tests (defaults 1e-6, 1e-8) */
    int progress;        /* 1: one line per iteration on stderr */
} fit_options;

void fit_options_default(fit_options *o);

/* Scores of one recording under one actuator (score/'s definitions). */
typedef struct fit_scores {
    double config_rmse_mm;    /* mean configuration RMSE (beam; NaN for linear) */
    double ee_rmse_mm;        /* end-effector RMSE (beam) */
    double strain_rmse;       /* strain RMSE (linear; NaN for beam) */
    size_t frames_scored;
} fit_scores;

typedef struct fit_result {
    size_t n_params;
    fit_param params[FIT_MAX_PARAMS];
    double value[FIT_MAX_PARAMS];      /* at the optimum, unit */
    double std_error[FIT_MAX_PARAMS];  /* unit; NaN when J^T J is singular */
    double ci_lo[FIT_MAX_PARAMS], ci_hi[FIT_MAX_PARAMS]; /* 95 % */
    double corr[FIT_MAX_PARAMS][FIT_MAX_PARAMS]; /* of the statistical (block-sandwich) part: what
                                          the data separate; the calibration's common bias
                                          would correlate everything it moves */
    int determined[FIT_MAX_PARAMS];    /* 0: interval wider than the bounds, |corr| > 0.95
                                          with another, or no finite error */
    char why_not[FIT_MAX_PARAMS][160]; /* why not determined ("" when it is) */
    int converged;                     /* 1: GSL's tests passed within the iteration limit */
    char reason[256];                  /* how it stopped */
    double cost_start, cost;           /* 1/2 sum of squared weighted residuals */
    size_t n_residuals;
    double autocorr;                   /* lag-1 autocorrelation of the residuals in time */
    size_t block_frames, n_blocks;     /* the sandwich's blocks: L whole frames each */
    double variance_inflation;         /* largest ratio of a block-sandwich variance to the
                                          independent-residuals one, s^2 (J^T J)^-1 */
    double calib_sigma;                /* the calibration error propagated (largest of the
                                          recordings'), relative scale and angle in rad */
    double std_error_stat[FIT_MAX_PARAMS]; /* the block-sandwich part alone */
    double std_error_calib[FIT_MAX_PARAMS];/* the calibration part alone: how far the scale's and
                                          the axis angle's 1-sigma errors move the optimum */
    int iterations, evaluations;       /* trust-region iterations; model evaluations of
                                          all recordings (residuals and Jacobian columns) */
    double wall_s;
} fit_result;

/* Fits parameters `params` (n) to the recordings `recs` (all of one
 * actuator type; each keeps its own actuator file's other values). Returns
 * 0 (converged or not: see res->converged), or -1 with `err` when the model
 * fails at the start point. */
int fit_run(const fit_recording *const *recs, size_t n_recs, const fit_param *params, size_t n,
            const fit_options *o, fit_result *res, core_error *err);

/* Recording `r` scored with its actuator changed to `values` (NULL: as
 * loaded, the nominal). */
int fit_score(const fit_recording *r, const fit_param *params, size_t n, const double *values,
              fit_scores *out, core_error *err);

/* `a` (with `ambient`) with the fitted values set. */
int fit_apply(const fit_param *params, size_t n, const double *values, core_actuator *a,
              double *ambient_C, core_error *err);

/* ------------------------------------------------------------------------ */
/* Outputs                                                                  */
/* ------------------------------------------------------------------------ */

/* `path`: the text of `source_yaml` with each of keys[0..n) (dotted, as
 * core_actuator_set_number takes them) given values[i] (file units):
 * replaced where the file gives it, else added to its mapping, and a first
 * comment line `comment`. Atomic. */
int fit_write_actuator_yaml_keys(const char *source_yaml, const char *path, const char *const *keys,
                                 const double *values, size_t n, const char *comment,
                                 core_error *err);

/* OUT/actuator.yaml for a fit: `source_yaml` (the first recording's
 * actuator file, loaded as `a`) with the fitted values (the A shift as
 * sma.A_s_C, A_f_C, A_pk_C; ambient_C is a recording value, named in the
 * comment only). */
int fit_write_actuator_yaml(const char *source_yaml, const core_actuator *a, const fit_result *res,
                            const char *path, const char *comment, core_error *err);

/* A copy of r's actuator (and room) with `values` set (NULL: as loaded). */
int fit_actuator_at(const fit_recording *r, const fit_param *params, size_t n,
                    const double *values, core_actuator *a, double *ambient_C, core_error *err);

/* The model at every frame of r under `values` (params[i] = values[i];
 * NULL: the nominal): a beam's x_mm/y_mm (n_frames x n_markers), or a
 * linear actuator's strain and the tracked strain anchored on it
 * (n_frames each); NaN where not modelled. */
int fit_model_frames(const fit_recording *r, const fit_param *params, size_t n,
                     const double *values, double *x_mm, double *y_mm, double *strain,
                     double *measured_strain, core_error *err);

/* One row of the scores table: a recording under the nominal and the
 * fitted actuator. role: "fitted" (in the fit), "holdout" (--holdout,
 * never fitted on), "left_out" (leave-one-recording-out: fitted on the
 * others). */
typedef struct fit_score_row {
    char recording[256];
    char role[16];
    fit_scores nominal, fitted;
} fit_score_row;

/* OUT/fit.json (atomic): every parameter (value, unit, bounds, start,
 * standard error, 95 % interval, determined + why not), the correlation
 * matrix, converged, reason, cost, iterations, evaluations, wall time, the
 * recordings fitted and the score rows. */
int fit_write_json(const char *path, const fit_result *res, const char *const *recordings,
                   size_t n_recordings, const fit_score_row *rows, size_t n_rows, core_error *err);

/* OUT/fit_cv.csv (atomic): recording,role,nominal_config_rmse_mm,
 * nominal_ee_rmse_mm,fitted_config_rmse_mm,fitted_ee_rmse_mm,
 * nominal_strain_rmse,fitted_strain_rmse. */
int fit_write_scores_csv(const char *path, const fit_score_row *rows, size_t n, core_error *err);

/* The parameters and the scores table as text (stdout). */
void fit_print_result(FILE *fp, const fit_result *res);
void fit_print_scores(FILE *fp, const fit_score_row *rows, size_t n);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_FIT_H */
