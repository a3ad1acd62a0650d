/* libFuzzer target: the two outside inputs of `smalab simulate` — the
 * waveform spec grammar and the `--current FILE.csv` reader. The first byte
 * picks which; neither may crash, leak or yield a non-finite current. The
 * CSV is read from memory (fmemopen: no file system in the loop). */
#include "model.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void fuzz_spec(const uint8_t *data, size_t size)
{
    char spec[512];
    size_t n = size < sizeof spec - 1 ? size : sizeof spec - 1;
    memcpy(spec, data, n);
    spec[n] = '\0';
    model_drive d;
    core_error err;
    core_error_clear(&err);
    if (model_drive_parse(&d, spec, &err) == 0) {
        for (double t = -1.0; t < 100.0; t += 7.3)
            if (!isfinite(model_drive_current(&d, t)))
                abort();
    }
}

static void fuzz_csv(const uint8_t *data, size_t size)
{
    static const uint8_t empty[1];
    FILE *fp = fmemopen((void *)(size ? data : empty), size, "rb"); /* read only */
    if (!fp)
        return;
    core_error err;
    core_error_clear(&err);
    core_series *s = model_drive_read_csv_stream(fp, "current.csv", &err);
    fclose(fp);
    if (s) {
        for (size_t i = 0; i < s->n; i++)
            if (!isfinite(s->time_s[i]) || !isfinite(s->value[i]))
                abort();
        core_series_destroy(s);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    if (data[0] & 1)
        fuzz_spec(data + 1, size - 1);
    else
        fuzz_csv(data + 1, size - 1);
    return 0;
}
