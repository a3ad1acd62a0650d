/* module_calls.c — the program's side of the commands module (app.h): the
 * calls that cross into smalab_commands.so. Linked into the program only;
 * the module has the real functions. */
#include "app.h"
#include "core.h"

#include <stdio.h>

int app_run_module_command(const char *symbol, int argc, char **argv)
{
    core_error err;
    core_error_clear(&err);
    int (*fn)(int, char **) =
        (int (*)(int, char **))core_module_function(APP_COMMANDS_MODULE, symbol, &err);
    if (!fn) {
        fprintf(stderr, "smalab %s: %s\n", argv[0], err.message);
        return CORE_EXIT_FAILURE;
    }
    return fn(argc, argv);
}

int app_sweep_png(const char *path, const char *title, const app_sweep_curve *curves, size_t n,
                  core_error *err)
{
    int (*fn)(const char *, const char *, const app_sweep_curve *, size_t, core_error *) =
        (int (*)(const char *, const char *, const app_sweep_curve *, size_t, core_error *))
            core_module_function(APP_COMMANDS_MODULE, "app_sweep_png", err);
    return fn ? fn(path, title, curves, n, err) : -1;
}
