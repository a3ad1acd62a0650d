/* core_module_function: loads the build tree's commands module and finds a
 * command in it; a missing module or symbol is an error naming it. */
#include "check.h"
#include "core.h"

#include <stdlib.h>
#include <string.h>

int main(void)
{
    core_error err;
    core_error_clear(&err);
    core_module_fn fn = core_module_function("smalab_commands", "app_cmd_track", &err);
    check_true("the commands module loads from the build tree and has app_cmd_track", fn != NULL);
    if (!fn)
        printf("  %s\n", err.message);
    core_error_clear(&err);
    check_true("the same module a second time (kept loaded)",
               core_module_function("smalab_commands", "app_cmd_run", &err) != NULL);
    core_error_clear(&err);
    check_true("a missing function: NULL",
               core_module_function("smalab_commands", "no_such_function", &err) == NULL);
    check_true("  ...status 1, message names it",
               err.status == CORE_EXIT_FAILURE && strstr(err.message, "no_such_function"));
    core_error_clear(&err);
    setenv("SMALAB_MODULE_DIR", "/nonexistent", 1);
    check_true("a missing module: NULL",
               core_module_function("smalab_no_such_module", "f", &err) == NULL);
    check_true("  ...message names the module and the places searched",
               strstr(err.message, "smalab_no_such_module.so") && strstr(err.message, "/nonexistent"));
    printf("  (message: %s)\n", err.message);
    return check_exit_status();
}
