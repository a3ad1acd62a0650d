/* pipeline.c — one recording through every stage of `smalab run`.
 *
 * The stages do the work; this file only wires them in order, times them
 * and records what each did. A stage that needs a failed one is "not
 * reached"; a stage the recording does not ask for (sensing without a
 * trained model) is "skipped". The report is written in every case.
 */
#include "app.h"
#include "core.h"
#include "pipeline_overlay.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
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
    static const char *const names[] = {"not reached", "done", "skipped", "failed"};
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
        if (!sum->status)
            sum->status = err.status ? err.status : CORE_EXIT_FAILURE;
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
    app_measured m;
    app_modelled md;
    int tracked, synced, modelled, sensed;
    int overlay; /* --overlay: a second decoding pass after the figures */
    app_video_options video;
} pipeline;

static int stage_track(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    int rc = app_measure_video_with(p->rec, p->out_dir, &p->video, &p->m, err);
    for (size_t i = 0; i < p->m.n_warnings && sum->n_warnings < APP_MAX_WARNINGS; i++)
        snprintf(sum->warnings[sum->n_warnings++], sizeof sum->warnings[0], "%s",
                 p->m.warnings[i]);
    if (rc)
        return -1;
    p->tracked = 1;
    char used[1400];
    if (p->m.video_note[0])
        snprintf(used, sizeof used, "TRUNCATED: only %zu of %ld frames used (%.700s; accepted by "
                 "--allow-truncated)", p->m.n_frames, p->m.frames_indexed, p->m.video_note);
    else if (p->m.frames_indexed > 0)
        snprintf(used, sizeof used, "all %ld frames the container lists used", p->m.frames_indexed);
    else
        snprintf(used, sizeof used, "every frame until the end of the video used");
    snprintf(sum->stages[APP_STAGE_TRACK].note, sizeof sum->stages[APP_STAGE_TRACK].note,
             "%zu frames of %d x %d px, %zu markers; %.900s", p->m.n_frames, p->m.width_px,
             p->m.height_px, p->m.markers->n_markers, used);
    return 0;
}

static int stage_sync(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    if (app_measure_sync(p->rec, p->out_dir, &p->m, err))
        return -1;
    p->synced = 1;
    snprintf(sum->stages[APP_STAGE_SYNC].note, sizeof sum->stages[APP_STAGE_SYNC].note,
             "LED on at frame %.3f, offset %.6f s, confidence %.2f, %zu of %zu frames inside the "
             "log", p->m.led_on_frame, p->m.offset_s, p->m.confidence, p->m.frames_covered,
             p->m.n_frames);
    return 0;
}

static int stage_model(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    if (app_model_run(p->rec, p->out_dir, &p->m, &p->md, err))
        return -1;
    p->modelled = 1;
    snprintf(sum->stages[APP_STAGE_MODEL].note, sizeof sum->stages[APP_STAGE_MODEL].note, "%s",
             p->md.note);
    return 0;
}

static int stage_score(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    if (app_score_run(p->rec, p->out_dir, &p->m, &p->md, err))
        return -1;
    snprintf(sum->stages[APP_STAGE_SCORE].note, sizeof sum->stages[APP_STAGE_SCORE].note, "%s",
             p->md.note);
    return 0;
}

static int stage_plot(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    if (app_plot_run(p->rec, p->out_dir, &p->m, p->modelled ? &p->md : NULL, err))
        return -1;
    if (p->sensed && app_plot_sensing(p->rec, p->out_dir, &p->m, err))
        return -1;
    if (!p->overlay)
        return 0;
    app_overlay_stats st;
    if (app_overlay_write(p->rec, p->out_dir, &p->m, p->modelled ? &p->md : NULL, &st, err))
        return -1;
    snprintf(sum->stages[APP_STAGE_PLOT].note, sizeof sum->stages[APP_STAGE_PLOT].note,
             "overlay.mp4: %ld frames at %g fps, the model's beam on %ld (second decoding pass)",
             st.frames, st.fps, st.frames_modelled);
    return 0;
}

static int stage_report(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    sum->stages[APP_STAGE_REPORT].state = APP_STATE_DONE;
    return app_report_write(p->rec, sum, err);
}

/* Runs stage `s` when `ready`; otherwise records what it waits for. */
static void maybe_run(app_stage s, int ready, const char *needs, stage_fn fn, pipeline *p,
                      app_run_summary *sum)
{
    if (ready) {
        run_stage(s, fn, p, sum);
        return;
    }
    char note[128];
    snprintf(note, sizeof note, "needs %s", needs);
    set_state(sum, s, APP_STATE_PENDING, note);
}

static int stage_sensing(void *ctx, app_run_summary *sum, core_error *err)
{
    pipeline *p = ctx;
    double flagged = NAN;
    if (app_sensing_run(p->rec, p->out_dir, &flagged, err))
        return -1;
    p->sensed = 1;
    snprintf(sum->stages[APP_STAGE_SENSING].note, sizeof sum->stages[APP_STAGE_SENSING].note,
             "sensing.csv from %.900s; %.1f %% of frames outside the training range",
             p->rec->sensing_model_path, 100.0 * flagged);
    return 0;
}

/* Every file a run writes at the top of its output folder, by the stage
 * that writes it (docs/outputs.md; a new output belongs here too,
 * tests/app/test_app_run_rerun.c checks it). */
