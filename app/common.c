#include "app.h"
#include "core.h"

#include <stdio.h>
#include <string.h>

int app_not_built(const char *name, const char *stage)
{
    fprintf(stderr, "smalab %s: the %s stage is not built yet\n", name, stage);
    return CORE_EXIT_FAILURE;
}

int app_wants_help(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help"))
            return 1;
    return 0;
}
