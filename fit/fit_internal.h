/* fit_internal.h — shared between the files of fit/ only. */
#ifndef SMALAB_FIT_INTERNAL_H
#define SMALAB_FIT_INTERNAL_H

#include "fit.h"

/* Where a recording's residuals lie: one per modelled frame (a frame with a
 * time and a current) per marker coordinate (x, y) for a beam, one per
 * modelled frame (strain) for a linear actuator, in frame order. */
typedef struct fit_layout {
    int is_linear;
    size_t n_samples;   /* modelled frames */
    size_t per_sample;  /* residuals per modelled frame: 2 n_markers, or 1 */
    size_t n;           /* n_samples * per_sample */
    double *weight;     /* per residual: the quality weight (0: not tracked) */
    size_t *frame;      /* per modelled frame: its frame index */
    double *dstrain_ds; /* linear: per modelled frame, how the tracked strain moves with the
                           image scale (relative): the span change over l0; NULL for beams */
} fit_layout;

int fit_layout_init(fit_layout *L, const fit_recording *r);
void fit_layout_free(fit_layout *L);

/* The weighted residuals (model - tracked) into out[0 .. L->n); a failed
 * simulation fills a large residual and returns -1. */
int fit_residuals(const fit_recording *r, const fit_layout *L, const fit_param *params, size_t n,
                  const double *values, double *out);

/* One simulation of one recording. */
typedef struct fit_job {
    const fit_recording *rec;
    const fit_layout *layout;
    const fit_param *params;
    size_t n_params;
    const double *values;
    double *out;
    int failed;
} fit_job;

/* Runs the jobs on `threads` threads (this one included). */
void fit_run_jobs(fit_job *jobs, size_t n_jobs, int threads);

#endif
