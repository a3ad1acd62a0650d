/* report.c — OUT/report.md, one page per recording.
 *
 * Written from the run summary and from the files the stages left in the
 * output folder (sync.json, scores.json, plots/), so the report shows what
 * is on disk, not what the pipeline hoped to write.
 */
#include "app.h"
#include "core.h"
#include "sync.h"
#include "tracking.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *type_name(core_actuator_type t)
{
    return t == CORE_ACTUATOR_LINEAR ? "linear" : t == CORE_ACTUATOR_SERIES ? "series" : "unimorph";
}

/* A table cell: '|' and newlines would break the row. */
static void cell(FILE *fp, const char *text)
{
    for (const char *c = text; *c; c++) {
        if (*c == '|')
            fputs("\\|", fp);
        else
            fputc(*c == '\n' ? ' ' : *c, fp);
    }
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static void write_inputs(FILE *fp, const core_recording *rec)
{
    const core_actuator *a = &rec->actuator;
    fprintf(fp, "## Inputs\n\n| | |\n|---|---|\n");
    fprintf(fp, "| manifest | `%s` |\n", rec->manifest_path);
    fprintf(fp, "| video | `%s`%s |\n", rec->video_path,
            rec->capture_fps > 0 ? " (capture_fps from the manifest)" : "");
    fprintf(fp, "| power log | %s%s%s |\n", rec->power_log_path[0] ? "`" : "",
            rec->power_log_path[0] ? rec->power_log_path : "none", rec->power_log_path[0] ? "`" : "");
    fprintf(fp, "| actuator | %s, from `%s` |\n", type_name(a->type), a->source_path);
    if (a->type == CORE_ACTUATOR_LINEAR)
        fprintf(fp, "| wire | l0 = %g mm, d = %g mm, bias mass %g kg |\n", a->wire_length_m * 1e3,
                a->sma.diameter_m * 1e3, a->bias_mass_kg);
    else
        fprintf(fp, "| beam | %g × %g × %g mm, SMA offset %s%g mm%s, %zu markers |\n",
                a->length_m * 1e3, a->width_m * 1e3, a->thickness_m * 1e3,
                a->has_holder_height ? "t/2 + " : "",
                (a->has_holder_height ? a->holder_height_m : a->offset_m) * 1e3,
                a->has_holder_height ? " holders" : "", a->n_markers);
    if (rec->tag_family[0])
        fprintf(fp, "| calibration | AprilTag %s id %d, %g mm%s |\n", rec->tag_family, rec->tag_id,
                rec->tag_size_mm, rec->mm_per_px > 0 ? " (mm_per_px as fallback)" : "");
    else if (rec->mm_per_px > 0)
        fprintf(fp, "| calibration | %g mm/px |\n", rec->mm_per_px);
    fprintf(fp, "| ambient | %g °C |\n", rec->ambient_C);
    if (rec->sensing_model_path[0])
        fprintf(fp, "| sensing model | `%s` |\n", rec->sensing_model_path);
    fprintf(fp, "\n");
}

static void write_stages(FILE *fp, const app_run_summary *sum)
{
    /* No wall times here: the same input must give a byte-identical report
     * (the times go to stderr). */
    fprintf(fp, "## Stages\n\n| stage | result | note |\n|---|---|---|\n");
    for (int s = 0; s < APP_STAGE_COUNT; s++) {
        const app_stage_record *r = &sum->stages[s];
        fprintf(fp, "| %s | %s | ", app_stage_name((app_stage)s), app_stage_state_name(r->state));
        cell(fp, r->note);
        fprintf(fp, " |\n");
    }
    fprintf(fp, "\n");
}

static double json_number(const cJSON *obj, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* The power log's gaps and the frames it does not cover, from sync.json:
 * 0, 1 or 2 warnings to `fp` (a line "- ..." each), counted in *n. */
static void sync_warnings(const char *out_dir, FILE *fp, int *n)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/sync.json", out_dir);
    if (!file_exists(path))
        return;
    core_error err;
    core_error_clear(&err);
    cJSON *j = core_json_read(path, &err);
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(j, "log_gaps");
    const cJSON *log = cJSON_GetObjectItemCaseSensitive(j, "log");
    const cJSON *lp = cJSON_GetObjectItemCaseSensitive(log, "path");
    const char *name = cJSON_IsString(lp) ? lp->valuestring : "the power log";
    if (cJSON_IsObject(g)) {
        fprintf(fp, "- `%s`: %.0f gap(s) longer than the limit of %d sample intervals (%.6g s); "
                    "the longest is %.6g s (log time %.6g to %.6g s). The %.0f frames whose "
                    "exposure touches a gap are NaN in signals.csv, not interpolated, and are "
                    "not modelled or scored (sync.json `log_gaps`).\n",
                name, json_number(g, "count"), SYNC_GAP_INTERVALS, json_number(g, "limit_s"),
                json_number(g, "longest_s"), json_number(g, "longest_from_s"),
                json_number(g, "longest_to_s"), json_number(g, "frames"));
        (*n)++;
    }
    double frames = json_number(j, "frames"), covered = json_number(j, "frames_covered");
    if (covered < frames) {
        fprintf(fp, "- only %.0f of %.0f frames lie inside `%s` and outside its gaps; the "
                    "others are NaN in signals.csv (sync.json `frames_covered`).\n",
                covered, frames, name);
        (*n)++;
    }
    cJSON_Delete(j);
}

/* Everything the stages warned about (stderr said it too), so that no
 * warning passes with the run: the sidecar against the video, a truncated
 * video, the log's gaps and coverage. No section when there is none. */
static void write_warnings(FILE *fp, const app_run_summary *sum)
{
    char *text = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&text, &len);
    if (!mem)
        return;
    int n = 0;
    for (size_t i = 0; i < sum->n_warnings; i++, n++) {
        fputs("- ", mem);
        cell(mem, sum->warnings[i]);
        fputs("\n", mem);
    }
    sync_warnings(sum->out_dir, mem, &n);
    fclose(mem);
    if (n)
        fprintf(fp, "## Warnings\n\n%s\n", text);
    free(text);
}

