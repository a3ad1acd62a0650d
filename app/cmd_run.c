/* cmd_run.c — `smalab run DIR... [-o OUT] [-j N]`: the whole job, for one
 * or many recordings.
 *
 * Each recording runs in its own child process (fork/waitpid), at most N at
 * a time: a recording that fails (or crashes) is reported and the others
 * finish. Exit status: one recording, its own status (2 bad manifest, 1 any
 * other failure); several, 1 when any failed.
 */
#include "app.h"
#include "campaign.h"
#include "core.h"
#include "pipeline_overlay.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static const char USAGE[] =
    "usage: smalab run DIR... [-o OUT] [-j N] [--overlay] [--allow-truncated]\n"
    "                  [--actuator FILE]\n"
    "\n"
    "Runs the whole job on each recording folder DIR (or manifest file):\n"
    "track + sync (one decoding pass over the video) -> model driven by the synced\n"
    "current -> sensing (when recording.yaml names a sensing_model) -> score ->\n"
    "plots -> report.md. Outputs: docs/outputs.md.\n"
    "\n"
    "  -o OUT   output folder (default DIR/out); with several recordings each\n"
    "           writes into OUT/<name of its folder> (-<position> added when two\n"
    "           folders have the same name)\n"
    "  -j N     recordings processed in parallel (default 1); the cores are\n"
    "           shared out between their video decoders\n"
    "  --actuator FILE  run with this actuator file instead of the one recording.yaml\n"
    "           names (the fitted OUT/actuator.yaml of `smalab fit`, a variant)\n"
    "  With several recordings and -o OUT, also OUT/campaign.csv and campaign.md:\n"
    "           one row per recording (a failed one with its error), updated by\n"
    "           later runs into the same OUT (docs/outputs.md)\n"
    "  --overlay  also write OUT/overlay.mp4: the video with the tracked markers\n"
    "           (sky-blue rings) and the model's beam (vermillion line: the clamp,\n"
    "           then the model at each marker's arc length) on every frame;\n"
    "           frames outside the power log, and linear actuators, show the\n"
    "           markers only. H.264 at the capture rate (of the first segment\n"
    "           for a multi-rate video), so it plays in real time. It costs a\n"
    "           SECOND decoding pass after the model: the beam needs the sync\n"
    "           result of the whole first pass, and drawing in that pass would\n"
    "           mean holding every frame in memory until the sync is known\n"
    "           (docs/overlay.md).\n"
    "  --allow-truncated  a video whose decoding fails at frame N (damaged or cut\n"
    "           file) is used up to frame N-1, with a warning and the count in\n"
    "           report.md; without it that is an error (exit 1) naming the video\n"
    "           and the frame\n"
    "\n"
    "Exit status: 0 all done; 2 bad usage or manifest (one recording);\n"
    "1 any other failure, or any failed recording among several.\n";

/* The last path component of `dir` (trailing slashes ignored). */
static void folder_name(const char *dir, char *out, size_t cap)
{
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/')
        len--;
    size_t start = len;
    while (start > 0 && dir[start - 1] != '/')
        start--;
    snprintf(out, cap, "%.*s", (int)(len - start), dir + start);
}

/* Where recording `i` of a batch writes under OUT: its folder name, with
 * "-<i+1>" added when an earlier recording has the same folder name. */
static void batch_subdir(const app_args *a, int i, char *out, size_t cap)
{
    char mine[1024], other[1024];
    folder_name(a->positional[i], mine, sizeof mine);
    for (int j = 0; j < i; j++) {
        folder_name(a->positional[j], other, sizeof other);
        if (!strcmp(mine, other)) {
            snprintf(out, cap, "%s/%s-%d", a->out, mine, i + 1);
            return;
        }
    }
    snprintf(out, cap, "%s/%s", a->out, mine);
}

/* --actuator FILE: replaces the recording's actuator (status 2 when it
 * does not load). */
