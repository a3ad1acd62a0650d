#include "core.h"

/* Placeholder until the YAML loader lands (issue 2): refuses clearly. */
int core_actuator_load(core_actuator *a, const char *path, core_error *err)
{
    (void)a;
    return core_error_set(err, CORE_EXIT_FAILURE, "%s: actuator loading is not built yet", path);
}

int core_recording_load(core_recording *r, const char *path, core_error *err)
{
    (void)r;
    return core_error_set(err, CORE_EXIT_FAILURE, "%s: manifest loading is not built yet", path);
}

void core_recording_free(core_recording *r)
{
    core_actuator_free(&r->actuator);
}
