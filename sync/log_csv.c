/* The power-log CSV exports: the N6705 front panel's ("Sample interval:",
 * "Trigger sample:", then "Sample,..."; t = (Sample - trigger) x interval)
 * and the 14585A's ("Sampling Period:", then "Time,..."), their preamble and
 * column header probed within the first lines, the rows streamed through
 * core's CSV reader. */
#include "log_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define CSV_MAX_HEADER_LINES 20

static int csv_read(const sync_log_info *info, size_t max_lines, core_csv_row_fn on_row,
                    void *user, core_error *err)
{
    FILE *fp = log_fopen(info, err);
    if (!fp)
        return -1;
    int rc = core_csv_read_stream(fp, info->path, max_lines, on_row, user, err);
    fclose(fp);
    return rc;
}

/* --- CSV headers -------------------------------------------------------------- */

typedef struct csv_probe {
    sync_log_info *info;
    size_t header_line;
    size_t data_rows; /* data rows seen (up to 2, for the 14585A interval) */
    double first_time[2];
    int done;
    long long trigger_sample;
} csv_probe;

static const char *skip_space(const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    return s;
}

/* "Label: number" metadata rows before the column header. */
static int metadata_number(const char *field, const char *label, double *out)
{
    size_t n = strlen(label);
    field = skip_space(field);
    if (strncasecmp(field, label, n) != 0)
        return 0;
    char *end;
    double v = strtod(field + n, &end);
    if (end == field + n || !isfinite(v))
        return -1;
    *out = v;
    return 1;
}

static int probe_header_row(csv_probe *pr, size_t line, size_t n, const char *const *fields,
                            core_error *err)
{
    sync_log_info *info = pr->info;
    const char *first = skip_space(fields[0]);
    int is_sample = strcasecmp(first, "Sample") == 0;
    if (!is_sample && strcasecmp(first, "Time") != 0)
        return 0;
    if (n > SYNC_LOG_MAX_COLUMNS)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: more than %d columns", info->path,
                              line, SYNC_LOG_MAX_COLUMNS);
    info->format = is_sample ? SYNC_LOG_N6705_CSV : SYNC_LOG_14585A_CSV;
    info->has_time_column = !is_sample;
    info->time_column_index = 0;
    info->n_fields = n;
    for (size_t i = 1; i < n; i++) {
        log_describe_column(&info->columns[info->n_columns], skip_space(fields[i]));
        info->field_of_column[info->n_columns++] = (int)i;
    }
    if (info->n_columns == 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: header has no value column",
                              info->path, line);
    pr->header_line = line;
    return 0;
}

static int probe_row(void *user, size_t line, size_t n, const char *const *fields,
                     core_error *err)
{
    csv_probe *pr = user;
    sync_log_info *info = pr->info;
    if (!pr->header_line && line > CSV_MAX_HEADER_LINES)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: no column header (\"Sample,...\" or \"Time,...\") in the "
                              "first %d lines",
                              info->path, CSV_MAX_HEADER_LINES);
    if (n == 0 || (n == 1 && skip_space(fields[0])[0] == '\0'))
        return 0;
    if (pr->header_line) {
        /* Data row: only the 14585A without "Sampling Period" needs two. */
        if (!(info->interval_s > 0) && info->has_time_column &&
            core_parse_double(fields[0], &pr->first_time[pr->data_rows]) == 0) {
            if (++pr->data_rows < 2)
                return 0;
            info->interval_s = pr->first_time[1] - pr->first_time[0];
        }
        pr->done = 1;
        return 1;
    }
    double v;
    int got;
    if ((got = metadata_number(fields[0], "Sample interval:", &info->interval_s)) ||
        (got = metadata_number(fields[0], "Sampling Period:", &info->interval_s))) {
        if (got < 0 || !(info->interval_s > 0))
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: sample interval is not a positive number",
                                  info->path, line);
        return 0;
    }
    if ((got = metadata_number(fields[0], "Trigger sample:", &v))) {
        if (got < 0)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s:%zu: trigger sample is not a number", info->path, line);
        pr->trigger_sample = (long long)llround(v);
        return 0;
    }
    return probe_header_row(pr, line, n, fields, err) ? -1 : 0;
}

