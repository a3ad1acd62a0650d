#include "app.h"
#include "core.h"

#include <stdio.h>

int app_cmd_sensing(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        printf("usage: smalab sensing ...  (interfaces.md §2)\n"
               "The sensing stage is not built yet.\n");
        return CORE_EXIT_OK;
    }
    return app_not_built("sensing", "sensing");
}
