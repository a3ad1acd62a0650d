/* The Keysight N6705 binary datalog (.dlog): its XML header (channels,
 * <tint>), the sample count after </dlog> checked against the file size,
 * and big-endian float frames streamed in chunks. */
#include "log_internal.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#define DLOG_MAX_HEADER (1L << 20) /* a .dlog header is a few kB of XML */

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

int log_dlog_detect(const char *head, size_t n)
{
    return tag_value(head, head + n, "<dlog") || tag_value(head, head + n, "<?xml");
}

static const char *stat_name(sync_statistic s)
{
    return s == SYNC_STAT_MIN ? "min" : s == SYNC_STAT_MAX ? "max" : "avg";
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

int log_dlog_open(sync_log_info *info, FILE *fp, core_error *err)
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

/* --- streaming ------------------------------------------------------------------ */

int log_dlog_stream(log_streamer *s, core_error *err)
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
    unsigned char *raw = malloc((size_t)frame_bytes * LOG_CHUNK_SAMPLES);
    if (!raw && !rc)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", info->path);
    s->first_index = start;
    for (long long i = start; !rc && i < info->n_samples;) {
        long long want = info->n_samples - i < LOG_CHUNK_SAMPLES ? info->n_samples - i : LOG_CHUNK_SAMPLES;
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
            if (!rc && ++s->n == LOG_CHUNK_SAMPLES && (rc = log_flush(s, err)) != 0)
                break;
        }
    }
    if (!rc)
        rc = log_flush(s, err);
    free(raw);
    fclose(fp);
    return rc < 0 ? -1 : 0;
}
