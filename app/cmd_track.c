/* smalab track DIR [-o OUT]: markers only (markers.csv, xypts.csv,
 * calibration.json), interfaces.md §2-3. */
#include "app.h"
#include "capture.h"
#include "core.h"
#include "tracking.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void track_usage(FILE *out)
{
    fprintf(out,
            "usage: smalab track DIR [-o OUT] [--allow-truncated]\n"
            "\n"
            "Tracks the reflective markers of the recording in DIR (DIR/recording.yaml and\n"
            "its actuator's markers_mm) and writes, in OUT (default DIR/out):\n"
            "  markers.csv       frame,time_s,marker,x_px,y_px,x_mm,y_mm,quality\n"
            "                    (marker 0 nearest the clamp; quality = 1-sigma centroid\n"
            "                    uncertainty, px; NaN where a marker was not seen)\n"
            "  xypts.csv         the same tracks for DLTdv (pt1_cam1_X,pt1_cam1_Y,...)\n"
            "  calibration.json  mm_per_px, origin_px, axis_angle_rad, method, tag corners\n"
            "\n"
            "Scale: the AprilTag of calibration.apriltag, searched on the first frames,\n"
            "else calibration.mm_per_px. Beam frame: origin at the clamp, x along the\n"
            "beam's tangent at the clamp (fitted to the rest shape), y toward the side the\n"
            "tip bends to.\n"
            "\n"
            "time_s: `smalab track` alone does no synchronisation, so time_s is the\n"
            "capture time from the frame clock (the sidecar's rates, else capture_fps)\n"
            "with time zero at frame 0. `smalab run` rewrites it relative to the sync\n"
            "zero (the waveform start).\n"
            "\n"
            "--allow-truncated: a video whose decoding fails at frame N (damaged or cut\n"
            "file) is tracked up to frame N-1, with a warning; without it that is an\n"
            "error naming the video and the frame.\n"
            "\n"
            "Exit status: 0 success, 2 bad usage or manifest, 1 any other failure\n"
            "(unreadable video, markers not found, missing tag).\n");
}

typedef struct track_args {
    const char *dir;
    const char *out;
    int allow_truncated;
} track_args;

static int parse_args(int argc, char **argv, track_args *a)
{
    memset(a, 0, sizeof *a);
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o")) {
            if (i + 1 >= argc) {
                fprintf(stderr, "smalab track: -o needs a folder\n");
                return -1;
            }
            a->out = argv[++i];
        } else if (!strcmp(argv[i], "--allow-truncated")) {
            a->allow_truncated = 1;
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "smalab track: unknown option '%s'\n", argv[i]);
            return -1;
        } else if (!a->dir) {
            a->dir = argv[i];
        } else {
            fprintf(stderr, "smalab track: one recording folder expected, got '%s' too\n",
                    argv[i]);
            return -1;
        }
    }
    if (!a->dir) {
        fprintf(stderr, "smalab track: a recording folder is required\n");
        return -1;
    }
    return 0;
}

static void config_from_recording(const core_recording *rec, tracking_config *cfg)
{
    tracking_config_defaults(cfg);
    cfg->n_markers = rec->actuator.n_markers;
    cfg->markers_mm = rec->actuator.markers_mm;
    cfg->stretching_wire = rec->actuator.type == CORE_ACTUATOR_LINEAR;
    cfg->tag_family = rec->tag_family;
    cfg->tag_id = rec->tag_id;
    cfg->tag_size_mm = rec->tag_size_mm;
    cfg->mm_per_px = rec->mm_per_px;
}

/* Streams the video through the tracker. */
static int track_video(const core_recording *rec, const capture_clock *clk,
                       int allow_truncated, tracking_session *s,
                       int *height, long *n_frames, core_error *err)
{
    capture_read_options ro;
    capture_read_options_defaults(&ro);
    ro.allow_truncated = allow_truncated;
    ro.gray_on_demand = 1; /* the tracker reads the windows around its markers */
    capture_reader *r = capture_open_with(rec->video_path, &ro, err);
    if (!r)
        return -1;
    *height = capture_height(r);
    char warning[512];
    if (capture_clock_check_size(clk, capture_width(r), *height, rec->video_path, warning,
                                 sizeof warning))
        fprintf(stderr, "smalab track: warning: %s\n", warning);
    core_progress prog;
    long expected = capture_container_frame_count(r);
    core_progress_start(&prog, "track", expected > 0 ? (double)expected : 0);
    capture_frame f;
    int rc;
    while ((rc = capture_read(r, &f, err)) == 1) {
        if (app_track_frame(s, &f, err)) {
            core_error_prefix(err, "%s: frame %ld: ", rec->video_path, f.index);
            rc = -1;
            break;
        }
        if (f.index % 64 == 0)
            core_progress_update(&prog, (double)f.index);
    }
    core_progress_finish(&prog);
    *n_frames = capture_frames_read(r);
    long indexed = capture_container_frame_count(r);
    if (rc == 0 && capture_truncation(r)[0])
        fprintf(stderr, "smalab track: warning: %s; only %ld of %ld frames used "
                        "(--allow-truncated)\n", capture_truncation(r), *n_frames, indexed);
    if (rc < 0)
        app_hint_truncated(err);
    capture_close(r);
    return rc < 0 ? -1 : 0;
}

