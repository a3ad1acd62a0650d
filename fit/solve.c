/* solve.c — the least-squares driver: GSL's trust-region Levenberg-
 * Marquardt (gsl_multifit_nlinear) over the logistic transform of the
 * bounded parameters, a forward-difference Jacobian whose columns (one
 * simulation per recording each) run in parallel, then the covariance from
 * the Jacobian at the optimum. GSL rather than NLopt: least squares gives
 * the Jacobian that the intervals need anyway, and LM converges in a few
 * iterations on smooth model residuals where a derivative-free search
 * needs hundreds of simulations. */
#include "fit_internal.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define FD_STEP_U 2e-3 /* forward-difference step in the transformed parameter */

void fit_options_default(fit_options *o)
{
    o->max_iterations = 40;
    o->threads = 2;
    o->xtol = 1e-6;
    o->gtol = 1e-8;
    o->progress = 0;
}

typedef struct problem {
    const fit_recording *const *recs;
    size_t n_recs;
    const fit_param *params;
    size_t n;
    fit_layout *layouts;
    size_t *offset; /* first residual of each recording */
    size_t n_res;
    int threads;
    int evaluations;
    int failed;     /* simulations that failed in the last batch */
    double cache_u[FIT_MAX_PARAMS]; /* the last point f_cb evaluated, and its residuals: */
    double *cache_f;                /* GSL asks for J where it last asked for f */
    int cached;
} problem;

/* x = lo + (hi - lo) / (1 + exp(-u)), and its derivative. */
static double to_x(const fit_param *p, double u)
{
    return p->lo + (p->hi - p->lo) / (1.0 + exp(-u));
}

static double dx_du(const fit_param *p, double u)
{
    double x = to_x(p, u);
    return (x - p->lo) * (p->hi - x) / (p->hi - p->lo);
}

static double to_u(const fit_param *p, double x)
{
    return log((x - p->lo) / (p->hi - x));
}

/* Residuals of every recording at n_sets parameter sets (values: n_sets x n),
 * into out (n_sets x n_res), all in one parallel batch. */
static void evaluate(problem *pb, const double *values, size_t n_sets, double *out)
{
    size_t n_jobs = n_sets * pb->n_recs;
    fit_job *jobs = calloc(n_jobs, sizeof *jobs);
    if (!jobs) {
        for (size_t i = 0; i < n_sets * pb->n_res; i++)
            out[i] = 1e3;
        pb->failed = 1;
        return;
    }
    for (size_t s = 0; s < n_sets; s++)
        for (size_t r = 0; r < pb->n_recs; r++)
            jobs[s * pb->n_recs + r] = (fit_job){pb->recs[r], &pb->layouts[r], pb->params, pb->n,
                                                 values + s * pb->n,
                                                 out + s * pb->n_res + pb->offset[r], 0};
    fit_run_jobs(jobs, n_jobs, pb->threads);
    pb->failed = 0;
    for (size_t i = 0; i < n_jobs; i++)
        pb->failed += jobs[i].failed;
    pb->evaluations += (int)n_jobs;
    free(jobs);
}

static void values_of(const problem *pb, const gsl_vector *u, double *x)
{
    for (size_t i = 0; i < pb->n; i++)
        x[i] = to_x(&pb->params[i], gsl_vector_get(u, i));
}

static int f_cb(const gsl_vector *u, void *data, gsl_vector *f)
{
    problem *pb = data;
    double x[FIT_MAX_PARAMS] = {0};
    values_of(pb, u, x);
    evaluate(pb, x, 1, f->data); /* f is contiguous: GSL allocates it */
    pb->cached = pb->cache_f != NULL;
    for (size_t i = 0; pb->cached && i < pb->n; i++)
        pb->cache_u[i] = gsl_vector_get(u, i);
    if (pb->cached)
        memcpy(pb->cache_f, f->data, pb->n_res * sizeof *pb->cache_f);
    return GSL_SUCCESS;
}

