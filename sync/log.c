/* Power-log readers: .dlog (binary), N6705 CSV export, 14585A CSV export
 * (the decimated current scan is in current_scan.c). */
#include "sync.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/types.h>

#define CHUNK_SAMPLES 4096
#define CSV_MAX_HEADER_LINES 20
#define DLOG_MAX_HEADER (1L << 20) /* a .dlog header is a few kB of XML */

/* The log's bytes as a stream: the caller's buffer (sync_log_open_buffer)
 * or the file, which must be a regular one (not /dev/zero or a FIFO). */
static FILE *log_fopen(const sync_log_info *info, core_error *err)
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

/* --- column names ---------------------------------------------------------- */

static const char *stat_name(sync_statistic s)
{
    return s == SYNC_STAT_MIN ? "min" : s == SYNC_STAT_MAX ? "max" : "avg";
}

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

static void describe_column(sync_log_column *c, const char *name)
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

/* --- .dlog header ------------------------------------------------------------ */

/* The value after `<tag>` inside [from, to), or NULL. */
static const char *tag_value(const char *from, const char *to, const char *tag)
{
    size_t n = strlen(tag);
    for (const char *p = from; p && p + n <= to; p = memchr(p + 1, tag[0], (size_t)(to - p - 1)))
        if (*p == tag[0] && memcmp(p, tag, n) == 0)
            return p + n;
    return NULL;
}

static int tag_flag(const char *from, const char *to, const char *tag)
{
    const char *v = tag_value(from, to, tag);
    return v && v < to && atoi(v) != 0;
}

static int add_column(sync_log_info *info, int output, sync_quantity q, sync_statistic s,
                      core_error *err)
{
    if (info->n_columns == SYNC_LOG_MAX_COLUMNS)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: more than %d channels in the header",
                              info->path, SYNC_LOG_MAX_COLUMNS);
    sync_log_column *c = &info->columns[info->n_columns++];
    snprintf(c->name, sizeof c->name, "%s %s %d", q == SYNC_QUANTITY_CURRENT ? "Curr" : "Volt",
             stat_name(s), output);
    c->output = output;
    c->quantity = q;
    c->statistic = s;
    return 0;
}

static int dlog_columns(sync_log_info *info, const char *hdr, const char *end, core_error *err)
{
    const char *p = hdr;
    while ((p = tag_value(p, end, "<channel")) != NULL) {
        if (*p != ' ' && *p != '>')
            continue; /* <channels>, <channel_name>...: not a channel block */
        const char *close = tag_value(p, end, "</channel>");
        if (!close)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: <channel> without </channel>",
                                  info->path);
        const char *id = tag_value(p, close, "id=");
        while (id && id < close && (*id == '"' || *id == '\''))
            id++;
        int output = id && id < close ? atoi(id) : (int)info->n_columns + 1;
        int minmax = tag_flag(p, close, "<sense_minmax>");
        static const sync_quantity order[2] = {SYNC_QUANTITY_VOLTAGE, SYNC_QUANTITY_CURRENT};
        static const char *const tags[2] = {"<sense_volt>", "<sense_curr>"};
        for (int q = 0; q < 2; q++) {
            if (!tag_flag(p, close, tags[q]))
                continue;
            for (int s = 0; s < (minmax ? 3 : 1); s++)
                if (add_column(info, output, order[q], (sync_statistic)s, err))
                    return -1;
        }
        p = close;
    }
    if (info->n_columns == 0)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: .dlog header has no <channel> with <sense_volt>1 or "
                              "<sense_curr>1",
                              info->path);
    const char *tint = tag_value(hdr, end, "<tint>");
    char *stop = NULL;
    info->interval_s = tint ? strtod(tint, &stop) : NAN;
    if (!tint || stop == tint || !(info->interval_s > 0) || !isfinite(info->interval_s))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: .dlog header has no positive <tint> (sample interval, s)",
                              info->path);
    return 0;
}

