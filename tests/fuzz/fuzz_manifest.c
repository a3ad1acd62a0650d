/* libFuzzer target: recording.yaml and actuator.yaml loading (core). Any
 * input must load or fail with a status-2 message naming file:line, never
 * crash or leak. */
#include "core.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static int write_input(const char *path, const uint8_t *data, size_t size)
{
    FILE *fp = fopen(path, "wb");
    if (!fp)
        return -1;
    fwrite(data, 1, size, fp);
    fclose(fp);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    snprintf(path, sizeof path, "/tmp/fuzz_manifest_%d.yaml", (int)getpid());
    if (write_input(path, data, size))
        return 0;
    core_error err;
    core_error_clear(&err);
    core_recording rec;
    if (core_recording_load(&rec, path, &err) == 0)
        core_recording_free(&rec);
    else if (err.status != CORE_EXIT_USAGE || !strstr(err.message, ".yaml"))
        __builtin_trap(); /* every manifest error is status 2 and names a file */
    core_error_clear(&err);
    core_actuator a;
    if (core_actuator_load(&a, path, &err) == 0)
        core_actuator_free(&a);
    else if (err.status != CORE_EXIT_USAGE)
        __builtin_trap();
    unlink(path);
    return 0;
}
