/* module.c — core_module_function: dlopen of our own MODULE libraries, so
 * that a subcommand loads the heavy shared libraries (FFmpeg, OSMesa/LLVM,
 * XGBoost, OpenCV) only when it needs them: `smalab --help` or `simulate`
 * start without mapping ~150 libraries. */
#include "core.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef SMALAB_BUILD_MODULE_DIR
#define SMALAB_BUILD_MODULE_DIR ""
#endif

enum { MAX_MODULES = 8 };

/* Loaded modules, for the life of the process (dlopen keeps its own count;
 * this only avoids searching the file system again). */
static struct {
    char name[64];
    void *handle;
} loaded[MAX_MODULES];
static int n_loaded;
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

/* The folder of the running executable ("" when unknown). */
static void exe_dir(char *out, size_t size)
{
    out[0] = '\0';
    if (size < 2)
        return;
    ssize_t n = readlink("/proc/self/exe", out, size - 1);
    if (n <= 0) {
        out[0] = '\0';
        return;
    }
    out[n] = '\0';
    char *slash = strrchr(out, '/');
    if (slash)
        *slash = '\0';
}

static void *open_module(const char *name, core_error *err)
{
    char dirs[3][1024];
    const char *env = getenv("SMALAB_MODULE_DIR");
    snprintf(dirs[0], sizeof dirs[0], "%.1000s", env ? env : "");
    char exe[1000];
    exe_dir(exe, sizeof exe);
    snprintf(dirs[1], sizeof dirs[1], "%.1000s%s", exe, exe[0] ? "/lib" : "");
    snprintf(dirs[2], sizeof dirs[2], "%.1000s", SMALAB_BUILD_MODULE_DIR);
    char reason[512] = "not found";
    for (int i = 0; i < 3; i++) {
        if (!dirs[i][0])
            continue;
        char path[1200];
        snprintf(path, sizeof path, "%.1000s/%.100s.so", dirs[i], name);
        if (access(path, F_OK) != 0)
            continue;
        void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
        if (h)
            return h;
        const char *why = dlerror();
        snprintf(reason, sizeof reason, "%s", why ? why : "dlopen failed");
        break;
    }
    core_error_set(err, CORE_EXIT_FAILURE,
                   "cannot load module %.100s.so (%.300s; searched $SMALAB_MODULE_DIR '%s', '%s', "
                   "'%s'): rebuild smalab (cmake --build build) or install the module next to "
                   "the program",
                   name, reason, dirs[0], dirs[1], dirs[2]);
    return NULL;
}

core_module_fn core_module_function(const char *name, const char *symbol, core_error *err)
{
    pthread_mutex_lock(&lock);
    void *h = NULL;
    for (int i = 0; i < n_loaded && !h; i++)
        if (!strcmp(loaded[i].name, name))
            h = loaded[i].handle;
    if (!h && (h = open_module(name, err)) && n_loaded < MAX_MODULES) {
        snprintf(loaded[n_loaded].name, sizeof loaded[n_loaded].name, "%s", name);
        loaded[n_loaded++].handle = h;
    }
    pthread_mutex_unlock(&lock);
    if (!h)
        return NULL;
    core_module_fn fn;
    void *sym = dlsym(h, symbol);
    if (!sym) {
        core_error_set(err, CORE_EXIT_FAILURE, "module %.100s.so has no function %.100s", name,
                       symbol);
        return NULL;
    }
    memcpy(&fn, &sym, sizeof fn); /* POSIX: dlsym's object pointer is the function */
    return fn;
}
