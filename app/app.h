/* app.h — the `smalab` program's subcommands (interfaces.md §2).
 *
 * Each subcommand is `int app_cmd_NAME(int argc, char **argv)` with argv[0]
 * the subcommand name; it returns the process exit status (CORE_EXIT_*),
 * prints its errors to stderr and its progress to stderr.
 */
#ifndef SMALAB_APP_H
#define SMALAB_APP_H

int app_cmd_run(int argc, char **argv);
int app_cmd_track(int argc, char **argv);
int app_cmd_sync(int argc, char **argv);
int app_cmd_simulate(int argc, char **argv);
int app_cmd_sensing(int argc, char **argv);
int app_cmd_sample(int argc, char **argv);

/* `smalab simulate` for beam actuators (unimorph, series), argv as for
 * app_cmd_simulate; called by app_cmd_simulate (app/cmd_simulate_beam.c). */
int app_simulate_beam(int argc, char **argv);

/* Prints "smalab NAME: the STAGE stage is not built yet" and returns 1:
 * what a subcommand says until its stage exists. */
int app_not_built(const char *name, const char *stage);

/* Returns 1 when argv holds -h or --help. */
int app_wants_help(int argc, char **argv);

#endif
