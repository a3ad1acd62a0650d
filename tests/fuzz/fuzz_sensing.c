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
    char dir[64], path[128];
    snprintf(dir, sizeof dir, "/tmp/smalab-fuzz-sensing-%ld", (long)getpid());
    mkdir(dir, 0700);
    core_error err;
    core_error_clear(&err);
    if (data[0] & 1) {
        snprintf(path, sizeof path, "%s/signals.csv", dir);
        if (write_file(path, data + 1, size - 1) == 0) {
            sensing_table t;
            if (sensing_table_read(path, &t, &err) == 0)
                sensing_table_free(&t);
        }
    } else {
        snprintf(path, sizeof path, "%s/sensing_model.json", dir);
        if (write_file(path, data + 1, size - 1) == 0)
            sensing_model_destroy(sensing_model_load(dir, &err));
    }
    remove(path);
    return 0;
}
