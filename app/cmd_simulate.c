#include "app.h"
#include "core.h"

#include <stdio.h>

int app_cmd_simulate(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        printf("usage: smalab simulate ...  (interfaces.md §2)\n"
               "The model stage is not built yet.\n");
        return CORE_EXIT_OK;
    }
    return app_not_built("simulate", "model");
}
