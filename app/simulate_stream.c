/* simulate_stream.c — `smalab simulate`'s model.csv written on a second
 * thread while the dynamic beam model runs: the model hands each sample's
 * marker positions over (model_unimorph_options.on_sample), and the writer
 * formats the finished rows behind it, so that formatting the file (a third
 * of the run on one core) overlaps the simulation. The bytes are
 * model_unimorph_write_csv's: the same row writer, in order. */
#include "app.h"
#include "model.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* Samples handed to the writer at a time: one wake-up per ~2.5 s simulated. */
#define HANDOVER 256

struct app_model_csv_stream {
    core_csv_writer w;
    const double *times_s; /* n, the caller's */
    size_t n, n_markers;
    double *x_mm, *y_mm;   /* n x n_markers, filled by the model's thread */
    pthread_t thread;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    size_t filled;         /* samples given (the model's thread) */
    size_t ready;          /* samples the writer may read (mu) */
    int failed;            /* the model failed: discard the file (mu) */
    int rc;                /* the writer's status, its error in err */
    core_error err;
};

/* The writer thread: rows as they become ready; commits the file after the
 * last one, discards it when the model failed. */
static void *writer(void *arg)
{
    app_model_csv_stream *s = arg;
    size_t written = 0;
    int failed = 0;
    while (!s->rc && written < s->n && !failed) {
        pthread_mutex_lock(&s->mu);
        while (s->ready == written && !s->failed)
            pthread_cond_wait(&s->cv, &s->mu);
        size_t ready = s->ready;
        failed = s->failed;
        pthread_mutex_unlock(&s->mu);
        if (!failed)
            s->rc = model_unimorph_csv_rows(&s->w, s->times_s, s->x_mm, s->y_mm, s->n_markers,
                                            written, ready, &s->err);
        written = ready;
    }
    if (s->rc || failed)
        core_csv_abort(&s->w);
    else
        s->rc = core_csv_close(&s->w, &s->err);
    return NULL;
}

static void destroy(app_model_csv_stream *s)
{
    pthread_cond_destroy(&s->cv);
    pthread_mutex_destroy(&s->mu);
    free(s->x_mm);
    free(s->y_mm);
    free(s);
}

app_model_csv_stream *app_model_csv_stream_start(const char *path, const double *times_s,
                                                 size_t n, size_t n_markers, core_error *err)
{
    app_model_csv_stream *s = calloc(1, sizeof *s);
    size_t cells = n * n_markers > 0 ? n * n_markers : 1;
    if (!s || !(s->x_mm = malloc(cells * sizeof *s->x_mm)) ||
        !(s->y_mm = malloc(cells * sizeof *s->y_mm))) {
        if (s)
            free(s->x_mm);
        free(s);
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory for %zu samples", path, n);
        return NULL;
    }
    s->times_s = times_s;
    s->n = n;
    s->n_markers = n_markers;
    core_error_clear(&s->err);
    pthread_mutex_init(&s->mu, NULL);
    pthread_cond_init(&s->cv, NULL);
    if (model_unimorph_csv_open(&s->w, path, err)) {
        destroy(s);
        return NULL;
    }
    if (pthread_create(&s->thread, NULL, writer, s)) {
        core_csv_abort(&s->w);
        destroy(s);
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start the writer thread", path);
        return NULL;
    }
    return s;
}

void app_model_csv_stream_sample(void *stream, size_t k, const double *x_mm, const double *y_mm,
                                 size_t n_markers)
{
    app_model_csv_stream *s = stream;
    if (k >= s->n || n_markers != s->n_markers)
        return; /* not this stream's model: the writer then never completes the file */
    memcpy(s->x_mm + k * n_markers, x_mm, n_markers * sizeof *x_mm);
    memcpy(s->y_mm + k * n_markers, y_mm, n_markers * sizeof *y_mm);
    s->filled = k + 1;
    if ((k + 1) % HANDOVER && k + 1 < s->n)
        return;
    pthread_mutex_lock(&s->mu);
    s->ready = k + 1;
    pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
}

int app_model_csv_stream_finish(app_model_csv_stream *s, int model_ok, core_error *err)
{
    pthread_mutex_lock(&s->mu);
    if (!model_ok || s->filled < s->n)
        s->failed = 1;
    pthread_cond_signal(&s->cv);
    pthread_mutex_unlock(&s->mu);
    pthread_join(s->thread, NULL);
    int rc = 0;
    if (model_ok && s->rc) {
        *err = s->err;
        rc = -1;
    } else if (model_ok && s->filled < s->n) {
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: the model gave %zu of %zu samples",
                            s->w.file.path, s->filled, s->n);
    }
    destroy(s);
    return rc;
}