int log_csv_open(sync_log_info *info, core_error *err)
{
    csv_probe pr = {.info = info};
    info->interval_s = NAN;
    if (csv_read(info, 3 * CSV_MAX_HEADER_LINES, probe_row, &pr, err) && !pr.done)
        return -1;
    if (!pr.header_line)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: not a power log: no .dlog header and no CSV column header "
                              "(\"Sample,...\" or \"Time,...\") in the first %d lines",
                              info->path, CSV_MAX_HEADER_LINES);
    if (info->format == SYNC_LOG_N6705_CSV && !(info->interval_s > 0))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: N6705 export without \"Sample interval: ...\" before line %zu",
                              info->path, pr.header_line);
    if (info->format == SYNC_LOG_14585A_CSV && !(info->interval_s > 0))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: no \"Sampling Period:\" and no two increasing Time values "
                              "after the header (line %zu) to tell the sample interval",
                              info->path, pr.header_line);
    /* Both exports put the trigger at t = 0 (N6705: t = (Sample - trigger) * dt). */
    info->trigger_time_s = 0;
    info->header_count = -1;
    info->n_samples = -1;
    info->data_offset = (long long)pr.header_line;
    info->trigger_sample = pr.trigger_sample;
    return 0;
}

/* --- streaming ------------------------------------------------------------------ */

static int csv_field_value(const log_streamer *s, size_t line, const char *field, const char *column,
                           double *out, core_error *err)
{
    if (core_parse_double(field, out) == 0)
        return 0;
    const char *f = skip_space(field);
    if (strncasecmp(f, "nan", 3) == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: column \"%s\" is NaN, expected a number", s->info->path,
                              line, column);
    return core_error_set(err, CORE_EXIT_FAILURE,
                          "%s:%zu: column \"%s\": \"%.40s\" is not a number", s->info->path, line,
                          column, field);
}

static int csv_stream_row(void *user, size_t line, size_t n, const char *const *fields,
                          core_error *err)
{
    log_streamer *s = user;
    const sync_log_info *info = s->info;
    if (line <= (size_t)info->data_offset || n == 0 ||
        (n == 1 && skip_space(fields[0])[0] == '\0'))
        return 0;
    if (n < info->n_fields)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: %zu fields, expected %zu as in the header (line %lld)",
                              info->path, line, n, info->n_fields, info->data_offset);
    double t;
    if (csv_field_value(s, line, fields[info->time_column_index],
                        info->has_time_column ? "Time" : "Sample", &t, err))
        return -1;
    if (!info->has_time_column)
        t = (t - (double)info->trigger_sample) * info->interval_s;
    if (!isfinite(t))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: time overflows", info->path, line);
    if (s->next_index > 0 && !(t > s->last_time))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s:%zu: time %.9g s does not increase (line %zu has %.9g s)",
                              info->path, line, t, s->last_line, s->last_time);
    s->last_time = t;
    s->last_line = line;
    long long index = s->next_index++;
    if (t < s->from_time_s)
        return 0;
    if (s->n == 0)
        s->first_index = index;
    s->time_s[s->n] = t;
    for (size_t j = 0; j < s->n_selected; j++) {
        int col = s->columns[j];
        if (csv_field_value(s, line, fields[info->field_of_column[col]], info->columns[col].name,
                            &s->values[s->n * s->n_selected + j], err))
            return -1;
    }
    if (++s->n == LOG_CHUNK_SAMPLES)
        return log_flush(s, err);
    return 0;
}

int log_csv_stream(log_streamer *s, core_error *err)
{
    const sync_log_info *info = s->info;
    int rc = csv_read(info, 0, csv_stream_row, s, err);
    if (rc && s->stopped)
        rc = 0;
    else if (!rc)
        rc = log_flush(s, err) < 0 ? -1 : 0;
    if (!rc && s->next_index == 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: no data row after the header (line %lld)",
                            info->path, info->data_offset);
    return rc;
}