static int df_cb(const gsl_vector *u, void *data, gsl_matrix *J)
{
    problem *pb = data;
    size_t n = pb->n, m = pb->n_res;
    double *sets = malloc(n * n * sizeof *sets);
    double *cols = malloc(n * m * sizeof *cols);
    double *base = malloc(m * sizeof *base);
    if (!sets || !cols || !base) {
        free(sets), free(cols), free(base);
        return GSL_ENOMEM;
    }
    double x[FIT_MAX_PARAMS] = {0};
    values_of(pb, u, x);
    int same = pb->cached;
    for (size_t i = 0; same && i < n; i++)
        same = pb->cache_u[i] == gsl_vector_get(u, i);
    if (same)
        memcpy(base, pb->cache_f, m * sizeof *base);
    else
        evaluate(pb, x, 1, base);
    for (size_t j = 0; j < n; j++) {
        for (size_t i = 0; i < n; i++)
            sets[j * n + i] = x[i];
        sets[j * n + j] = to_x(&pb->params[j], gsl_vector_get(u, j) + FD_STEP_U);
    }
    evaluate(pb, sets, n, cols);
    for (size_t j = 0; j < n; j++)
        for (size_t i = 0; i < m; i++)
            gsl_matrix_set(J, i, j, (cols[j * m + i] - base[i]) / FD_STEP_U);
    free(sets), free(cols), free(base);
    return GSL_SUCCESS;
}

static void on_iteration(const size_t iter, void *data, const gsl_multifit_nlinear_workspace *w)
{
    const problem *pb = data;
    double chi = gsl_blas_dnrm2(gsl_multifit_nlinear_residual(w));
    fprintf(stderr, "fit: iteration %zu: cost %.6g,", iter, 0.5 * chi * chi);
    const gsl_vector *u = gsl_multifit_nlinear_position(w);
    for (size_t i = 0; i < pb->n; i++)
        fprintf(stderr, " %s %.6g", pb->params[i].def->name, to_x(&pb->params[i], gsl_vector_get(u, i)));
    fprintf(stderr, "\n");
}

/* Lag-1 autocorrelation of the residuals along time (same marker
 * coordinate, consecutive modelled frames), pooled over the recordings. */
static double autocorrelation(const problem *pb, const double *f)
{
    double num = 0, den = 0;
    for (size_t r = 0; r < pb->n_recs; r++) {
        const fit_layout *L = &pb->layouts[r];
        const double *e = f + pb->offset[r];
        for (size_t i = 0; i < L->n; i++) {
            if (L->weight[i] == 0)
                continue;
            den += e[i] * e[i];
            size_t next = i + L->per_sample;
            if (next < L->n && L->weight[next] != 0)
                num += e[i] * e[next];
        }
    }
    return den > 0 ? num / den : 0;
}

/* How the calibration's errors move the optimum, added to S: a scale
 * error s of the tracked positions (about the clamp) and a turn a of the
 * beam frame change the residuals by d_s = -w (x, y) and d_a = -w (-y, x)
 * per marker; to first order the optimum moves by -(J^T J)^-1 J^T d. The
 * recordings are taken as one rig with one calibration error (a common
 * bias, the conservative reading). A linear wire's tracked strain moves
 * with the scale by its span change over l0 (and not with the angle). */
static void calibration_covariance(const problem *pb, const gsl_matrix *Jx, const gsl_matrix *cov,
                                   fit_result *res, double S[FIT_MAX_PARAMS][FIT_MAX_PARAMS])
{
    size_t n = pb->n;
    double js[FIT_MAX_PARAMS] = {0}, ja[FIT_MAX_PARAMS] = {0}, sigma = 0;
    for (size_t r = 0; r < pb->n_recs; r++) {
        const fit_layout *L = &pb->layouts[r];
        const fit_recording *rec = pb->recs[r];
        sigma = fmax(sigma, rec->calib_sigma);
        size_t nm = rec->n_markers;
        for (size_t i = 0; i < L->n; i++) {
            if (L->weight[i] == 0)
                continue;
            double ds, da = 0;
            if (L->is_linear) {
                ds = L->weight[i] * L->dstrain_ds[i];
            } else {
                size_t k = L->frame[i / L->per_sample], m = k * nm + (i % L->per_sample) / 2;
                double x = rec->x_mm[m], y = rec->y_mm[m];
                ds = -L->weight[i] * (i % 2 == 0 ? x : y);
                da = -L->weight[i] * (i % 2 == 0 ? -y : x);
            }
            for (size_t j = 0; j < n; j++) {
                double J = gsl_matrix_get(Jx, pb->offset[r] + i, j);
                js[j] += J * ds;
                ja[j] += J * da;
            }
        }
    }
    double gs[FIT_MAX_PARAMS] = {0}, ga[FIT_MAX_PARAMS] = {0};
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            gs[i] -= gsl_matrix_get(cov, i, j) * js[j] * sigma;
            ga[i] -= gsl_matrix_get(cov, i, j) * ja[j] * sigma;
        }
    res->calib_sigma = sigma;
    for (size_t i = 0; i < n; i++) {
        res->std_error_stat[i] = S[i][i] > 0 ? sqrt(S[i][i]) : NAN;
        res->std_error_calib[i] = hypot(gs[i], ga[i]);
        for (size_t j = 0; j < n; j++)
            S[i][j] += gs[i] * gs[j] + ga[i] * ga[j];
    }
}