static int replace_actuator(core_recording *rec, const char *path, core_error *err)
{
    core_actuator a;
    if (core_actuator_load(&a, path, err))
        return err->status;
    core_actuator_free(&rec->actuator);
    rec->actuator = a;
    fprintf(stderr, "smalab run: %s: actuator from %s\n", rec->name, path);
    return 0;
}

/* The first failed stage of `sum` as "stage: message" into `why`. */
static void first_failure(const app_run_summary *sum, char *why, size_t cap)
{
    for (int s = 0; s < APP_STAGE_COUNT; s++)
        if (sum->stages[s].state == APP_STATE_FAILED) {
            snprintf(why, cap, "%s: %.1000s", app_stage_name((app_stage)s), sum->stages[s].note);
            return;
        }
}

/* Recording `i` of `a`, start to end, with the actuator of `actuator_override`
 * (--actuator FILE) when not NULL; returns its exit status and, when it
 * failed, the reason in `why` (capacity `cap`). */
static int run_one(const app_args *a, const app_run_options *opt, const char *actuator_override,
                   int i, char *why, size_t cap)
{
    const char *dir = a->positional[i];
    core_recording rec;
    core_error err;
    core_error_clear(&err);
    why[0] = 0;
    if (core_recording_load(&rec, dir, &err)) {
        snprintf(why, cap, "%s", err.message);
        return app_fail("run", &err);
    }
    int status;
    if (actuator_override && replace_actuator(&rec, actuator_override, &err)) {
        snprintf(why, cap, "%s", err.message);
        core_recording_free(&rec);
        return app_fail("run", &err);
    }
    if (rec.sensing_model_path[0] && app_sensing_check(rec.sensing_model_path, &rec, &err)) {
        snprintf(why, cap, "sensing: %s", err.message);
        core_recording_free(&rec);
        return app_fail("run", &err);
    }
    app_run_summary *sum = calloc(1, sizeof *sum); /* large (its warnings): not on the stack */
    if (!sum) {
        snprintf(why, cap, "out of memory");
        fprintf(stderr, "smalab run: %s: out of memory\n", dir);
        core_recording_free(&rec);
        return CORE_EXIT_FAILURE;
    }
    snprintf(sum->recording, sizeof sum->recording, "%s", dir);
    char out[4096], sub[2100];
    if (a->out && a->n_positional > 1)
        batch_subdir(a, i, sub, sizeof sub);
    status = app_output_dir("run", rec.dir, a->out && a->n_positional > 1 ? sub : a->out, out,
                            sizeof out);
    if (status == 0)
        status = app_pipeline_run_with(&rec, out, opt, sum);
    if (status)
        first_failure(sum, why, cap);
    free(sum);
    core_recording_free(&rec);
    return status;
}

/* Status of a finished child, as an exit status (a crash is a failure). */
static int child_status(int wstatus)
{
    if (WIFEXITED(wstatus))
        return WEXITSTATUS(wstatus);
    return CORE_EXIT_FAILURE;
}

/* `flag` anywhere among the options (not as the value of -o or -j). */
static int has_flag(int argc, char **argv, const char *flag)
{
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") || !strcmp(argv[i], "--output") || !strcmp(argv[i], "-j") ||
            !strcmp(argv[i], "--jobs"))
            i++;
        else if (!strcmp(argv[i], flag))
            return 1;
    }
    return 0;
}

