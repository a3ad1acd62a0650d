/* Power-log readers: the format's detection and the channels by name or
 * output number; the formats themselves are log_dlog.c (.dlog, binary) and
 * log_csv.c (N6705 and 14585A CSV exports); the decimated current scan is in
 * current_scan.c. */
#include "log_internal.h"

#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* The log's bytes as a stream: the caller's buffer (sync_log_open_buffer)
 * or the file, which must be a regular one (not /dev/zero or a FIFO). */
FILE *log_fopen(const sync_log_info *info, core_error *err)
{
    if (!info->buffer)
        return core_open_regular(info->path, "power log", err);
    /* fmemopen reads; it never writes through the cast */
    FILE *fp = fmemopen((void *)info->buffer, info->buffer_size, "rb");
    if (!fp)
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open: %s", info->path,
                       strerror(errno));
    return fp;
}

/* --- column names ---------------------------------------------------------- */

static int contains_word(const char *text, const char *word)
{
    size_t n = strlen(word);
    for (const char *p = text; *p; p++)
        if (strncasecmp(p, word, n) == 0)
            return 1;
    return 0;
}

/* Output number: the digits after "Channel" (14585A) or the last number in
 * the name (N6705 "Curr avg 3"). */
static int column_output(const char *name)
{
    for (const char *p = name; *p; p++)
        if (strncasecmp(p, "channel", 7) == 0) {
            p += 7;
            while (*p == ' ')
                p++;
            return isdigit((unsigned char)*p) ? atoi(p) : 0;
        }
    const char *last = NULL;
    for (const char *p = name; *p; p++)
        if (isdigit((unsigned char)*p) && (p == name || !isdigit((unsigned char)p[-1])))
            last = p;
    return last ? atoi(last) : 0;
}

void log_describe_column(sync_log_column *c, const char *name)
{
    snprintf(c->name, sizeof c->name, "%s", name);
    c->quantity = contains_word(name, "curr")   ? SYNC_QUANTITY_CURRENT
                  : contains_word(name, "volt") ? SYNC_QUANTITY_VOLTAGE
                                                : SYNC_QUANTITY_OTHER;
    c->statistic = contains_word(name, "min")   ? SYNC_STAT_MIN
                   : contains_word(name, "max") ? SYNC_STAT_MAX
                                                : SYNC_STAT_AVG;
    c->output = column_output(name);
}

int sync_log_find(const sync_log_info *info, const core_channel_ref *ref, sync_quantity quantity,
                  core_error *err)
{
    int partial = -1, n_partial = 0;
    for (size_t j = 0; j < info->n_columns; j++) {
        const sync_log_column *c = &info->columns[j];
        if (ref->name[0] ? strcasecmp(c->name, ref->name) == 0
                         : (c->output == ref->output && c->quantity == quantity &&
                            c->statistic == SYNC_STAT_AVG))
            return (int)j;
        if (ref->name[0] && contains_word(c->name, ref->name)) {
            partial = (int)j;
            n_partial++;
        }
    }
    /* "Channel 1 Current Avg" names "File1 Instrument A Channel 1 Current Avg" */
    if (n_partial == 1)
        return partial;
    char list[600] = "";
    for (size_t j = 0; j < info->n_columns && strlen(list) < sizeof list - 140; j++)
        snprintf(list + strlen(list), sizeof list - strlen(list), "%s\"%s\"", j ? ", " : "",
                 info->columns[j].name);
    char want[160];
    if (ref->name[0])
        snprintf(want, sizeof want, "column \"%.128s\"", ref->name);
    else
        snprintf(want, sizeof want, "average %s of output %d",
                 quantity == SYNC_QUANTITY_CURRENT ? "current" : "voltage", ref->output);
    core_error_set(err, CORE_EXIT_FAILURE, "%s: no %s in the log (columns: %s)", info->path, want,
                   list[0] ? list : "none");
    return -1;
}

static int log_open(sync_log_info *info, core_error *err)
{
    FILE *fp = log_fopen(info, err);
    if (!fp)
        return -1;
    char head[512];
    size_t got = fread(head, 1, sizeof head - 1, fp);
    head[got] = '\0';
    int rc;
    if (log_dlog_detect(head, got)) {
        info->format = SYNC_LOG_DLOG;
        rewind(fp);
        rc = log_dlog_open(info, fp, err);
        fclose(fp);
    } else {
        fclose(fp);
        rc = log_csv_open(info, err);
    }
    return rc;
}

int sync_log_open(sync_log_info *info, const char *path, core_error *err)
{
    memset(info, 0, sizeof *info);
    snprintf(info->path, sizeof info->path, "%s", path);
    return log_open(info, err);
}

int sync_log_open_buffer(sync_log_info *info, const void *data, size_t size, const char *name,
                         core_error *err)
{
    memset(info, 0, sizeof *info);
    snprintf(info->path, sizeof info->path, "%s", name);
    static const char empty[1];
    info->buffer = size ? data : empty;
    info->buffer_size = size;
    return log_open(info, err);
}

/* --- streaming ------------------------------------------------------------------ */

int log_flush(log_streamer *s, core_error *err)
{
    if (s->n == 0)
        return 0;
    sync_log_chunk c = {s->n, s->first_index, s->time_s, s->values};
    int rc = s->fn(s->user, &c, err);
    s->first_index += (long long)s->n;
    s->n = 0;
    if (rc == SYNC_STREAM_STOP) {
        s->stopped = 1;
        return 1;
    }
    return rc ? -1 : 0;
}

int sync_log_stream(const sync_log_info *info, const int *columns, size_t n_selected,
                    double from_time_s, sync_log_chunk_fn fn, void *user, core_error *err)
{
    for (size_t j = 0; j < n_selected; j++)
        if (columns[j] < 0 || (size_t)columns[j] >= info->n_columns)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: column index %d out of range",
                                  info->path, columns[j]);
    log_streamer *s = calloc(1, sizeof *s);
    double *values = malloc(sizeof(double) * LOG_CHUNK_SAMPLES * (n_selected ? n_selected : 1));
    if (!s || !values) {
        free(s);
        free(values);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", info->path);
    }
    *s = (log_streamer){.info = info, .columns = columns, .n_selected = n_selected,
                    .from_time_s = from_time_s, .fn = fn, .user = user, .values = values};
    int rc;
    if (info->format == SYNC_LOG_DLOG)
        rc = log_dlog_stream(s, err);
    else
        rc = log_csv_stream(s, err);
    free(values);
    free(s);
    return rc;
}
