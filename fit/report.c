/* report.c — what a fit found, as fit.json, fit_cv.csv and text. */
#include "fit.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>

static cJSON *scores_json(const fit_scores *s)
{
    cJSON *o = cJSON_CreateObject();
    core_json_add_number(o, "config_rmse_mm", s->config_rmse_mm);
    core_json_add_number(o, "ee_rmse_mm", s->ee_rmse_mm);
    core_json_add_number(o, "strain_rmse", s->strain_rmse);
    cJSON_AddNumberToObject(o, "frames_scored", (double)s->frames_scored);
    return o;
}

static cJSON *param_json(const fit_result *res, size_t i)
{
    const fit_param *p = &res->params[i];
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", p->def->name);
    if (p->def->key)
        cJSON_AddStringToObject(o, "key", p->def->key);
    cJSON_AddStringToObject(o, "unit", p->def->unit);
    core_json_add_number(o, "value", res->value[i]);
    core_json_add_number(o, "start", p->start);
    core_json_add_number(o, "lower_bound", p->lo);
    core_json_add_number(o, "upper_bound", p->hi);
    core_json_add_number(o, "std_error", res->std_error[i]);
    core_json_add_number(o, "std_error_statistical", res->std_error_stat[i]);
    core_json_add_number(o, "std_error_calibration", res->std_error_calib[i]);
    core_json_add_number(o, "ci95_low", res->ci_lo[i]);
    core_json_add_number(o, "ci95_high", res->ci_hi[i]);
    cJSON_AddBoolToObject(o, "determined", res->determined[i]);
    if (!res->determined[i])
        cJSON_AddStringToObject(o, "why_not", res->why_not[i]);
    return o;
}

int fit_write_json(const char *path, const fit_result *res, const char *const *recordings,
                   size_t n_recordings, const fit_score_row *rows, size_t n_rows, core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddBoolToObject(root, "converged", res->converged);
    cJSON_AddStringToObject(root, "reason", res->reason);
    cJSON_AddStringToObject(root, "optimiser", "GSL gsl_multifit_nlinear, trust region "
                            "Levenberg-Marquardt, logistic bounds, forward-difference Jacobian");
    cJSON *recs = cJSON_AddArrayToObject(root, "recordings");
    for (size_t i = 0; i < n_recordings; i++)
        cJSON_AddItemToArray(recs, cJSON_CreateString(recordings[i]));
    cJSON *ps = cJSON_AddArrayToObject(root, "parameters");
    for (size_t i = 0; i < res->n_params; i++)
        cJSON_AddItemToArray(ps, param_json(res, i));
    cJSON *corr = cJSON_AddArrayToObject(root, "correlation");
    for (size_t i = 0; i < res->n_params; i++) {
        cJSON *row = cJSON_CreateArray();
        for (size_t j = 0; j < res->n_params; j++)
            cJSON_AddItemToArray(row, isfinite(res->corr[i][j]) ? cJSON_CreateNumber(res->corr[i][j])
                                                                : cJSON_CreateNull());
        cJSON_AddItemToArray(corr, row);
    }
    core_json_add_number(root, "cost_start", res->cost_start);
    core_json_add_number(root, "cost", res->cost);
    cJSON_AddNumberToObject(root, "residuals", (double)res->n_residuals);
    core_json_add_number(root, "residual_autocorrelation", res->autocorr);
    core_json_add_number(root, "variance_inflation", res->variance_inflation);
    cJSON_AddStringToObject(root, "covariance", "block sandwich (J^T J)^-1 (sum_b g_b g_b^T) "
                            "(J^T J)^-1 over blocks of whole frames, g_b = J_b^T r_b");
    cJSON_AddNumberToObject(root, "block_frames", (double)res->block_frames);
    cJSON_AddNumberToObject(root, "blocks", (double)res->n_blocks);
    core_json_add_number(root, "calibration_sigma", res->calib_sigma);
    cJSON_AddNumberToObject(root, "iterations", res->iterations);
    cJSON_AddNumberToObject(root, "evaluations", res->evaluations);
    core_json_add_number(root, "wall_s", res->wall_s);
    cJSON *sc = cJSON_AddArrayToObject(root, "scores");
    for (size_t i = 0; i < n_rows; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "recording", rows[i].recording);
        cJSON_AddStringToObject(o, "role", rows[i].role);
        cJSON_AddItemToObject(o, "nominal", scores_json(&rows[i].nominal));
        cJSON_AddItemToObject(o, "fitted", scores_json(&rows[i].fitted));
        cJSON_AddItemToArray(sc, o);
    }
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}

