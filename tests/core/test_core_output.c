/* Atomic writes, CSV round trip through libcsv, series interpolation. */
#include "check.h"
#include "core.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct rows {
    size_t n;
    double sum;
    size_t last_line;
    char header1[64];
} rows;

static int on_row(void *user, size_t line, size_t n, const char *const *f, core_error *err)
{
    rows *r = user;
    r->last_line = line;
    if (r->n++ == 0) {
        snprintf(r->header1, sizeof r->header1, "%s", n > 1 ? f[1] : "");
        return 0;
    }
    for (size_t i = 0; i < n; i++) {
        double v;
        if (core_parse_double(f[i], &v))
            return core_error_set(err, 1, "line %zu: not a number: '%s'", line, f[i]);
        r->sum += v;
    }
    return 0;
}

int main(void)
{
    char dir[] = "/tmp/smalab-core-XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    char path[256];
    snprintf(path, sizeof path, "%s/a.csv", dir);
    core_error err;
    core_error_clear(&err);

    /* An aborted write leaves nothing behind. */
    core_csv_writer w;
    const char *cols[] = {"frame", "x,quoted"};
    check_true("open csv", core_csv_open(&w, path, cols, 2, &err) == 0);
    core_csv_integer(&w, 1);
    core_csv_number(&w, 2.5);
    core_csv_end_row(&w, &err);
    core_csv_abort(&w);
    check_true("aborted csv leaves no file", access(path, F_OK) != 0);

    /* A committed write appears whole; the reader sees quoted header and CRLF-free rows. */
    core_csv_open(&w, path, cols, 2, &err);
    for (int i = 0; i < 1000; i++) {
        core_csv_integer(&w, i);
        core_csv_number(&w, 0.5 * i);
        core_csv_end_row(&w, &err);
    }
    check_true("commit", core_csv_close(&w, &err) == 0);
    rows r = {0};
    check_true("read back", core_csv_read(path, on_row, &r, &err) == 0);
    check_near("rows", (double)r.n, 1001, 0);
    check_near("sum", r.sum, 1.5 * 999 * 1000 / 2, 1e-9);
    check_near("last line number", (double)r.last_line, 1001, 0);
    check_true("quoted header field", strcmp(r.header1, "x,quoted") == 0);

    /* A reader error names the line. */
    FILE *fp = fopen(path, "w");
    fputs("a,b\r\n1,2\r\n3,x\r\n", fp);
    fclose(fp);
    rows bad = {0};
    core_error_clear(&err);
    check_true("bad cell fails", core_csv_read(path, on_row, &bad, &err) != 0);
    check_true("error names line 3", strstr(err.message, "line 3") != NULL);

    core_series *s = core_series_create(3);
    for (size_t i = 0; i < 3; i++) {
        s->time_s[i] = (double)i;
        s->value[i] = 10.0 * (double)(i * i);
    }
    check_near("interp mid", core_series_interp(s, 1.5), 25.0, 1e-12);
    check_near("interp hold left", core_series_interp(s, -1), 0.0, 0);
    check_near("interp hold right", core_series_interp(s, 9), 40.0, 0);
    core_series_destroy(s);

    remove(path);
    rmdir(dir);
    return check_exit_status();
}
