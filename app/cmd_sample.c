#include "app.h"
#include "core.h"

#include <stdio.h>

int app_cmd_sample(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        printf("usage: smalab sample ...  (interfaces.md §2)\n"
               "The samples stage is not built yet.\n");
        return CORE_EXIT_OK;
    }
    return app_not_built("sample", "samples");
}