/* Standard errors, intervals, correlations and the determinability test. */
static void intervals(problem *pb, gsl_multifit_nlinear_workspace *w, fit_result *res)
{
    size_t n = pb->n, m = pb->n_res, active = 0;
    res->variance_inflation = 1;
    for (size_t r = 0; r < pb->n_recs; r++)
        for (size_t i = 0; i < pb->layouts[r].n; i++)
            active += pb->layouts[r].weight[i] != 0;
    const gsl_vector *u = gsl_multifit_nlinear_position(w);
    gsl_matrix *Jx = gsl_matrix_alloc(m, n), *cov = gsl_matrix_alloc(n, n);
    if (!Jx || !cov) {
        gsl_matrix_free(Jx), gsl_matrix_free(cov);
        return;
    }
    gsl_matrix_memcpy(Jx, gsl_multifit_nlinear_jac(w));
    for (size_t j = 0; j < n; j++) {
        gsl_vector_view c = gsl_matrix_column(Jx, j);
        gsl_vector_scale(&c.vector, 1.0 / dx_du(&pb->params[j], gsl_vector_get(u, j)));
    }
    gsl_multifit_nlinear_covar(Jx, 1e-12, cov); /* (J^T J)^-1 */
    const double *f = gsl_multifit_nlinear_residual(w)->data;
    double rho = autocorrelation(pb, f);
    res->autocorr = rho;
    /* The residuals are far from independent: every marker of a frame sees
     * the same shape error, and neighbouring frames the same lag. So the
     * covariance is the block sandwich (J^T J)^-1 (sum_b g_b g_b^T)
     * (J^T J)^-1 with g_b = J_b^T r_b over blocks of whole frames, L frames
     * long (twice the AR(1) correlation time of the residuals), which
     * holds for any correlation inside a block (Newey-West, no weights). */
    size_t L = (size_t)ceil(2.0 * (1 + fmax(rho, 0)) / fmax(1e-3, 1 - fmax(rho, 0)));
    L = L < 2 ? 2 : L;
    double B[FIT_MAX_PARAMS][FIT_MAX_PARAMS] = {{0}};
    size_t n_blocks = 0;
    for (size_t r = 0; r < pb->n_recs; r++) {
        const fit_layout *lay = &pb->layouts[r];
        size_t per_block = L * lay->per_sample;
        for (size_t b0 = 0; b0 < lay->n; b0 += per_block) {
            double g[FIT_MAX_PARAMS] = {0};
            size_t used = 0;
            for (size_t i = b0; i < b0 + per_block && i < lay->n; i++) {
                size_t row = pb->offset[r] + i;
                used += lay->weight[i] != 0;
                for (size_t j = 0; j < n; j++)
                    g[j] += gsl_matrix_get(Jx, row, j) * f[row];
            }
            n_blocks += used > 0;
            for (size_t i = 0; i < n; i++)
                for (size_t j = 0; j < n; j++)
                    B[i][j] += g[i] * g[j];
        }
    }
    double small = n_blocks > n ? (double)n_blocks / (double)(n_blocks - n) : NAN;
    double S[FIT_MAX_PARAMS][FIT_MAX_PARAMS];
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double v = 0;
            for (size_t k = 0; k < n; k++)
                for (size_t l = 0; l < n; l++)
                    v += gsl_matrix_get(cov, i, k) * B[k][l] * gsl_matrix_get(cov, l, j);
            S[i][j] = v * small;
        }
    /* Correlations are the data's (how well the recordings separate the
     * parameters), taken before the calibration's common bias is added. */
    for (size_t i = 0; i < n; i++)
        for (size_t j = 0; j < n; j++) {
            double d = S[i][i] * S[j][j];
            res->corr[i][j] = d > 0 ? S[i][j] / sqrt(d) : NAN;
        }
    calibration_covariance(pb, Jx, cov, res, S);
    double dof = n_blocks > n ? (double)(n_blocks - n) : 1.0;
    double iid = 2.0 * res->cost / (active > n ? (double)(active - n) : 1.0);
    res->block_frames = L;
    res->n_blocks = n_blocks;
    double t = gsl_cdf_tdist_Pinv(0.975, dof);
    for (size_t i = 0; i < n; i++) {
        double var = S[i][i];
        double var_iid = gsl_matrix_get(cov, i, i) * iid;
        double ratio = res->std_error_stat[i] * res->std_error_stat[i] / var_iid;
        res->variance_inflation = i == 0 || ratio > res->variance_inflation
                                      ? ratio : res->variance_inflation;
        res->std_error[i] = var > 0 && isfinite(var) ? sqrt(var) : NAN;
        res->ci_lo[i] = res->value[i] - t * res->std_error[i];
        res->ci_hi[i] = res->value[i] + t * res->std_error[i];
    }
    for (size_t i = 0; i < n; i++) {
        const fit_param *p = &pb->params[i];
        res->determined[i] = 0;
        if (!isfinite(res->std_error[i]))
            snprintf(res->why_not[i], sizeof res->why_not[i],
                     "the residuals do not move with it (J^T J singular)");
        else if (res->ci_hi[i] - res->ci_lo[i] > p->hi - p->lo)
            snprintf(res->why_not[i], sizeof res->why_not[i],
                     "95 %% interval %.3g %s wide, wider than its bounds (%.3g)",
                     res->ci_hi[i] - res->ci_lo[i], p->def->unit, p->hi - p->lo);
        else
            res->determined[i] = 1;
        for (size_t j = 0; res->determined[i] && j < n; j++)
            if (j != i && fabs(res->corr[i][j]) > 0.95) {
                res->determined[i] = 0;
                snprintf(res->why_not[i], sizeof res->why_not[i],
                         "correlated with %s (r = %.3f): the data fix only a combination",
                         pb->params[j].def->name, res->corr[i][j]);
            }
        double edge = 1e-3 * (p->hi - p->lo);
        if (res->determined[i] && (res->value[i] - p->lo < edge || p->hi - res->value[i] < edge)) {
            res->determined[i] = 0;
            snprintf(res->why_not[i], sizeof res->why_not[i],
                     "at its bound %g %s: widen the bound", res->value[i] - p->lo < edge ? p->lo : p->hi,
                     p->def->unit);
        }
    }
    gsl_matrix_free(Jx);
    gsl_matrix_free(cov);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int setup(problem *pb, core_error *err)
{
    pb->layouts = calloc(pb->n_recs, sizeof *pb->layouts);
    pb->offset = calloc(pb->n_recs, sizeof *pb->offset);
    if (!pb->layouts || !pb->offset)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t r = 0; r < pb->n_recs; r++) {
        if (fit_layout_init(&pb->layouts[r], pb->recs[r]))
            return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
        pb->offset[r] = pb->n_res;
        pb->n_res += pb->layouts[r].n;
    }
    if (pb->n_res <= pb->n)
        return core_error_set(err, CORE_EXIT_FAILURE, "%zu residuals for %zu parameters: "
                              "nothing to fit", pb->n_res, pb->n);
    pb->cache_f = malloc(pb->n_res * sizeof *pb->cache_f);
    return pb->cache_f ? 0 : core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
}

