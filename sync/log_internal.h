/* log_internal.h — the power-log readers' shared parts (log.c, log_dlog.c,
 * log_csv.c); not part of the sync stage's interface (sync.h). */
#ifndef SMALAB_SYNC_LOG_INTERNAL_H
#define SMALAB_SYNC_LOG_INTERNAL_H

#include "sync.h"

#include <stdio.h>

#define LOG_CHUNK_SAMPLES 4096 /* samples per chunk handed to the caller */

/* One sync_log_stream: the caller's selection and callback, the chunk being
 * filled (n samples from index first_index) and, for CSV, the last row's
 * time and line (times must increase). */
typedef struct log_streamer {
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
    double time_s[LOG_CHUNK_SAMPLES];
    double *values;
} log_streamer;

/* The log's bytes as a stream: the caller's buffer (sync_log_open_buffer)
 * or the file, which must be a regular one (not /dev/zero or a FIFO). */
FILE *log_fopen(const sync_log_info *info, core_error *err);
/* Hands the chunk filled so far to the caller: 0, 1 when the caller stops
 * (SYNC_STREAM_STOP; s->stopped set), -1 on its error. */
int log_flush(log_streamer *s, core_error *err);
/* Quantity, statistic and output number of a CSV column from its name
 * ("Curr avg 3", "File1 Instrument A Channel 1 Current Avg"). */
void log_describe_column(sync_log_column *c, const char *name);

/* .dlog (log_dlog.c): does the file's start look like one; its header (the
 * stream at the file's start); its samples. */
int log_dlog_detect(const char *head, size_t n);
int log_dlog_open(sync_log_info *info, FILE *fp, core_error *err);
int log_dlog_stream(log_streamer *s, core_error *err);

/* N6705 / 14585A CSV exports (log_csv.c): the preamble and column header;
 * the rows, as chunks (-1 also when no data row follows the header). */
int log_csv_open(sync_log_info *info, core_error *err);
int log_csv_stream(log_streamer *s, core_error *err);

#endif
