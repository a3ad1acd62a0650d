/* The body shared by the three power-log fuzz targets (sync): any input,
 * read from memory (sync_log_open_buffer: no file system in the loop), must
 * read or fail with a message naming the file, never crash or leak.
 * Every input is opened, streamed and scanned (the log zero at the trigger);
 * the waveform-start fit runs on a share of the inputs only. */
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

/* The waveform-start fit is a nested search of ~2000 evaluations over the
 * log's samples: under the fuzzer's instrumentation ~8 ms for a log of 32
 * samples and ~130 ms for one of 512, against ~50 us for the parse. It runs
 * on 1 input in FUZZ_FIT_SHARE x (1 + samples / 16), a share that shrinks
 * as the log grows so that the fit costs each execution ~50 us on average,
 * chosen by a hash of the bytes (the same input always takes the same path,
 * so a crash reproduces); the parser runs at full rate. FUZZ_FIT_SHARE=0 at
 * build time fuzzes the fit on every input that opens. */
#ifndef FUZZ_FIT_SHARE
#define FUZZ_FIT_SHARE 64
#endif

static int fuzz_runs_fit(const uint8_t *data, size_t size, size_t samples)
{
    uint32_t h = 2166136261u; /* FNV-1a */
    for (size_t i = 0; i < size; i++)
        h = (h ^ data[i]) * 16777619u;
    return FUZZ_FIT_SHARE == 0 || h % (FUZZ_FIT_SHARE * (1 + samples / 16)) == 0;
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
    core_log_zero_mode mode =
        fuzz_runs_fit(data, size, n) ? CORE_LOG_ZERO_WAVEFORM : CORE_LOG_ZERO_TRIGGER;
    if (sync_log_zero(&info, 0, mode, 0, &zero, &ws, &first, &last, &err) == 0) {
        if (!isfinite(zero) || !(first <= zero && zero <= last))
            __builtin_trap();
    } else {
        fuzz_expect_named(&err, name);
    }
    return 0;
}

#endif
