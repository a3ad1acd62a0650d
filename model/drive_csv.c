/* drive_csv.c — a recorded or designed current read from a CSV file
 * (`--current FILE.csv`, interfaces.md §2: columns time_s,current_A). */
#include "model.h"

#include <stdlib.h>
#include <string.h>

typedef struct current_reader {
    const char *path;
    int col_t, col_i;
    size_t n, cap;
    double *t, *i;
} current_reader;

static int on_current_row(void *user, size_t line, size_t n, const char *const *f, core_error *err)
{
    current_reader *r = user;
    if (r->col_t < 0) {
        for (size_t k = 0; k < n; k++) {
            if (!strcmp(f[k], "time_s"))
                r->col_t = (int)k;
            if (!strcmp(f[k], "current_A"))
                r->col_i = (int)k;
        }
        if (r->col_t < 0 || r->col_i < 0)
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "%s:%zu: expected a header with columns time_s,current_A", r->path, line);
        return 0;
    }
    double t, cur;
    if ((size_t)r->col_t >= n || (size_t)r->col_i >= n || core_parse_double(f[r->col_t], &t)
        || core_parse_double(f[r->col_i], &cur))
        return core_error_set(err, CORE_EXIT_USAGE, "%s:%zu: expected numbers in time_s and current_A",
                              r->path, line);
    if (r->n && !(t > r->t[r->n - 1]))
        return core_error_set(err, CORE_EXIT_USAGE, "%s:%zu: time_s %g does not increase", r->path,
                              line, t);
    if (r->n == r->cap) {
        size_t cap = r->cap ? 2 * r->cap : 1024;
        double *nt = realloc(r->t, cap * sizeof *nt);
        if (nt)
            r->t = nt;
        double *ni = nt ? realloc(r->i, cap * sizeof *ni) : NULL;
        if (!ni)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", r->path);
        r->i = ni;
        r->cap = cap;
    }
    r->t[r->n] = t;
    r->i[r->n++] = cur;
    return 0;
}

static core_series *read_csv(FILE *fp, const char *path, core_error *err)
{
    current_reader r = {.path = path, .col_t = -1, .col_i = -1};
    core_series *s = NULL;
    int rc = fp ? core_csv_read_stream(fp, path, 0, on_current_row, &r, err)
                : core_csv_read(path, on_current_row, &r, err);
    if (!rc) {
        if (r.n < 2)
            core_error_set(err, CORE_EXIT_USAGE, "%s: expected at least 2 samples of time_s,current_A", path);
        else if ((s = core_series_create(r.n))) {
            memcpy(s->time_s, r.t, r.n * sizeof(double));
            memcpy(s->value, r.i, r.n * sizeof(double));
        } else
            core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    }
    free(r.t);
    free(r.i);
    return s;
}

core_series *model_drive_read_csv(const char *path, core_error *err)
{
    return read_csv(NULL, path, err);
}

core_series *model_drive_read_csv_stream(FILE *fp, const char *name, core_error *err)
{
    return read_csv(fp, name, err);
}
