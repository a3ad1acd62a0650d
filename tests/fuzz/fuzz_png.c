/* libFuzzer target: the PNG reader the plot tests use to check figures
 * (any PNG path a user hands it is an outside file), read from memory
 * (fmemopen: no file system in the loop). */
#include "plot.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const uint8_t empty[1];
    FILE *fp = fmemopen((void *)(size ? data : empty), size, "rb"); /* read only */
    if (!fp)
        return 0;
    unsigned char *rgb = NULL;
    int w = 0, h = 0;
    core_error err;
    core_error_clear(&err);
    if (plot_png_read_rgb_stream(fp, "fuzz.png", &rgb, &w, &h, &err) == 0 && (w <= 0 || h <= 0))
        abort();
    fclose(fp);
    free(rgb);
    return 0;
}