/* Prints the number `key` of `obj` as a table row ("—" when absent/null). */
static void number_row(FILE *fp, const cJSON *obj, const char *key, const char *label,
                       const char *unit)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (cJSON_IsNumber(v))
        fprintf(fp, "| %s | %.6g%s%s |\n", label, v->valuedouble, unit[0] ? " " : "", unit);
    else
        fprintf(fp, "| %s | — |\n", label);
}

/* Starts the report section `title` from OUT/`name`: NULL (no section)
 * when the stage wrote no such file; a section saying so when it cannot be
 * read. The caller deletes the result. */
static cJSON *section_json(FILE *fp, const char *out_dir, const char *name, const char *title)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", out_dir, name);
    if (!file_exists(path))
        return NULL;
    core_error err;
    core_error_clear(&err);
    cJSON *j = core_json_read(path, &err);
    fprintf(fp, "## %s\n\n", title);
    if (!j)
        fprintf(fp, "%s could not be read: %s\n\n", name, err.message);
    return j;
}

/* 1 when the rest shape's chord error or fit residual is beyond tolerance. */
static int rest_shape_fails(const cJSON *rest)
{
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(rest, "chord_error_mm");
    const cJSON *f = cJSON_GetObjectItemCaseSensitive(rest, "fit_residual_mm");
    return (cJSON_IsNumber(c) && c->valuedouble > TRACKING_CHORD_TOL_MM) ||
           !cJSON_IsNumber(f) || !(f->valuedouble <= TRACKING_RESIDUAL_TOL_MM);
}

/* The beam frame's rest shape and its self-check (calibration.json). */
static void write_beam_frame(FILE *fp, const char *out_dir)
{
    cJSON *j = section_json(fp, out_dir, "calibration.json", "Beam frame");
    const cJSON *r = cJSON_GetObjectItemCaseSensitive(j, "rest");
    if (!r) {
        cJSON_Delete(j);
        return;
    }
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(r, "method");
    const cJSON *f = cJSON_GetObjectItemCaseSensitive(r, "frames");
    fprintf(fp, "| | |\n|---|---|\n| rest frames | %d-%d (%s) |\n",
            cJSON_GetArrayItem(f, 0) ? cJSON_GetArrayItem(f, 0)->valueint : -1,
            cJSON_GetArrayItem(f, 1) ? cJSON_GetArrayItem(f, 1)->valueint : -1,
            cJSON_IsString(m) ? m->valuestring : "?");
    number_row(fp, r, "frames_used", "frames combined (median)", "");
    number_row(fp, r, "spread_px", "largest marker motion over them", "px");
    number_row(fp, r, "fit_residual_mm", "rest-fit residual (RMS)", "mm");
    number_row(fp, r, "chord_error_mm", "largest chord error vs markers_mm", "mm");
    number_row(fp, r, "axis_sigma_deg", "clamp-axis uncertainty (1 sigma)", "°");
    number_row(fp, r, "markers_declared", "markers declared (markers_mm)", "");
    number_row(fp, r, "chain_candidates", "bright candidates on the chain's line", "");
    number_row(fp, r, "markers_never_seen", "declared markers never seen", "");
    const cJSON *nd = cJSON_GetObjectItemCaseSensitive(r, "markers_declared");
    const cJSON *nc = cJSON_GetObjectItemCaseSensitive(r, "chain_candidates");
    const cJSON *nn = cJSON_GetObjectItemCaseSensitive(r, "markers_never_seen");
    int count_ok = !cJSON_IsNumber(nd) || !cJSON_IsNumber(nc) || !cJSON_IsNumber(nn) ||
                   (nc->valueint <= nd->valueint && nn->valueint == 0);
    if (!count_ok)
        fprintf(fp, "\n**Warning:** marker count: %d bright candidates on the marker chain's "
                    "line and %d of the markers never seen, where markers_mm declares %d: "
                    "check markers_mm; every beam-frame coordinate is suspect.\n",
                nc->valueint, nn->valueint, nd->valueint);
    if (!cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(r, "self_check_ok")) &&
        (count_ok || rest_shape_fails(r)))
        fprintf(fp, "\n**Warning:** the rest shape fails the self-check (chord error > %g mm or "
                    "residual > %g mm): every beam-frame coordinate is suspect.\n",
                TRACKING_CHORD_TOL_MM, TRACKING_RESIDUAL_TOL_MM);
    fprintf(fp, "\n");
    cJSON_Delete(j);
}