/* Reads the header text up to and including the `</dlog>` line. */
static char *dlog_read_header(FILE *fp, const char *path, long long *header_end, core_error *err)
{
    size_t cap = 1 << 14, len = 0;
    char *buf = malloc(cap + 1);
    if (!buf) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        return NULL;
    }
    for (;;) {
        int c = fgetc(fp);
        if (c == EOF) {
            core_error_set(err, CORE_EXIT_FAILURE,
                           "%s: .dlog header ends without the line </dlog>", path);
            break;
        }
        if (len == cap) {
            if (cap >= (size_t)DLOG_MAX_HEADER) {
                core_error_set(err, CORE_EXIT_FAILURE,
                               "%s: no </dlog> line in the first %ld bytes", path,
                               DLOG_MAX_HEADER);
                break;
            }
            char *grown = realloc(buf, 2 * cap + 1);
            if (!grown) {
                core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
                break;
            }
            buf = grown;
            cap *= 2;
        }
        buf[len++] = (char)c;
        if (c == '\n' && ((len >= 8 && memcmp(buf + len - 8, "</dlog>\n", 8) == 0) ||
                          (len >= 9 && memcmp(buf + len - 9, "</dlog>\r\n", 9) == 0))) {
            buf[len] = '\0';
            *header_end = (long long)len;
            return buf;
        }
    }
    free(buf);
    return NULL;
}

static uint32_t be32(const unsigned char *b)
{
    return (uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3];
}