int app_cmd_run(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        fputs(USAGE, stdout);
        return CORE_EXIT_OK;
    }
    /* --actuator FILE is taken out before the shared parser sees the rest. */
    char *kept[APP_MAX_INPUTS + 16];
    const char *actuator_override = NULL; /* --actuator FILE */
    int n_kept = 0;
    for (int i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "--actuator")) {
            if (i + 1 >= argc)
                return app_usage_error("run", "--actuator needs a FILE");
            actuator_override = argv[++i];
        } else if (n_kept < APP_MAX_INPUTS + 15) {
            kept[n_kept++] = argv[i];
        }
    }
    kept[n_kept] = NULL;
    argc = n_kept;
    argv = kept;
    static const char *const own_flags[] = {"--overlay", "--allow-truncated", NULL};
    app_args args;
    if (app_parse_args("run", argc, argv, own_flags, 0, &args))
        return CORE_EXIT_USAGE;
    if (args.n_positional == 0)
        return app_usage_error("run", "expected at least one recording folder");
    int n = args.n_positional, several = n > 1;
    app_run_options opt = {.overlay = has_flag(argc, argv, "--overlay")};
    opt.video.allow_truncated = has_flag(argc, argv, "--allow-truncated");
    opt.video.decoder_threads = app_decoder_threads(args.jobs < n ? args.jobs : n);
    char why[1200];
    if (!several)
        return run_one(&args, &opt, actuator_override, 0, why, sizeof why);
    app_campaign_entry *entries = calloc((size_t)n, sizeof *entries); /* large: not on the stack */
    if (!entries) {
        fprintf(stderr, "smalab run: out of memory for %d recordings\n", n);
        return CORE_EXIT_FAILURE;
    }
    int fds[APP_MAX_INPUTS];

    pid_t pids[APP_MAX_INPUTS];
    int status[APP_MAX_INPUTS];
    int next = 0, running = 0, failed = 0;
    while (next < n || running > 0) {
        if (next < n && running < args.jobs) {
            fflush(NULL);
            int fd[2];
            if (pipe(fd))
                fd[0] = fd[1] = -1;
            pid_t pid = fork();
            if (pid == 0) { /* the child's failure reaches the campaign through the pipe */
                int st = run_one(&args, &opt, actuator_override, next, why, sizeof why);
                if (fd[1] >= 0 && write(fd[1], why, strlen(why)) < 0)
                    st = st ? st : CORE_EXIT_FAILURE;
                exit(st);
            }
            if (fd[1] >= 0)
                close(fd[1]);
            fds[next] = fd[0];
            if (pid < 0) {
                perror("smalab run: fork");
                status[next] = CORE_EXIT_FAILURE;
                pids[next++] = -1;
                continue;
            }
            pids[next++] = pid;
            running++;
            continue;
        }
        int ws;
        pid_t done = waitpid(-1, &ws, 0);
        if (done < 0)
            break;
        for (int i = 0; i < next; i++)
            if (pids[i] == done) {
                status[i] = child_status(ws);
                pids[i] = 0;
                running--;
            }
    }
    for (int i = 0; i < n; i++) {
        fprintf(stderr, "smalab run: %s: %s\n", args.positional[i],
                status[i] == 0 ? "done" : status[i] == CORE_EXIT_USAGE ? "bad manifest" : "failed");
        failed += status[i] != 0;
        app_campaign_entry *e = &entries[i];
        e->recording = args.positional[i];
        e->status = status[i];
        ssize_t got = fds[i] >= 0 ? read(fds[i], e->error, sizeof e->error - 1) : 0;
        e->error[got > 0 ? got : 0] = 0;
        if (fds[i] >= 0)
            close(fds[i]);
        if (args.out)
            batch_subdir(&args, i, e->out_dir, sizeof e->out_dir);
    }
    core_error err;
    core_error_clear(&err);
    struct timespec t0, t1, c0, c1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    int campaign_failed = args.out && app_campaign_write(args.out, entries, (size_t)n, &err);
    free(entries);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    double took = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double cpu = (double)(c1.tv_sec - c0.tv_sec) + 1e-9 * (double)(c1.tv_nsec - c0.tv_nsec);
    if (campaign_failed)
        fprintf(stderr, "smalab run: campaign summary: %s\n", err.message);
    else if (args.out)
        fprintf(stderr, "smalab run: campaign summary: %s/campaign.csv, campaign.md (%.2f s, "
                "%.2f s CPU)\n", args.out, took, cpu);
    fprintf(stderr, "smalab run: %d of %d recordings done\n", n - failed, n);
    return failed || campaign_failed ? CORE_EXIT_FAILURE : CORE_EXIT_OK;
}