int fit_write_scores_csv(const char *path, const fit_score_row *rows, size_t n, core_error *err)
{
    static const char *const cols[] = {"recording", "role", "nominal_config_rmse_mm",
                                       "nominal_ee_rmse_mm", "fitted_config_rmse_mm",
                                       "fitted_ee_rmse_mm", "nominal_strain_rmse",
                                       "fitted_strain_rmse"};
    core_csv_writer w;
    if (core_csv_open(&w, path, cols, 8, err))
        return -1;
    for (size_t i = 0; i < n; i++) {
        core_csv_text(&w, rows[i].recording);
        core_csv_text(&w, rows[i].role);
        core_csv_number(&w, rows[i].nominal.config_rmse_mm);
        core_csv_number(&w, rows[i].nominal.ee_rmse_mm);
        core_csv_number(&w, rows[i].fitted.config_rmse_mm);
        core_csv_number(&w, rows[i].fitted.ee_rmse_mm);
        core_csv_number(&w, rows[i].nominal.strain_rmse);
        core_csv_number(&w, rows[i].fitted.strain_rmse);
        if (core_csv_end_row(&w, err))
            return core_csv_abort(&w), -1;
    }
    return core_csv_close(&w, err);
}

void fit_print_result(FILE *fp, const fit_result *res)
{
    fprintf(fp, "fit %s: %s; cost %.6g -> %.6g, %d iterations, %d simulations, %.2f s\n",
            res->converged ? "converged" : "NOT converged", res->reason, res->cost_start,
            res->cost, res->iterations, res->evaluations, res->wall_s);
    fprintf(fp, "%-18s %12s %12s %12s %25s  %s\n", "parameter", "start", "value", "std error",
            "95 % interval", "determined");
    for (size_t i = 0; i < res->n_params; i++) {
        const fit_param *p = &res->params[i];
        char ci[64];
        snprintf(ci, sizeof ci, "[%.5g, %.5g]", res->ci_lo[i], res->ci_hi[i]);
        fprintf(fp, "%-18s %12.6g %12.6g %12.3g %25s  %s%s\n", p->def->name, p->start,
                res->value[i], res->std_error[i], ci, res->determined[i] ? "yes" : "NO: ",
                res->determined[i] ? "" : res->why_not[i]);
    }
    fprintf(fp, "(covariance: block sandwich over %zu blocks of %zu frames, up to %.3g x the "
            "variance independent residuals would give, lag-1 autocorrelation %.3f; plus the "
            "calibration's %.2g relative scale and %.2g rad angle error)\n",
            res->n_blocks, res->block_frames, res->variance_inflation, res->autocorr,
            res->calib_sigma, res->calib_sigma);
}

void fit_print_scores(FILE *fp, const fit_score_row *rows, size_t n)
{
    fprintf(fp, "%-28s %-9s %14s %14s %14s %14s\n", "recording", "role", "nominal cfg mm",
            "nominal EE mm", "fitted cfg mm", "fitted EE mm");
    for (size_t i = 0; i < n; i++) {
        const fit_score_row *r = &rows[i];
        if (isfinite(r->nominal.strain_rmse) || isfinite(r->fitted.strain_rmse))
            fprintf(fp, "%-28s %-9s %14s %14.4g %14s %14.4g  (strain RMSE)\n", r->recording, r->role,
                    "", r->nominal.strain_rmse, "", r->fitted.strain_rmse);
        else
            fprintf(fp, "%-28s %-9s %14.4g %14.4g %14.4g %14.4g\n", r->recording, r->role,
                    r->nominal.config_rmse_mm, r->nominal.ee_rmse_mm, r->fitted.config_rmse_mm,
                    r->fitted.ee_rmse_mm);
    }
}
