/* sma_trace.c — sampled SMA states and sma_state.csv. */
#include "model.h"

#include <stdlib.h>

model_sma_trace *model_sma_trace_create(size_t n)
{
    model_sma_trace *t = calloc(1, sizeof *t);
    if (!t)
        return NULL;
    size_t m = n ? n : 1;
    t->n = n;
    t->time_s = calloc(m, sizeof(double));
    t->temperature_C = calloc(m, sizeof(double));
    t->stress_Pa = calloc(m, sizeof(double));
    t->xi = calloc(m, sizeof(double));
    t->mode = calloc(m, sizeof(model_sma_mode));
    if (!t->time_s || !t->temperature_C || !t->stress_Pa || !t->xi || !t->mode) {
        model_sma_trace_destroy(t);
        return NULL;
    }
    return t;
}

void model_sma_trace_destroy(model_sma_trace *t)
{
    if (!t)
        return;
    free(t->time_s);
    free(t->temperature_C);
    free(t->stress_Pa);
    free(t->xi);
    free(t->mode);
    free(t);
}

static int write_rows(core_csv_writer *w, const model_sma_trace *t, int segment,
                      core_error *err)
{
    for (size_t i = 0; i < t->n; i++) {
        if (segment > 0)
            core_csv_number(w, segment);
        core_csv_number(w, t->time_s[i]);
        core_csv_number(w, t->temperature_C[i]);
        core_csv_number(w, t->stress_Pa[i] * 1e-6);
        core_csv_number(w, t->xi[i]);
        core_csv_text(w, model_sma_mode_name(t->mode[i]));
        if (core_csv_end_row(w, err))
            return -1;
    }
    return 0;
}

int model_sma_traces_write_csv(model_sma_trace *const *t, size_t n_traces,
                               const char *path, core_error *err)
{
    static const char *const cols[] = {"segment", "time_s", "temperature_C", "stress_MPa",
                                       "martensite_fraction", "mode"};
    int by_segment = n_traces > 1;
    core_csv_writer w;
    if (core_csv_open(&w, path, cols + !by_segment, 6 - !by_segment, err))
        return -1;
    for (size_t k = 0; k < n_traces; k++)
        if (write_rows(&w, t[k], by_segment ? (int)k + 1 : 0, err)) {
            core_csv_abort(&w);
            return -1;
        }
    return core_csv_close(&w, err);
}

int model_sma_trace_write_csv(const model_sma_trace *t, const char *path, core_error *err)
{
    model_sma_trace *one = (model_sma_trace *)t; /* only read */
    return model_sma_traces_write_csv(&one, 1, path, err);
}