static void write_sync(FILE *fp, const char *out_dir)
{
    cJSON *j = section_json(fp, out_dir, "sync.json", "Sync");
    if (!j)
        return;
    fprintf(fp, "| | |\n|---|---|\n");
    number_row(fp, j, "led_on_frame", "LED switch-on (frame)", "");
    number_row(fp, j, "capture_fps", "capture rate", "fps");
    number_row(fp, j, "log_zero_s", "log zero (log time)", "s");
    number_row(fp, j, "offset_s", "offset t_log − t_video", "s");
    number_row(fp, j, "confidence", "confidence", "");
    fprintf(fp, "\n");
    cJSON_Delete(j);
}

static void write_marker_rmse(FILE *fp, const cJSON *markers)
{
    if (!cJSON_IsArray(markers) || cJSON_GetArraySize(markers) == 0)
        return;
    fprintf(fp, "\n| marker | RMSE (mm) |\n|---:|---:|\n");
    int k = 0;
    const cJSON *m;
    cJSON_ArrayForEach(m, markers)
    {
        if (cJSON_IsNumber(m))
            fprintf(fp, "| %d | %.4g |\n", k, m->valuedouble);
        else
            fprintf(fp, "| %d | — |\n", k);
        k++;
    }
}

static void write_scores(FILE *fp, const char *out_dir)
{
    cJSON *j = section_json(fp, out_dir, "scores.json", "Scores");
    if (!j)
        return;
    fprintf(fp, "| score | value |\n|---|---|\n");
    number_row(fp, j, "frames_scored", "frames scored", "");
    if (cJSON_GetObjectItemCaseSensitive(j, "strain_rmse")) {
        number_row(fp, j, "strain_rmse", "strain RMSE (3.47)", "");
        number_row(fp, j, "strain_rmse_mm", "strain RMSE × wire length", "mm");
    }
    if (cJSON_GetObjectItemCaseSensitive(j, "config_rmse_mm_mean")) {
        number_row(fp, j, "config_rmse_mm_mean", "mean configuration RMSE", "mm");
        number_row(fp, j, "end_effector_rmse_mm", "end-effector RMSE", "mm");
    }
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(j, "static");
    if (cJSON_IsObject(st)) {
        number_row(fp, st, "initial_rms_mm", "static: rest frame vs fitted bend (Table 2.2)", "mm");
        number_row(fp, st, "deformed_rms_mm", "static: max. deformation vs ch. 2 model", "mm");
    }
    write_marker_rmse(fp, cJSON_GetObjectItemCaseSensitive(j, "marker_rmse_mm"));
    fprintf(fp, "\n");
    cJSON_Delete(j);
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every plots/ *.png, sorted by name so the report is deterministic. */
static void write_figures(FILE *fp, const char *out_dir)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/plots", out_dir);
    DIR *d = opendir(path);
    if (!d)
        return;
    char *names[256];
    size_t n = 0;
    struct dirent *e;
    while ((e = readdir(d)) && n < 256) {
        size_t len = strlen(e->d_name);
        if (len > 4 && !strcmp(e->d_name + len - 4, ".png") && (names[n] = strdup(e->d_name)))
            n++;
    }
    closedir(d);
    qsort(names, n, sizeof names[0], compare_names);
    if (n)
        fprintf(fp, "## Figures\n\n");
    for (size_t i = 0; i < n; i++) {
        fprintf(fp, "![%.*s](plots/%s)\n\n", (int)(strlen(names[i]) - 4), names[i], names[i]);
        const char *caption = app_plot_caption(names[i]);
        if (caption)
            fprintf(fp, "*plots/%s*: %s\n\n", names[i], caption);
        free(names[i]);
    }
}

int app_report_write(const core_recording *rec, const app_run_summary *sum, core_error *err)
{
    char path[4200];
    if (app_path(path, sizeof path, sum->out_dir, "report.md", err))
        return -1;
    core_atomic_file f;
    if (core_atomic_open(&f, path, "w", err))
        return -1;
    fprintf(f.fp, "# %s\n\n", rec->name);
    write_inputs(f.fp, rec);
    write_stages(f.fp, sum);
    write_warnings(f.fp, sum);
    write_beam_frame(f.fp, sum->out_dir);
    write_sync(f.fp, sum->out_dir);
    write_scores(f.fp, sum->out_dir);
    write_figures(f.fp, sum->out_dir);
    return core_atomic_commit(&f, err);
}
