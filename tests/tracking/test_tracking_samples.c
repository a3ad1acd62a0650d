/* `smalab track` on `smalab sample` recordings against their truth.json:
 * RMS and max centroid error, detection rate, identity swaps, mm/px,
 * origin and axis, beam-frame error. argv[1]: the smalab program. */
#include "check.h"
#include "core.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct eval {
    const cJSON *frames; /* truth.json "frames" */
    size_t n_markers;
    double ss_px, max_px, ss_mm;
    size_t found, rows, swaps, visible, hidden_reported;
    long onset;          /* truth's led_on_frame: the frames before it are at rest */
    double ss_mm_rest;   /* beam-frame squared error over the detections at rest */
    size_t found_rest;
} eval;

/* truth.json's `visible` (disturbed samples only; absent: every marker). */
static int marker_visible(const cJSON *fr, size_t j)
{
    const cJSON *v = cJSON_GetArrayItem(cJSON_GetObjectItem(fr, "visible"), (int)j);
    return v ? cJSON_IsTrue(v) : 1;
}

static double item(const cJSON *obj, const char *key, size_t j)
{
    const cJSON *a = cJSON_GetObjectItem(obj, key);
    const cJSON *v = cJSON_GetArrayItem(a, (int)j);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static int on_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                  core_error *err)
{
    (void)err;
    eval *e = user;
    if (line == 1 || n_fields != 8)
        return 0;
    e->rows++;
    double x, y, xm, ym;
    int f = atoi(fields[0]);
    size_t j = (size_t)atoi(fields[2]);
    const cJSON *fr = cJSON_GetArrayItem(e->frames, f);
    int seen = !core_parse_double(fields[3], &x) && !core_parse_double(fields[4], &y);
    if (!marker_visible(fr, j)) {
        e->hidden_reported += seen; /* a marker behind the probe or out of view */
        return 0;
    }
    e->visible++;
    if (!seen)
        return 0; /* NaN: not found */
    core_parse_double(fields[5], &xm);
    core_parse_double(fields[6], &ym);
    double d = hypot(x - item(fr, "x_px", j), y - item(fr, "y_px", j));
    if (!(d <= 3.0)) { /* another marker's position, or garbage */
        e->swaps++;
        return 0;
    }
    e->found++;
    e->ss_px += d * d;
    if (d > e->max_px)
        e->max_px = d;
    double dm = hypot(xm - item(fr, "x_mm", j), ym - item(fr, "y_mm", j));
    e->ss_mm += dm * dm;
    if (f < e->onset) {
        e->ss_mm_rest += dm * dm;
        e->found_rest++;
    }
    return 0;
}

