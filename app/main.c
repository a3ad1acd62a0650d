/* smalab — from an SMA actuator lab recording to scores and figures. */
#include "app.h"
#include "core.h"

#include <malloc.h>
#include <stdio.h>
#include <string.h>

/* The commands that live in the commands module (app.h): loaded only when
 * one of them runs. */
static int cmd_run(int argc, char **argv) { return app_run_module_command("app_cmd_run", argc, argv); }
static int cmd_track(int argc, char **argv) { return app_run_module_command("app_cmd_track", argc, argv); }
static int cmd_sync(int argc, char **argv) { return app_run_module_command("app_cmd_sync", argc, argv); }
static int cmd_sensing(int argc, char **argv) { return app_run_module_command("app_cmd_sensing", argc, argv); }
static int cmd_sample(int argc, char **argv) { return app_run_module_command("app_cmd_sample", argc, argv); }
static int cmd_fit(int argc, char **argv) { return app_run_module_command("app_cmd_fit", argc, argv); }

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command COMMANDS[] = {
    {"run", cmd_run, "the whole job: track, sync, model, sensing, score, plots, report"},
    {"track", cmd_track, "markers only (markers.csv, xypts.csv, calibration.json)"},
    {"sync", cmd_sync, "LED + power-log alignment only (sync.json, signals.csv)"},
    {"simulate", app_cmd_simulate, "the actuator model alone (model.csv, sma_state.csv)"},
    {"sensing", cmd_sensing, "voltage self-sensing: train / predict"},
    {"sample", cmd_sample, "write a synthetic recording in the real formats"},
    {"fit", cmd_fit, "identify the as-built actuator's parameters from recordings"},
};

static void usage(FILE *out)
{
    fprintf(out, "usage: smalab COMMAND [ARGS...]   (smalab COMMAND --help for details)\n\n");
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        fprintf(out, "  %-9s %s\n", COMMANDS[i].name, COMMANDS[i].summary);
    fprintf(out, "\nExit status: 0 success, 2 bad usage or manifest, 1 any other failure.\n");
}

int main(int argc, char **argv)
{
    /* Byte-identical videos: libx264's AVX-512 code reads a little of its
     * own uninitialised frame buffers (~450 KB blocks). glibc serves such
     * blocks from fresh zeroed mmap pages only while its mmap threshold
     * stays put; pinning it keeps a second encoder in this process from
     * getting recycled heap memory (measured: 3 of 3 identical files
     * instead of 3 different ones). */
    mallopt(M_MMAP_THRESHOLD, 128 * 1024);
    if (argc < 2) {
        usage(stderr);
        return CORE_EXIT_USAGE;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return CORE_EXIT_OK;
    }
    for (size_t i = 0; i < sizeof COMMANDS / sizeof COMMANDS[0]; i++)
        if (!strcmp(argv[1], COMMANDS[i].name))
            return COMMANDS[i].run(argc - 1, argv + 1);
    fprintf(stderr, "smalab: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return CORE_EXIT_USAGE;
}