static int output_path(char *buf, size_t size, const char *dir, const char *name,
                       core_error *err)
{
    int n = snprintf(buf, size, "%s/%s", dir, name);
    if (n < 0 || (size_t)n >= size)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: output folder name too long", dir);
    return 0;
}

static int write_outputs(const char *out_dir, const core_marker_table *t, int height,
                         const tracking_calibration *cal, core_error *err)
{
    char path[4352];
    if (output_path(path, sizeof path, out_dir, "markers.csv", err) ||
        tracking_write_markers_csv(path, t, err))
        return -1;
    if (output_path(path, sizeof path, out_dir, "xypts.csv", err) ||
        tracking_write_xypts_csv(path, t, height, err))
        return -1;
    if (output_path(path, sizeof path, out_dir, "calibration.json", err))
        return -1;
    return tracking_write_calibration_json(path, cal, err);
}

/* The output folder, locked, before the video is read: this run owns what
 * it writes, so the earlier run's tracks go first (a failed track leaves
 * none), and so do the products made from them (the model, scores, figures
 * and report: named on stderr). */
static int open_output_dir(const char *out_dir, core_error *err)
{
    char removed[2048];
    if (core_mkdir_p(out_dir, err) || core_output_lock(out_dir, err) ||
        core_remove_stale_temporaries(out_dir, NULL, err) ||
        app_remove_outputs(out_dir, 1u << APP_STAGE_TRACK, NULL, 0, err) ||
        app_remove_outputs(out_dir, APP_STAGES_PRODUCTS, removed, sizeof removed, err))
        return -1;
    if (removed[0])
        fprintf(stderr, "smalab track: removed the earlier run's %s from %s (made from the "
                        "tracks this run replaces)\n", removed, out_dir);
    return 0;
}

static int run_track(const track_args *a, core_error *err)
{
    core_recording rec;
    memset(&rec, 0, sizeof rec);
    if (core_recording_load(&rec, a->dir, err))
        return -1;
    int rc = -1;
    tracking_session *s = NULL;
    core_marker_table *t = NULL;
    capture_clock clk;
    char out_dir[4200];
    if (a->out)
        snprintf(out_dir, sizeof out_dir, "%s", a->out);
    else if (output_path(out_dir, sizeof out_dir, rec.dir, "out", err))
        goto done;
    if (open_output_dir(out_dir, err) ||
        capture_clock_for_video(rec.video_path, rec.capture_fps, &clk, err))
        goto done;
    tracking_config cfg;
    config_from_recording(&rec, &cfg);
    s = tracking_create(&cfg, err);
    if (!s) {
        core_error_prefix(err, "%s: ", rec.manifest_path);
        goto done;
    }
    int height = 0;
    long n_frames = 0;
    if (track_video(&rec, &clk, a->allow_truncated, s, &height, &n_frames, err))
        goto done;
    char warning[512];
    if (capture_clock_check_count(&clk, n_frames, rec.video_path, warning, sizeof warning))
        fprintf(stderr, "smalab track: warning: %s\n", warning);
    tracking_calibration cal;
    /* No sync here: the recording's rest frames, else the stillest early window. */
    tracking_set_rest_window(s, rec.has_rest_frames ? rec.rest_frames[0] : -1, rec.rest_frames[1],
                             0);
    if (tracking_finish(s, &t, &cal, err)) {
        core_error_prefix(err, "%s: ", rec.video_path);
        goto done;
    }
    app_warn_self_check("smalab track", &cal);
    if (rec.tag_family[0] && !cal.has_tag)
        fprintf(stderr,
                "smalab track: warning: AprilTag %s id %d not found in the first frames; using "
                "calibration.mm_per_px = %g\n",
                rec.tag_family, rec.tag_id, rec.mm_per_px);
    for (size_t f = 0; f < t->n_frames; f++)
        t->time_s[f] = capture_clock_time(&clk, (double)f);
    if (write_outputs(out_dir, t, height, &cal, err))
        goto done;
    fprintf(stderr,
            "smalab track: %zu frames, %zu markers, all markers seen in %zu frames; "
            "%s scale %.6g mm/px; written to %s\n",
            t->n_frames, t->n_markers, tracking_complete_frames(s), cal.method, cal.mm_per_px,
            out_dir);
    rc = 0;
done:
    core_marker_table_destroy(t);
    tracking_destroy(s);
    core_recording_free(&rec);
    return rc;
}

int app_cmd_track(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        track_usage(stdout);
        return CORE_EXIT_OK;
    }
    track_args a;
    if (parse_args(argc, argv, &a)) {
        track_usage(stderr);
        return CORE_EXIT_USAGE;
    }
    core_error err;
    core_error_clear(&err);
    if (run_track(&a, &err)) {
        fprintf(stderr, "smalab track: %s\n", err.message);
        return err.status ? err.status : CORE_EXIT_FAILURE;
    }
    return CORE_EXIT_OK;
}
