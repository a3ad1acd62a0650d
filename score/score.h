/* score.h — how far the model is from the measurement, in numbers.
 *
 * Two kinds of actuator are scored (definitions: model-equations.md §2.16,
 * docs/scores.md):
 *
 *   beam (unimorph, series): per frame the configuration RMSE over markers
 *   and the end-effector error (distance between the tracked tip marker and
 *   the model at the same arc length); per marker the RMSE over frames; the
 *   summaries mean configuration RMSE and end-effector RMSE.
 *
 *   linear: per frame the strain error (measured minus model) and the strain
 *   RMSE (3.47).
 *
 * Inputs are plain arrays. Marker arrays use the layout of core_marker_table:
 * entry (frame f, marker j) at index f * n_markers + j, in mm, beam frame,
 * NaN where missing. A value is scored only where both the tracked and the
 * model value are finite; everything else is skipped, never turned into a
 * silent NaN summary (a summary with nothing to average is NaN and written
 * as JSON null, and `frames_scored` says so).
 *
 * Memory: score_result_create* return a result owned by the caller, released
 * with score_result_destroy. Input arrays are only read during the call.
 */
#ifndef SMALAB_SCORE_H
#define SMALAB_SCORE_H

#include <stddef.h>

#include "core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum score_kind {
    SCORE_BEAM = 0,  /* marker configurations (unimorph, series) */
    SCORE_STRAIN = 1 /* wire strain (linear actuator) */
} score_kind;

/* The chapter-2 static comparison (Table 2.2), computed by the static beam
 * model (model_static_compare) and recorded here so that it lands in
 * scores.json. The seed calls the numbers "MSE" but prints them in mm; the
 * per-marker RMS distance is the likely reading, the mean distance is kept
 * beside it. NaN fields are written as null. */
typedef struct score_static {
    int present;             /* 0: no static comparison ran ("static": null) */
    double length_mm;        /* beam length of the comparison, mm */
    double moment_fab_Nm;    /* fitted fabrication moment (2.26), N m */
    double initial_rms_mm;   /* rest frame vs the fitted initial bend: sqrt(mean |d|^2), mm */
    double initial_mean_mm;  /* the same, mean |d|, mm */
    double initial_percent;  /* initial_rms_mm / length_mm x 100 */
    double deformed_rms_mm;  /* maximum deformation vs the static model: sqrt(mean |d|^2), mm */
    double deformed_mean_mm; /* the same, mean |d|, mm */
    double deformed_percent; /* deformed_rms_mm / length_mm x 100 */
    size_t initial_markers, deformed_markers; /* markers compared */
} score_static;

typedef struct score_result {
    score_kind kind;
    size_t n_frames;
    size_t n_markers;            /* 0 for SCORE_STRAIN */
    double *time_s;              /* per frame, copied from the input, s */

    /* SCORE_BEAM (NULL for SCORE_STRAIN) */
    double *config_rmse_mm;        /* per frame: sqrt(mean_j |r_exp,j - r_model,j|^2) over the
                                      markers present in both, mm; NaN when none is */
    double *end_effector_error_mm; /* per frame: |r_exp,tip - r_model,tip|, mm; NaN when either
                                      tip value is missing. The tip is marker n_markers-1. */
    double *marker_rmse_mm;        /* per marker: sqrt(mean_k |r_exp,j - r_model,j|^2) over the
                                      frames where marker j is present in both, mm */
    double config_rmse_mm_mean;    /* mean of config_rmse_mm over the scored frames, mm */
    double end_effector_rmse_mm;   /* sqrt(mean_k EEE_k^2) over the frames with a tip, mm */
    size_t end_effector_frames;    /* frames with a finite end-effector error */

    /* SCORE_STRAIN (NULL / NaN for SCORE_BEAM) */
    double *strain_error;          /* per frame: eps_exp - eps_model (dimensionless); NaN when
                                      either is missing */
    double strain_rmse;            /* (3.47) over the scored frames (dimensionless) */
    double strain_rmse_mm;         /* strain_rmse x wire length (Table 3.4), mm; NaN when the
                                      wire length was not given */

    /* Frames that entered the summaries: beam, frames with at least one
     * marker present in both tracking and model; strain, frames with both
     * strains. */
    size_t frames_scored;

    score_static static_scores;    /* recorded with score_result_set_static */
} score_result;

/* Scores marker configurations. `time_s` has n_frames entries; the four
 * position arrays have n_frames * n_markers entries (layout above). Returns
 * NULL with `err` set on n_markers == 0 or allocation failure. */
score_result *score_result_create_beam(size_t n_frames, size_t n_markers, const double *time_s,
                                       const double *tracked_x_mm, const double *tracked_y_mm,
                                       const double *model_x_mm, const double *model_y_mm,
                                       core_error *err);

/* Scores a linear actuator's strain. `wire_length_mm` (> 0) scales the RMSE
 * to a length as Table 3.4 does; pass 0 (or NaN) to leave it out. */
score_result *score_result_create_strain(size_t n_frames, const double *time_s,
                                         const double *measured_strain,
                                         const double *model_strain, double wire_length_mm,
                                         core_error *err);

/* The frame of maximum deformation (Fig. 2.7–2.10, 3.10, Table 2.2): the
 * frame whose tip marker (n_markers-1) lies farthest from the tip in the
 * first frame that has one. Arrays as for score_result_create_beam (tracked
 * positions). Returns (size_t)-1 when no two frames have a tip. */
size_t score_max_deformation_frame(size_t n_frames, size_t n_markers, const double *x_mm,
                                   const double *y_mm);

/* Records the static comparison (copied). */
void score_result_set_static(score_result *r, const score_static *s);

void score_result_destroy(score_result *r);

/* Writes errors.csv atomically: `frame,time_s,config_rmse_mm,end_effector_error_mm`
 * (beam) or `frame,time_s,strain_error` (strain), one row per input frame,
 * NaN where not scored. */
int score_write_errors_csv(const score_result *r, const char *path, core_error *err);

/* Writes scores.json atomically. Beam: `marker_rmse_mm` (list),
 * `config_rmse_mm_mean`, `end_effector_rmse_mm`, `end_effector_frames`;
 * strain: `strain_rmse`, `strain_rmse_mm`; both: `kind` ("beam"/"strain"),
 * `frames`, `frames_scored`, `static` ({length_mm, initial_mse_mm,
 * deformed_mse_mm} or null). Missing numbers are null. */
int score_write_json(const score_result *r, const char *path, core_error *err);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_SCORE_H */
