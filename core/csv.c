#include "core.h"

#include <csv.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int core_csv_open(core_csv_writer *w, const char *path, const char *const *columns,
                  size_t n_columns, core_error *err)
{
    memset(w, 0, sizeof *w);
    if (core_atomic_open(&w->file, path, "w", err))
        return -1;
    w->n_columns = n_columns;
    for (size_t i = 0; i < n_columns; i++)
        core_csv_text(w, columns[i]);
    return core_csv_end_row(w, err);
}

static void separator(core_csv_writer *w)
{
    if (w->column++ > 0)
        fputc(',', w->file.fp);
}

void core_csv_number(core_csv_writer *w, double v)
{
    char buf[32];
    separator(w);
    fputs(core_format_number(buf, v), w->file.fp);
}

void core_csv_integer(core_csv_writer *w, long long v)
{
    separator(w);
    fprintf(w->file.fp, "%lld", v);
}

void core_csv_text(core_csv_writer *w, const char *text)
{
    separator(w);
    if (strpbrk(text, ",\"\r\n"))
        csv_fwrite(w->file.fp, text, strlen(text));
    else
        fputs(text, w->file.fp);
}

int core_csv_end_row(core_csv_writer *w, core_error *err)
{
    size_t got = w->column;
    w->column = 0;
    fputc('\n', w->file.fp);
    if (got != w->n_columns)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: row with %zu fields, header has %zu",
                              w->file.path, got, w->n_columns);
    return 0;
}

int core_csv_close(core_csv_writer *w, core_error *err)
{
    return core_atomic_commit(&w->file, err);
}

void core_csv_abort(core_csv_writer *w)
{
    core_atomic_abort(&w->file);
}

/* --- reading ------------------------------------------------------------ */

typedef struct reader {
    core_csv_row_fn on_row;
    void *user;
    core_error *err;
    int stop;
    size_t line;       /* current physical line (1-based) */
    size_t row_line;   /* line on which the current record started */
    size_t n_fields, cap_fields;
    char **fields;
    int record_started;
} reader;

static void on_field(void *data, size_t len, void *ctx)
{
    reader *r = ctx;
    if (r->stop)
        return;
    if (!r->record_started) {
        r->record_started = 1;
        r->row_line = r->line;
    }
    if (r->n_fields == r->cap_fields) {
        size_t cap = r->cap_fields ? 2 * r->cap_fields : 16;
        char **f = realloc(r->fields, cap * sizeof *f);
        if (!f) {
            r->stop = core_error_set(r->err, CORE_EXIT_FAILURE, "out of memory reading CSV");
            return;
        }
        r->fields = f;
        for (size_t i = r->cap_fields; i < cap; i++)
            r->fields[i] = NULL;
        r->cap_fields = cap;
    }
    char *copy = realloc(r->fields[r->n_fields], len + 1);
    if (!copy) {
        r->stop = core_error_set(r->err, CORE_EXIT_FAILURE, "out of memory reading CSV");
        return;
    }
    if (len)
        memcpy(copy, data, len);
    copy[len] = '\0';
    r->fields[r->n_fields++] = copy;
}

static void on_record(int c, void *ctx)
{
    (void)c;
    reader *r = ctx;
    if (r->stop)
        return;
    if (!r->record_started)
        r->row_line = r->line;
    int rc = r->on_row(r->user, r->row_line, r->n_fields, (const char *const *)r->fields,
                       r->err);
    if (rc)
        r->stop = rc;
    r->n_fields = 0;
    r->record_started = 0;
}

int core_csv_read(const char *path, core_csv_row_fn on_row, void *user, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open: %s", path,
                              strerror(errno));
    struct csv_parser p;
    if (csv_init(&p, CSV_APPEND_NULL) != 0) {
        fclose(fp);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start CSV parser", path);
    }
    reader r = {.on_row = on_row, .user = user, .err = err, .line = 1};
    char buf[1 << 16];
    size_t got;
    while (!r.stop && (got = fread(buf, 1, sizeof buf, fp)) > 0) {
        /* Feed line by line so records know the line they started on. */
        size_t start = 0;
        for (size_t i = 0; i < got && !r.stop; i++) {
            if (buf[i] != '\n')
                continue;
            if (csv_parse(&p, buf + start, i + 1 - start, on_field, on_record, &r) != i + 1 - start)
                r.stop = core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: malformed CSV: %s",
                                        path, r.line, csv_strerror(csv_error(&p)));
            start = i + 1;
            r.line++;
        }
        if (!r.stop && start < got &&
            csv_parse(&p, buf + start, got - start, on_field, on_record, &r) != got - start)
            r.stop = core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: malformed CSV: %s", path,
                                    r.line, csv_strerror(csv_error(&p)));
    }
    if (!r.stop && ferror(fp))
        r.stop = core_error_set(err, CORE_EXIT_FAILURE, "%s: read error", path);
    if (!r.stop)
        csv_fini(&p, on_field, on_record, &r);
    csv_free(&p);
    fclose(fp);
    for (size_t i = 0; i < r.cap_fields; i++)
        free(r.fields[i]);
    free(r.fields);
    return r.stop ? -1 : 0;
}

int core_parse_double(const char *text, double *out)
{
    while (*text == ' ' || *text == '\t')
        text++;
    if (*text == '\0')
        return -1;
    char *end;
    errno = 0;
    double v = strtod(text, &end);
    while (*end == ' ' || *end == '\t' || *end == '\r')
        end++;
    if (end == text || *end != '\0' || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}
