#include "app.h"
#include "core.h"

int app_simulate_beam(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    return app_not_built("simulate", "beam model");
}
