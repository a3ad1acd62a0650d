/* libFuzzer target: the sensing stage's outside files — the signals /
 * markers tables it reads and a saved model's sensing_model.json. The first
 * byte picks which. Neither may crash or leak. */
#include "sensing.h"

#include <stdint.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

static int write_file(const char *path, const uint8_t *data, size_t size)
{
    FILE *fp = fopen(path, "wb");
    if (!fp)
        return -1;
    fwrite(data, 1, size, fp);
    return fclose(fp);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;
    core_error err;
    core_error_clear(&err);
    if (data[0] & 1) { /* the table from memory (fmemopen: no file system) */
        static const uint8_t empty[1];
        FILE *fp = fmemopen((void *)(size > 1 ? data + 1 : empty), size - 1, "rb");
        sensing_table t;
        if (fp && sensing_table_read_stream(fp, "signals.csv", &t, &err) == 0)
            sensing_table_free(&t);
        if (fp)
            fclose(fp);
        return 0;
    }
    /* sensing_model_load reads a folder: the saved model goes through /tmp */
    char dir[64], path[128];
    snprintf(dir, sizeof dir, "/tmp/smalab-fuzz-sensing-%ld", (long)getpid());
    mkdir(dir, 0700);
    snprintf(path, sizeof path, "%s/sensing_model.json", dir);
    if (write_file(path, data + 1, size - 1) == 0)
        sensing_model_destroy(sensing_model_load(dir, &err));
    remove(path);
    return 0;
}
