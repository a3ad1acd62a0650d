/* internal.h — helpers shared by the sensing sources (not for other stages). */
#ifndef SMALAB_SENSING_INTERNAL_H
#define SMALAB_SENSING_INTERNAL_H

#include "sensing.h"

#include <stddef.h>
#include <xgboost/c_api.h>

struct cJSON;

/* The constants of the per-frame features (features.c), shared by the
 * streaming predictor (stream.c) so that both compute the same values. */
enum { SENSING_N_LAGS = 4 };
extern const double SENSING_LAGS_S[SENSING_N_LAGS]; /* look-backs of the lag features, s */
extern const double SENSING_MIN_CURRENT_A;     /* below: R = V/I undefined, A */
extern const double SENSING_ENERGY_TAU_S;      /* leak of the running energy, s */
extern const double SENSING_TREND_WINDOW_S;    /* current trend for "current change", s */
extern const double SENSING_TREND_DEADBAND_A;  /* its dead band, A */
extern const double SENSING_DERIVATIVE_WINDOW_S; /* dR_tot/dt window, s */

/* A JSON array of `n` numbers printed with 17 significant digits, so that
 * strtod reads back the identical doubles (cJSON's own printer stops at 15
 * when those are within an epsilon). Non-finite values become null. */
struct cJSON *sensing_json_numbers(const double *v, size_t n);

/* A recording's measured outputs, OUT/signals.csv and OUT/markers.csv, read
 * together (training, the observer and the length theory each need both);
 * the paths are kept for messages. Nothing to free after a failure. */
typedef struct sensing_measured {
    char signals_path[4200], markers_path[4200];
    sensing_table signals;
    sensing_targets targets;
} sensing_measured;
int sensing_measured_read(const char *out_dir, sensing_measured *m, core_error *err);
void sensing_measured_free(sensing_measured *m);

/* A regressor's fitted state (regressor.c, regressor_trees.c). */
struct sensing_regressor {
    sensing_regressor_params p;
    size_t n_features, n_outputs;
    int fitted;
    /* feature standardisation (ols, ridge, knn) */
    double *x_mean, *x_scale;
    /* ols / ridge: terms are standardised again; coef is (1 + n_terms) x n_outputs */
    size_t n_terms;
    double *t_mean, *t_scale, *coef;
    /* knn: the standardised training rows and their outputs */
    size_t n_train;
    double *z_train, *y_train;
    /* trees: outputs are standardised before fitting */
    BoosterHandle booster;
    double *y_mean, *y_scale;
};

/* Column means and standard deviations of an n x p matrix (scale 1 for a
 * constant column). */
void sensing_column_moments(const double *A, size_t n, size_t p, double *mean, double *scale);

/* JSON helpers of the regressor files: a non-negative count, an array of n
 * numbers (allocated), with errors naming `path` and the key. */
int sensing_json_size(const struct cJSON *root, const char *key, size_t *out, const char *path,
                      core_error *err);
int sensing_json_read_numbers(const struct cJSON *obj, const char *key, size_t n, double **out,
                              const char *path, core_error *err);

/* The XGBoost models (regressor_trees.c): fit (outputs standardised), predict
 * with the forest's tree spread in S (NULL: none), save/load as UBJ. */
int sensing_trees_fit(sensing_regressor *r, const double *X, size_t n, const double *Y,
                      core_error *err);
int sensing_trees_predict(const sensing_regressor *r, const double *X, size_t n, double *Y,
                          double *S, core_error *err);
int sensing_trees_save(const sensing_regressor *r, const char *path, core_error *err);
int sensing_trees_load(sensing_regressor *r, const char *path, core_error *err);

#endif
