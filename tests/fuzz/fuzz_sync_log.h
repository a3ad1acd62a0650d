/* The body shared by the three power-log fuzz targets (sync): any input,
 * read from memory (sync_log_open_buffer: no file system in the loop), must
 * read or fail with a message naming the file, never crash or leak. */
#ifndef SMALAB_FUZZ_SYNC_LOG_H
#define SMALAB_FUZZ_SYNC_LOG_H

#include "sync.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static int fuzz_count_chunk(void *user, const sync_log_chunk *c, core_error *err)
{
    (void)err;
    size_t *n = user;
    *n += c->n;
    for (size_t i = 0; i < c->n; i++)
        if (!isfinite(c->time_s[i]))
            __builtin_trap(); /* the readers promise finite times */
    return 0;
}

static void fuzz_expect_named(const core_error *err, const char *path)
{
    if (!strstr(err->message, path))
        __builtin_trap(); /* every error names the file */
}

static int fuzz_sync_log(const char *tag, const uint8_t *data, size_t size)
{
    char name[64];
    snprintf(name, sizeof name, "fuzz.%s", tag);
    sync_log_info info;
    core_error err;
    core_error_clear(&err);
    if (sync_log_open_buffer(&info, data, size, name, &err) != 0) {
        fuzz_expect_named(&err, name);
        return 0;
    }
    int cols[SYNC_LOG_MAX_COLUMNS];
    for (size_t j = 0; j < info.n_columns; j++)
        cols[j] = (int)j;
    size_t n = 0;
    if (sync_log_stream(&info, cols, info.n_columns, -INFINITY, fuzz_count_chunk, &n, &err))
        fuzz_expect_named(&err, name);
    core_error_clear(&err);
    double zero, first, last;
    sync_waveform_start ws;
    if (sync_log_zero(&info, 0, CORE_LOG_ZERO_WAVEFORM, 0, &zero, &ws, &first, &last, &err) == 0) {
        if (!isfinite(zero))
            __builtin_trap();
    }
    return 0;
}

#endif
