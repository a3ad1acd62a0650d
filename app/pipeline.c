/* pipeline.c — one recording through every stage of `smalab run`.
 *
 * The stages do the work; this file only wires them in order, times them
 * and records what each did. A stage whose library is not built yet is
 * recorded as "unavailable" (the run then fails with status 1, never a
 * silent success); a stage the recording does not ask for (sensing without a
 * trained model) is "skipped".
 */
#include "app.h"
#include "core.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

static const char *const STAGE_NAMES[APP_STAGE_COUNT] = {"track", "sync",  "model", "sensing",
                                                         "score", "plot", "report"};

const char *app_stage_name(app_stage s)
{
    return s < APP_STAGE_COUNT ? STAGE_NAMES[s] : "?";
}

const char *app_stage_state_name(app_stage_state s)
{
    static const char *const names[] = {"not reached", "done", "skipped", "not built", "failed"};
    return s <= APP_STATE_FAILED ? names[s] : "?";
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void set_state(app_run_summary *sum, app_stage s, app_stage_state state, const char *note)
{
    sum->stages[s].state = state;
    snprintf(sum->stages[s].note, sizeof sum->stages[s].note, "%s", note ? note : "");
}

/* Runs `fn` as stage `s`, timing it; a failure is recorded with its message. */
typedef int (*stage_fn)(void *ctx, app_run_summary *sum, core_error *err);

static int run_stage(app_stage s, stage_fn fn, void *ctx, app_run_summary *sum)
{
    core_error err;
    core_error_clear(&err);
    double t0 = now_s();
    fprintf(stderr, "%s: %s...\n", sum->recording, app_stage_name(s));
    int rc = fn(ctx, sum, &err);
    sum->stages[s].seconds = now_s() - t0;
    if (rc) {
        set_state(sum, s, APP_STATE_FAILED, err.message);
        fprintf(stderr, "smalab run: %s: %s failed: %s\n", sum->recording, app_stage_name(s),
                err.message);
        return -1;
    }
    if (sum->stages[s].state == APP_STATE_PENDING)
        sum->stages[s].state = APP_STATE_DONE;
    fprintf(stderr, "%s: %s %s (%.2f s)%s%s\n", sum->recording, app_stage_name(s),
            app_stage_state_name(sum->stages[s].state), sum->stages[s].seconds,
            sum->stages[s].note[0] ? ": " : "", sum->stages[s].note);
    return 0;
}

typedef struct pipeline {
    const core_recording *rec;
    const char *out_dir;
} pipeline;

static int stage_report(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    sum->stages[APP_STAGE_REPORT].state = APP_STATE_DONE;
    return app_report_write(p->rec, sum, err);
}

int app_pipeline_run(const core_recording *rec, const char *out_dir, app_run_summary *sum)
{
    snprintf(sum->out_dir, sizeof sum->out_dir, "%s", out_dir);
    pipeline p = {rec, out_dir};
    /* Stages whose libraries are not built yet in this tree. */
    static const app_stage missing[] = {APP_STAGE_TRACK, APP_STAGE_SYNC, APP_STAGE_MODEL,
                                        APP_STAGE_SCORE, APP_STAGE_PLOT};
    for (size_t i = 0; i < sizeof missing / sizeof missing[0]; i++)
        set_state(sum, missing[i], APP_STATE_UNAVAILABLE, "its stage is not built yet");
    if (rec->sensing_model_path[0])
        set_state(sum, APP_STAGE_SENSING, APP_STATE_UNAVAILABLE, "the sensing stage is not built yet");
    else
        set_state(sum, APP_STAGE_SENSING, APP_STATE_SKIPPED, "no sensing_model in the manifest");
    int failed = run_stage(APP_STAGE_REPORT, stage_report, &p, sum) != 0;
    for (int s = 0; s < APP_STAGE_COUNT; s++) {
        app_stage_state st = sum->stages[s].state;
        if (st == APP_STATE_UNAVAILABLE)
            fprintf(stderr, "smalab run: %s: stage %s skipped: %s\n", sum->recording,
                    app_stage_name((app_stage)s), sum->stages[s].note);
        failed |= st == APP_STATE_UNAVAILABLE || st == APP_STATE_FAILED;
    }
    return failed ? CORE_EXIT_FAILURE : CORE_EXIT_OK;
}