static const struct {
    const char *name;
    app_stage stage;
} RUN_OUTPUTS[] = {
    {"markers.csv", APP_STAGE_TRACK},  {"xypts.csv", APP_STAGE_TRACK},
    {"calibration.json", APP_STAGE_TRACK}, {"sync.json", APP_STAGE_SYNC},
    {"signals.csv", APP_STAGE_SYNC},   {"model.csv", APP_STAGE_MODEL},
    {"sma_state.csv", APP_STAGE_MODEL}, {"sensing.csv", APP_STAGE_SENSING},
    {"errors.csv", APP_STAGE_SCORE},   {"scores.json", APP_STAGE_SCORE},
    {"overlay.mp4", APP_STAGE_PLOT},   {"report.md", APP_STAGE_REPORT},
};

/* Appends `name` to the list in `removed` ("a, b"). */
static void note_removed(char *removed, size_t cap, const char *name)
{
    size_t n = strlen(removed);
    if (n + 1 < cap)
        snprintf(removed + n, cap - n, "%s%s", n ? ", " : "", name);
}

static int remove_figures(const char *out_dir, char *removed, size_t cap, core_error *err)
{
    char path[8400];
    snprintf(path, sizeof path, "%s/plots", out_dir);
    DIR *d = opendir(path);
    if (!d)
        return 0;
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d)) && rc == 0) {
        size_t len = strlen(e->d_name);
        if (len <= 4 || strcmp(e->d_name + len - 4, ".png"))
            continue;
        snprintf(path, sizeof path, "%s/plots/%s", out_dir, e->d_name);
        if (remove(path) == 0)
            note_removed(removed, cap, path + strlen(out_dir) + 1);
        else if (errno != ENOENT)
            rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot remove the previous run's "
                                "figure: %s", path, strerror(errno));
    }
    closedir(d);
    return rc;
}

int app_remove_outputs(const char *out_dir, unsigned stages, char *removed, size_t removed_cap,
                       core_error *err)
{
    char path[8400], none[1];
    if (!removed || !removed_cap)
        removed = none, removed_cap = sizeof none;
    removed[0] = '\0';
    for (size_t i = 0; i < sizeof RUN_OUTPUTS / sizeof RUN_OUTPUTS[0]; i++) {
        if (!(stages & (1u << RUN_OUTPUTS[i].stage)))
            continue;
        snprintf(path, sizeof path, "%s/%s", out_dir, RUN_OUTPUTS[i].name);
        if (remove(path) == 0)
            note_removed(removed, removed_cap, RUN_OUTPUTS[i].name);
        else if (errno != ENOENT)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot remove the previous "
                                  "run's file: %s", path, strerror(errno));
    }
    return stages & (1u << APP_STAGE_PLOT) ? remove_figures(out_dir, removed, removed_cap, err) : 0;
}

int app_pipeline_run(const core_recording *rec, const char *out_dir, app_run_summary *sum)
{
    return app_pipeline_run_with(rec, out_dir, NULL, sum);
}

int app_pipeline_run_with(const core_recording *rec, const char *out_dir,
                          const app_run_options *opt, app_run_summary *sum)
{
    snprintf(sum->out_dir, sizeof sum->out_dir, "%s", out_dir);
    pipeline *p = calloc(1, sizeof *p); /* large (the measured and modelled headers) */
    if (!p) {
        fprintf(stderr, "smalab run: %s: out of memory\n", sum->recording);
        return CORE_EXIT_FAILURE;
    }
    p->rec = rec;
    p->out_dir = out_dir;
    p->overlay = opt && opt->overlay;
    if (opt)
        p->video = opt->video;
    core_error err;
    core_error_clear(&err);
    /* A run owns its output folder: what an earlier run wrote there goes
     * first, so that a stage that fails or is not reached this time leaves
     * no file of the earlier run beside this run's (and report.md, which
     * reads sync.json, scores.json and plots/, shows this run only). */
    if (app_remove_outputs(out_dir, APP_STAGES_ALL, NULL, 0, &err)) {
        fprintf(stderr, "smalab run: %s\n", err.message);
        free(p);
        return CORE_EXIT_FAILURE;
    }
    run_stage(APP_STAGE_TRACK, stage_track, p, sum);
    maybe_run(APP_STAGE_SYNC, p->tracked, "track", stage_sync, p, sum);
    maybe_run(APP_STAGE_MODEL, p->synced, "sync", stage_model, p, sum);
    if (rec->sensing_model_path[0])
        maybe_run(APP_STAGE_SENSING, p->synced, "sync", stage_sensing, p, sum);
    else
        set_state(sum, APP_STAGE_SENSING, APP_STATE_SKIPPED, "no sensing_model in the manifest");
    maybe_run(APP_STAGE_SCORE, p->modelled, "model", stage_score, p, sum);
    maybe_run(APP_STAGE_PLOT, p->tracked, "track", stage_plot, p, sum);
    int failed = run_stage(APP_STAGE_REPORT, stage_report, p, sum) != 0;
    for (int s = 0; s < APP_STAGE_COUNT; s++)
        failed |= sum->stages[s].state == APP_STATE_FAILED ||
                  sum->stages[s].state == APP_STATE_PENDING;
    app_modelled_free(&p->md);
    app_measured_free(&p->m);
    free(p);
    if (!failed)
        return CORE_EXIT_OK;
    return sum->status ? sum->status : CORE_EXIT_FAILURE;
}