static int run(const char *cmd)
{
    printf("$ %s\n", cmd);
    fflush(stdout);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* `disturb`: a --disturb list or NULL; `rms_px`: the centroid RMS limit
 * (a glint lit beside a marker adds its light to the marker's pixels);
 * `min_detection`: of the visible markers. */
static void check_sample(const char *smalab, const char *name, const char *duration,
                         const char *disturb, double rms_px, double min_detection,
                         double rest_limit_mm)
{
    char dir[256], cmd[1024], path[512], label[256];
    snprintf(dir, sizeof dir, "%s/smalab_track_%s_%s_%ld",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", name, disturb ? "d" : "u",
             (long)getpid());
    snprintf(cmd, sizeof cmd, "%s sample %s --duration %s %s%s -o %s 2>/dev/null", smalab, name,
             duration, disturb ? "--disturb " : "", disturb ? disturb : "", dir);
    const char *sample = name;
    if (disturb)
        name = disturb;
    snprintf(label, sizeof label, "%s: smalab sample", name);
    if (!check_near(label, run(cmd), 0, 0))
        return;
    snprintf(cmd, sizeof cmd, "%s track %s 2>&1 | tail -1", smalab, dir);
    run(cmd);
    core_error err;
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/truth.json", dir);
    cJSON *truth = core_json_read(path, &err);
    snprintf(path, sizeof path, "%s/out/calibration.json", dir);
    cJSON *cal = core_json_read(path, &err);
    snprintf(label, sizeof label, "%s: truth.json and calibration.json read", name);
    if (check_true(label, truth && cal)) {
        eval e = {cJSON_GetObjectItem(truth, "frames"),
                  (size_t)cJSON_GetArraySize(cJSON_GetObjectItem(truth, "markers_mm")), 0, 0, 0,
                  0, 0, 0, 0, 0,
                  (long)cJSON_GetObjectItem(truth, "led_on_frame")->valuedouble, 0, 0};
        snprintf(path, sizeof path, "%s/out/markers.csv", dir);
        core_csv_read(path, on_row, &e, &err);
        double mm_per_px = cJSON_GetObjectItem(truth, "mm_per_px")->valuedouble;
        size_t expected = (size_t)cJSON_GetArraySize(e.frames) * e.n_markers;
        printf("-- %s: %zu detections of %zu visible (%zu rows), RMS %.4f px, max %.4f px, "
               "beam RMS %.4f mm (%.4f mm at rest, frames 0-%ld)\n", name, e.found, e.visible,
               expected, sqrt(e.ss_px / e.found), e.max_px, sqrt(e.ss_mm / e.found),
               sqrt(e.ss_mm_rest / e.found_rest), e.onset - 1);
        snprintf(label, sizeof label, "%s: rows = frames x markers", name);
        check_near(label, (double)e.rows, (double)expected, 0);
        snprintf(label, sizeof label, "%s: visible markers detected (fraction)", name);
        check_true(label, (double)e.found / (double)e.visible >= min_detection);
        snprintf(label, sizeof label, "%s: identity swaps", name);
        check_near(label, (double)e.swaps, 0, 0);
        snprintf(label, sizeof label, "%s: hidden markers reported", name);
        check_near(label, (double)e.hidden_reported, 0, 0);
        /* Marker 0 touches the lit clamp face: it sets the RMS limit. */
        snprintf(label, sizeof label, "%s: RMS centroid error (px)", name);
        check_below(label, sqrt(e.ss_px / e.found), rms_px);
        snprintf(label, sizeof label, "%s: max centroid error (px)", name);
        check_below(label, e.max_px, disturb ? 1.5 : 0.5);
        snprintf(label, sizeof label, "%s: mm/px (0.5%%)", name);
        check_near(label, cJSON_GetObjectItem(cal, "mm_per_px")->valuedouble, mm_per_px,
                   0.005 * mm_per_px);
        const cJSON *o = cJSON_GetObjectItem(cal, "origin_px"), *ot =
            cJSON_GetObjectItem(truth, "origin_px");
        /* issue #14's beam-frame goals: origin <= 0.3 px, axis <= 0.1 deg */
        snprintf(label, sizeof label, "%s: beam-frame origin (px)", name);
        check_below(label,
                    hypot(cJSON_GetArrayItem(o, 0)->valuedouble - cJSON_GetArrayItem(ot, 0)->valuedouble,
                          cJSON_GetArrayItem(o, 1)->valuedouble - cJSON_GetArrayItem(ot, 1)->valuedouble),
                    0.3);
        snprintf(label, sizeof label, "%s: beam-frame axis angle (rad)", name);
        check_near(label, cJSON_GetObjectItem(cal, "axis_angle_rad")->valuedouble,
                   cJSON_GetObjectItem(truth, "axis_angle_rad")->valuedouble, 0.1 * M_PI / 180);
        snprintf(label, sizeof label, "%s: beam-frame RMS error (mm, <= 0.5 px)", name);
        check_below(label, sqrt(e.ss_mm / e.found), 0.5 * mm_per_px);
        /* issue #14's goal at rest, with a glint lit beside the clamp
         * marker too (its crowded detections stay out of the rest shape) */
        /* a right recording passes its self-check (no false warning) */
        snprintf(label, sizeof label, "%s: the self-check passes", name);
        check_true(label, cJSON_IsTrue(cJSON_GetObjectItem(cJSON_GetObjectItem(cal, "rest"),
                                                           "self_check_ok")));
        snprintf(label, sizeof label, "%s: beam-frame RMS error at rest (mm)", name);
        if (rest_limit_mm > 0)
            check_below(label, sqrt(e.ss_mm_rest / e.found_rest), rest_limit_mm);
        double tip_deg = 0;
        for (const cJSON *fr = e.frames->child; fr; fr = fr->next) {
            const cJSON *a = cJSON_GetObjectItem(fr, "tip_angle_deg");
            if (cJSON_IsNumber(a) && fabs(a->valuedouble) > tip_deg)
                tip_deg = fabs(a->valuedouble);
        }
        /* issue #14's goal over a near-180 deg curl (the 6 s curl's) */
        if (!strcmp(sample, "unimorph-curl") && !strcmp(duration, "6")) {
            snprintf(label, sizeof label, "%s: the tip curls past 170 deg", name);
            check_true(label, tip_deg > 170);
            snprintf(label, sizeof label, "%s: beam-frame RMS error over the curl (mm)", name);
            check_below(label, sqrt(e.ss_mm / e.found), 0.1);
        }
        printf("-- %s: largest tip angle %.1f deg\n", name, tip_deg);
    }
    cJSON_Delete(truth);
    cJSON_Delete(cal);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
}

/* Bad input: actuator.yaml's markers_mm says 6 mm from marker 6 on where
 * the rendered beam has 10 mm (50 px at 0.2 mm/px). Exit 1, no
 * markers.csv, and the error names the candidates, the best partial chain
 * (7 markers) and the spacing that failed with its expected 30 px. */
static void check_wrong_spacing(const char *smalab)
{
    char dir[256], cmd[1024], path[512], msg[1024] = "";
    snprintf(dir, sizeof dir, "%s/smalab_track_spacing_%ld",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    snprintf(cmd, sizeof cmd,
             "%s sample unimorph-step --duration 1 -o %s >/dev/null 2>&1 && sed -i "
             "'s/^markers_mm: .*/markers_mm: [0, 10, 20, 30, 40, 50, 60, 66, 72, 78, 84]/' "
             "%s/actuator.yaml", smalab, dir, dir);
    if (!check_near("wrong spacing: sample and edit", run(cmd), 0, 0))
        return;
    snprintf(cmd, sizeof cmd, "%s track %s 2>%s/err.txt", smalab, dir, dir);
    check_near("wrong spacing: smalab track exits 1", run(cmd), 1, 0);
    snprintf(path, sizeof path, "%s/err.txt", dir);
    FILE *f = fopen(path, "r");
    while (f && fgets(msg, sizeof msg, f) && !strstr(msg, "no chain"))
        ;
    if (f)
        fclose(f);
    printf("-- %s", msg);
    check_true("wrong spacing: names the candidates", strstr(msg, "at most 15 candidates") != NULL);
    check_true("wrong spacing: names the best chain", strstr(msg, "has 7 of 11") != NULL);
    check_true("wrong spacing: names the spacing",
               strstr(msg, "markers 6-7 expected 30.0 px (6 mm at 0.2 mm/px)") != NULL);
    const char *near = strstr(msg, "nearest candidate at ");
    double near_px = near ? atof(near + strlen("nearest candidate at ")) : NAN;
    /* Outside the accepted +15 % of 30 px, and no farther than the true
     * 10 mm chord (50 px; a glint by the clamp may be nearer). */
    check_true("wrong spacing: nearest candidate in (34.5, 50.5] px",
               near_px > 34.5 && near_px <= 50.5);
    snprintf(path, sizeof path, "%s/out/markers.csv", dir);
    check_true("wrong spacing: no markers.csv", access(path, F_OK) != 0);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
}

/* 1 when file `path` contains `text`. */
static int file_has(const char *path, const char *text)
{
    char line[2048];
    int found = 0;
    FILE *f = fopen(path, "r");
    while (f && !found && fgets(line, sizeof line, f))
        found = strstr(line, text) != NULL;
    if (f)
        fclose(f);
    return found;
}

/* A wrong marker count must not pass silently: actuator.yaml's markers_mm
 * declares 3 markers, or 12 (on a 110 mm beam), where the rendered beam
 * has 11. The 3-marker chain matches 3 of the 11 and the 12-marker one
 * matches 11 with one "hidden": both track, and the self-check must say
 * so with the numbers, on stderr, in calibration.json and in report.md. */
static void check_wrong_count(const char *smalab, const char *markers, const char *length,
                              int declared, int candidates, int never_seen, int with_run)
{
    char dir[256], cmd[1400], path[512], want[256], label[256];
    snprintf(dir, sizeof dir, "%s/smalab_track_count%d_%ld",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", declared, (long)getpid());
    snprintf(cmd, sizeof cmd,
             "%s sample unimorph-step --duration 1.5 -o %s >/dev/null 2>&1 && sed -i "
             "'s/^markers_mm: .*/markers_mm: [%s]/; s/length_mm: 100,/length_mm: %s,/' "
             "%s/actuator.yaml", smalab, dir, markers, length, dir);
    snprintf(label, sizeof label, "%d markers declared: sample and edit", declared);
    if (!check_near(label, run(cmd), 0, 0))
        return;
    snprintf(cmd, sizeof cmd, "%s %s %s 2>%s/err.txt >/dev/null", smalab,
             with_run ? "run" : "track", dir, dir);
    snprintf(label, sizeof label, "%d markers declared: exit 0 (it tracks)", declared);
    check_near(label, run(cmd), 0, 0);
    snprintf(path, sizeof path, "%s/err.txt", dir);
    snprintf(want, sizeof want,
             "marker count: %d bright candidates on the marker chain's line (frame 0) and %d "
             "of the markers never seen, where markers_mm declares %d markers",
             candidates, never_seen, declared);
    snprintf(label, sizeof label, "%d markers declared: the warning on stderr gives the counts",
             declared);
    check_true(label, file_has(path, want));
    core_error err;
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/out/calibration.json", dir);
    cJSON *cal = core_json_read(path, &err);
    const cJSON *rest = cJSON_GetObjectItem(cal, "rest");
    snprintf(label, sizeof label, "%d markers declared: calibration.json counts", declared);
    check_true(label, rest &&
                          cJSON_GetObjectItem(rest, "chain_candidates")->valueint == candidates &&
                          cJSON_GetObjectItem(rest, "markers_never_seen")->valueint == never_seen &&
                          cJSON_IsFalse(cJSON_GetObjectItem(rest, "self_check_ok")));
    cJSON_Delete(cal);
    if (with_run) {
        snprintf(path, sizeof path, "%s/out/report.md", dir);
        snprintf(want, sizeof want,
                 "**Warning:** marker count: %d bright candidates on the marker chain's line and "
                 "%d of the markers never seen, where markers_mm declares %d", candidates,
                 never_seen, declared);
        snprintf(label, sizeof label, "%d markers declared: report.md warns with the counts",
                 declared);
        check_true(label, file_has(path, want));
    }
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_tracking_samples SMALAB\n");
        return 2;
    }
    /* rest limit: issue #14's 0.05 mm goal on the 0.2 mm/px unimorph views */
    check_sample(argv[1], "unimorph-step", "2", NULL, 0.1, 0.99, 0.05);
    check_sample(argv[1], "linear-step", "2", NULL, 0.1, 0.99, 0);
    /* a 135 mm beam curling to ~175 deg at 0.3 mm/px: its clamp marker
     * borders the lit clamp face (located by its edges) */
    check_sample(argv[1], "unimorph-curl", "6", NULL, 0.1, 0.99, 0.05);
    /* A real rig's disturbances (samples/disturb.c): a glint flickering
     * beside the clamp marker; a second marker-like object with the tip
     * leaving the top edge and the camera started 1.5 s before the LED;
     * a probe hiding the clamp marker for the first 0.5 s. */
    check_sample(argv[1], "unimorph-step", "3", "glint=2", 0.2, 0.99, 0.05);
    check_sample(argv[1], "unimorph-step", "3", "second-object,leave-frame,camera-lead=1.5", 0.1,
                 0.99, 0.05);
    check_sample(argv[1], "unimorph-step", "2", "probe=0", 0.1, 0.99, 0.05);
    /* two markers hidden when the chain is first found: the clamp end's two
     * (symmetric spacing: they might be either end's) and two in the middle */
    check_sample(argv[1], "unimorph-step", "2", "probe=0-1", 0.1, 0.99, 0.05);
    check_sample(argv[1], "unimorph-step", "2", "probe=4-5", 0.1, 0.99, 0.05);
    /* at the curl's 0.3 mm/px a clamp glint lies a hidden-marker gap from
     * marker 2: with markers 0 and 1 hidden it must not stand in for them */
    check_sample(argv[1], "unimorph-curl", "6", "probe=0-1", 0.1, 0.99, 0);
    /* at 0.3 mm/px the glint merges with the clamp marker: a window sized
     * to the merge at initialisation centred between them (137 frames of
     * 600 on the glint, no still window before the onset) */
    check_sample(argv[1], "unimorph-curl", "6", "glint=2", 0.2, 0.99, 0.05);
    /* at start-up one marker behind the probe and the tip past the frame's
     * edge: the chain is first found with two of eleven missing */
    check_sample(argv[1], "unimorph-step", "3", "probe=0,start-outside", 0.1, 0.99, 0.05);
    check_wrong_spacing(argv[1]);
    check_wrong_count(argv[1], "0, 10, 20", "100", 3, 11, 0, 1);
    check_wrong_count(argv[1], "0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110", "110", 12, 11,
                      1, 0);
    return check_exit_status();
}
