/* libFuzzer target: the PNG reader the plot tests use to check figures
 * (any PNG path a user hands it is an outside file). */
#include "plot.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    snprintf(path, sizeof path, "/tmp/smalab-fuzz-png-%ld.png", (long)getpid());
    FILE *fp = fopen(path, "wb");
    if (!fp)
        return 0;
    fwrite(data, 1, size, fp);
    fclose(fp);
    unsigned char *rgb = NULL;
    int w = 0, h = 0;
    core_error err;
    core_error_clear(&err);
    if (plot_png_read_rgb(path, &rgb, &w, &h, &err) == 0 && (w <= 0 || h <= 0))
        abort();
    free(rgb);
    remove(path);
    return 0;
}