static int dlog_open(sync_log_info *info, FILE *fp, core_error *err)
{
    long long header_end = 0;
    char *hdr = dlog_read_header(fp, info->path, &header_end, err);
    if (!hdr)
        return -1;
    int rc = dlog_columns(info, hdr, hdr + header_end, err);
    free(hdr);
    if (rc)
        return -1;
    unsigned char count[8];
    if (fread(count, 1, 8, fp) != 8)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: file ends right after </dlog> (no sample data)", info->path);
    info->header_count = (long long)((uint64_t)be32(count) << 32 | be32(count + 4));
    info->data_offset = header_end + 8;
    if (fseeko(fp, 0, SEEK_END) != 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot seek: %s", info->path,
                              strerror(errno));
    long long size = (long long)ftello(fp);
    long long frame_bytes = 4LL * (long long)info->n_columns;
    long long data_bytes = size - info->data_offset;
    info->n_samples = data_bytes / frame_bytes;
    if (data_bytes % frame_bytes) {
        info->truncated_frame = 1;
        fprintf(stderr,
                "warning: %s: last sample frame is truncated (%lld of %lld bytes); dropped "
                "after sample %lld\n",
                info->path, data_bytes % frame_bytes, frame_bytes, info->n_samples);
    }
    long long values = info->n_samples * (long long)info->n_columns;
    if (info->header_count != info->n_samples && info->header_count != values)
        fprintf(stderr,
                "warning: %s: sample count after </dlog> reads %lld but the file holds %lld "
                "samples; using the file size\n",
                info->path, info->header_count, info->n_samples);
    if (info->n_samples == 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: .dlog holds no complete sample",
                              info->path);
    return 0;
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
        describe_column(&info->columns[info->n_columns], skip_space(fields[i]));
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

static int csv_open(sync_log_info *info, core_error *err)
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

static int log_open(sync_log_info *info, core_error *err)
{
    FILE *fp = log_fopen(info, err);
    if (!fp)
        return -1;
    char head[512];
    size_t got = fread(head, 1, sizeof head - 1, fp);
    head[got] = '\0';
    int rc;
    if (tag_value(head, head + got, "<dlog") || tag_value(head, head + got, "<?xml")) {
        info->format = SYNC_LOG_DLOG;
        rewind(fp);
        rc = dlog_open(info, fp, err);
        fclose(fp);
    } else {
        fclose(fp);
        rc = csv_open(info, err);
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

typedef struct streamer {
    const sync_log_info *info;
    const int *columns;
    size_t n_selected;
    double from_time_s;
    sync_log_chunk_fn fn;
    void *user;
    size_t n;
    long long first_index, next_index;
    double last_time;
    size_t last_line;
    int stopped;
    double time_s[CHUNK_SAMPLES];
    double *values;
} streamer;

static int flush(streamer *s, core_error *err)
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

static int dlog_stream(streamer *s, core_error *err)
{
    const sync_log_info *info = s->info;
    FILE *fp = log_fopen(info, err);
    if (!fp)
        return -1;
    long long start = 0;
    double first = s->from_time_s / info->interval_s;
    if (first >= (double)info->n_samples)
        start = info->n_samples;
    else if (first > 0)
        start = (long long)ceil(first - 1e-9);
    size_t ncol = info->n_columns;
    long long frame_bytes = 4LL * (long long)ncol;
    int rc = 0;
    if (fseeko(fp, (off_t)(info->data_offset + start * frame_bytes), SEEK_SET) != 0)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot seek to sample %lld", info->path,
                            start);
    unsigned char *raw = malloc((size_t)frame_bytes * CHUNK_SAMPLES);
    if (!raw && !rc)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", info->path);
    s->first_index = start;
    for (long long i = start; !rc && i < info->n_samples;) {
        long long want = info->n_samples - i < CHUNK_SAMPLES ? info->n_samples - i : CHUNK_SAMPLES;
        if (fread(raw, (size_t)frame_bytes, (size_t)want, fp) != (size_t)want) {
            rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: read error at sample %lld",
                                info->path, i);
            break;
        }
        for (long long k = 0; k < want && !rc; k++, i++) {
            s->time_s[s->n] = (double)i * info->interval_s;
            for (size_t j = 0; j < s->n_selected; j++) {
                uint32_t bits = be32(raw + (size_t)k * (size_t)frame_bytes + 4 * (size_t)s->columns[j]);
                float f;
                memcpy(&f, &bits, 4);
                if (!isfinite(f)) {
                    rc = core_error_set(err, CORE_EXIT_FAILURE,
                                        "%s: sample %lld, column \"%s\": value is %s, expected "
                                        "a finite number",
                                        info->path, i, info->columns[s->columns[j]].name,
                                        isnan(f) ? "NaN" : "infinite");
                    break;
                }
                s->values[s->n * s->n_selected + j] = f;
            }
            if (!rc && ++s->n == CHUNK_SAMPLES && (rc = flush(s, err)) != 0)
                break;
        }
    }
    if (!rc)
        rc = flush(s, err);
    free(raw);
    fclose(fp);
    return rc < 0 ? -1 : 0;
}

static int csv_field_value(const streamer *s, size_t line, const char *field, const char *column,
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
    streamer *s = user;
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
    if (++s->n == CHUNK_SAMPLES)
        return flush(s, err);
    return 0;
}

int sync_log_stream(const sync_log_info *info, const int *columns, size_t n_selected,
                    double from_time_s, sync_log_chunk_fn fn, void *user, core_error *err)
{
    for (size_t j = 0; j < n_selected; j++)
        if (columns[j] < 0 || (size_t)columns[j] >= info->n_columns)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: column index %d out of range",
                                  info->path, columns[j]);
    streamer *s = calloc(1, sizeof *s);
    double *values = malloc(sizeof(double) * CHUNK_SAMPLES * (n_selected ? n_selected : 1));
    if (!s || !values) {
        free(s);
        free(values);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", info->path);
    }
    *s = (streamer){.info = info, .columns = columns, .n_selected = n_selected,
                    .from_time_s = from_time_s, .fn = fn, .user = user, .values = values};
    int rc;
    if (info->format == SYNC_LOG_DLOG) {
        rc = dlog_stream(s, err);
    } else {
        rc = csv_read(info, 0, csv_stream_row, s, err);
        if (rc && s->stopped)
            rc = 0;
        else if (!rc)
            rc = flush(s, err) < 0 ? -1 : 0;
        if (!rc && s->next_index == 0)
            rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: no data row after the header (line %lld)",
                                info->path, info->data_offset);
    }
    free(values);
    free(s);
    return rc;
}