static void teardown(problem *pb)
{
    for (size_t r = 0; pb->layouts && r < pb->n_recs; r++)
        fit_layout_free(&pb->layouts[r]);
    free(pb->layouts);
    free(pb->offset);
    free(pb->cache_f);
}

/* The start: every recording must simulate at the nominal values. */
static int check_start(problem *pb, const double *x0, core_error *err)
{
    for (size_t r = 0; r < pb->n_recs; r++) {
        core_error e;
        core_error_clear(&e);
        double *s = malloc(pb->recs[r]->n_frames * 2 * sizeof *s + 1);
        double *xy = malloc(pb->recs[r]->n_frames * pb->recs[r]->n_markers * 2 * sizeof *xy + 1);
        int rc = !s || !xy ? -1
                 : pb->layouts[r].is_linear
                     ? fit_model_frames(pb->recs[r], pb->params, pb->n, x0, NULL, NULL, s,
                                        s + pb->recs[r]->n_frames, &e)
                     : fit_model_frames(pb->recs[r], pb->params, pb->n, x0, xy,
                                        xy + pb->recs[r]->n_frames * pb->recs[r]->n_markers,
                                        NULL, NULL, &e);
        free(s);
        free(xy);
        if (rc)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: the model fails at the start: %s",
                                  pb->recs[r]->name, e.message[0] ? e.message : "out of memory");
    }
    return 0;
}

