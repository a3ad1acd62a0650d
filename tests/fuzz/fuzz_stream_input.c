/* libFuzzer target: the stdin of `smalab sensing predict MODEL --stream`
 * (app/stream_input.c): its header (signals.csv-style names, or a power-log
 * export's preamble and column header, read by sync) and its data lines, all
 * from memory as cmd_sensing.c reads them. The first byte picks the
 * --channels mapping. Nothing may crash, leak or read past a line's fields. */
#include "app.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

static const char *const channel_specs[] = {
    NULL, /* no --channels: an export header is refused */
    "current=1,total=1",
    "current=1,total=2,tap1=3,tap2=4",
    "current=Curr avg 3,total=Volt avg 4",
    "current=File1 Instrument A Channel 1 Current Avg,total=2",
};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    core_error err;
    core_error_clear(&err);
    app_stream_channels ch;
    memset(&ch, 0, sizeof ch);
    const char *spec = channel_specs[data[0] % (sizeof channel_specs / sizeof *channel_specs)];
    if (spec && app_stream_channels_parse(spec, &ch, &err))
        __builtin_trap(); /* the specs above are valid */
    static const uint8_t empty[1];
    FILE *fp = fmemopen((void *)(size > 1 ? data + 1 : empty), size - 1, "rb");
    if (!fp)
        return 0;
    app_stream_input in;
    if (app_stream_input_open(&in, fp, &ch, &err) == 0) {
        char line[APP_STREAM_LINE_MAX + 1];
        double v[APP_STREAM_MAX_COLUMNS];
        int got;
        while ((got = app_stream_read_line(fp, line, &err)) != 0) {
            if (got > 0 && app_stream_input_values(&in, line, v, &err) == 0 && in.n_columns == 0)
                __builtin_trap(); /* a parsed sample has at least its time */
            core_error_clear(&err);
        }
    }
    fclose(fp);
    return 0;
}
