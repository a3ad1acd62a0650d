#include "core.h"

#include <csv.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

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
    char buf[24], *p = buf + sizeof buf; /* digits from the right: printf's %lld */
    unsigned long long m = v < 0 ? 0ull - (unsigned long long)v : (unsigned long long)v;
    *--p = '\0';
    do
        *--p = (char)('0' + m % 10);
    while (m /= 10);
    if (v < 0)
        *--p = '-';
    separator(w);
    fputs(p, w->file.fp);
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

/* Feeds one chunk of bytes to libcsv line by line, so that records know
 * the line they started on; a line longer than CORE_CSV_MAX_LINE stops it. */
static void feed(struct csv_parser *p, reader *r, const char *buf, size_t got, size_t *line_len,
                 const char *name)
{
    size_t start = 0;
    for (size_t i = 0; i < got && !r->stop; i++) {
        if (buf[i] != '\n') {
            if (++*line_len > CORE_CSV_MAX_LINE)
                r->stop = core_error_set(r->err, CORE_EXIT_FAILURE,
                                         "%s:%zu: line longer than %d bytes; expected a CSV "
                                         "table",
                                         name, r->line, CORE_CSV_MAX_LINE);
            continue;
        }
        if (csv_parse(p, buf + start, i + 1 - start, on_field, on_record, r) != i + 1 - start)
            r->stop = core_error_set(r->err, CORE_EXIT_FAILURE, "%s:%zu: malformed CSV: %s", name,
                                     r->line, csv_strerror(csv_error(p)));
        start = i + 1;
        *line_len = 0;
        r->line++;
    }
    if (!r->stop && start < got &&
        csv_parse(p, buf + start, got - start, on_field, on_record, r) != got - start)
        r->stop = core_error_set(r->err, CORE_EXIT_FAILURE, "%s:%zu: malformed CSV: %s", name,
                                 r->line, csv_strerror(csv_error(p)));
}

int core_csv_read_stream(FILE *fp, const char *name, size_t max_lines, core_csv_row_fn on_row,
                         void *user, core_error *err)
{
    struct csv_parser p;
    if (csv_init(&p, CSV_APPEND_NULL) != 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start CSV parser", name);
    reader r = {.on_row = on_row, .user = user, .err = err, .line = 1};
    char buf[1 << 16];
    size_t got, line_len = 0;
    size_t want = sizeof buf;
    while (!r.stop && (!max_lines || r.line <= max_lines) && (got = fread(buf, 1, want, fp)) > 0) {
        feed(&p, &r, buf, got, &line_len, name);
        want = max_lines ? 4096 : sizeof buf; /* stop within a few kB of the last line */
    }
    if (!r.stop && ferror(fp))
        r.stop = core_error_set(err, CORE_EXIT_FAILURE, "%s: read error: %s", name,
                                strerror(errno));
    if (!r.stop)
        csv_fini(&p, on_field, on_record, &r);
    csv_free(&p);
    for (size_t i = 0; i < r.cap_fields; i++)
        free(r.fields[i]);
    free(r.fields);
    return r.stop ? -1 : 0;
}

FILE *core_open_regular(const char *path, const char *what, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open %s: %s", path, what,
                       strerror(errno));
        return NULL;
    }
    struct stat st;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(fp);
        core_error_set(err, CORE_EXIT_FAILURE, "%s: not a regular file; expected a %s", path,
                       what);
        return NULL;
    }
    return fp;
}

int core_csv_read(const char *path, core_csv_row_fn on_row, void *user, core_error *err)
{
    FILE *fp = core_open_regular(path, "CSV table", err);
    if (!fp)
        return -1;
    int rc = core_csv_read_stream(fp, path, 0, on_row, user, err);
    fclose(fp);
    return rc;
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