int fit_run(const fit_recording *const *recs, size_t n_recs, const fit_param *params, size_t n,
            const fit_options *o, fit_result *res, core_error *err)
{
    memset(res, 0, sizeof *res);
    if (n == 0 || n > FIT_MAX_PARAMS || n_recs == 0)
        return core_error_set(err, CORE_EXIT_USAGE, "expected 1 to %d parameters and a recording",
                              FIT_MAX_PARAMS);
    double t0 = now_s();
    res->n_params = n;
    memcpy(res->params, params, n * sizeof *params);
    problem pb;
    memset(&pb, 0, sizeof pb);
    pb.recs = recs;
    pb.n_recs = n_recs;
    pb.params = params;
    pb.n = n;
    pb.threads = o->threads;
    double x0[FIT_MAX_PARAMS];
    for (size_t i = 0; i < n; i++)
        x0[i] = params[i].start;
    if (setup(&pb, err) || check_start(&pb, x0, err)) {
        teardown(&pb);
        return -1;
    }
    gsl_set_error_handler_off(); /* errors come back as status codes */
    gsl_multifit_nlinear_fdf fdf = {f_cb, df_cb, NULL, pb.n_res, n, &pb, 0, 0, 0};
    gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
    fp.trs = gsl_multifit_nlinear_trs_lm;
    fp.scale = gsl_multifit_nlinear_scale_more;
    gsl_multifit_nlinear_workspace *w =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, pb.n_res, n);
    gsl_vector *u = gsl_vector_alloc(n);
    if (!w || !u) {
        gsl_multifit_nlinear_free(w), gsl_vector_free(u), teardown(&pb);
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory for %zu residuals", pb.n_res);
    }
    for (size_t i = 0; i < n; i++)
        gsl_vector_set(u, i, to_u(&params[i], x0[i]));
    int status = gsl_multifit_nlinear_init(u, &fdf, w);
    double chi0 = gsl_blas_dnrm2(gsl_multifit_nlinear_residual(w));
    res->cost_start = 0.5 * chi0 * chi0;
    int info = 0;
    if (status == GSL_SUCCESS)
        status = gsl_multifit_nlinear_driver((size_t)o->max_iterations, o->xtol, o->gtol, 0.0,
                                             o->progress ? on_iteration : NULL, &pb, &info, w);
    double chi = gsl_blas_dnrm2(gsl_multifit_nlinear_residual(w));
    res->cost = 0.5 * chi * chi;
    res->n_residuals = pb.n_res;
    res->iterations = (int)gsl_multifit_nlinear_niter(w);
    res->converged = status == GSL_SUCCESS;
    if (res->converged)
        snprintf(res->reason, sizeof res->reason, "%s",
                 info == 1 ? "small step (xtol)" : info == 2 ? "small gradient (gtol)" : "converged");
    else
        snprintf(res->reason, sizeof res->reason, "%s after %d iterations (limit %d)",
                 status == GSL_EMAXITER ? "no convergence" : gsl_strerror(status), res->iterations,
                 o->max_iterations);
    values_of(&pb, gsl_multifit_nlinear_position(w), res->value);
    intervals(&pb, w, res);
    res->evaluations = pb.evaluations;
    res->wall_s = now_s() - t0;
    gsl_multifit_nlinear_free(w);
    gsl_vector_free(u);
    teardown(&pb);
    return 0;
}
