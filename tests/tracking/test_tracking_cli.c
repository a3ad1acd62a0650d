/* `smalab track DIR -o OUT` end to end on a recording folder written here
 * (H.264 video from capture's writer, recording.yaml, actuator.yaml):
 * markers.csv against the rendered truth, xypts.csv in DLTdv's convention,
 * calibration.json, and the exit statuses of the error cases.
 * argv[1]: the smalab program. */
#include "capture.h"
#include "check.h"
#include "core.h"
#include "render.h"

#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define W 640
#define H 512
#define N_MARKERS 6
#define N_FRAMES 30
#define MM_PER_PX 0.2

static const double MARKERS_MM[N_MARKERS] = {0, 15, 30, 45, 60, 75};
static double truth[N_FRAMES][N_MARKERS][2];

static int write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fputs(text, f);
    return fclose(f);
}

static int write_video(const char *path)
{
    core_error err;
    core_error_clear(&err);
    capture_writer *w = capture_writer_open(path, W, H, 1, 30, &err);
    if (!w)
        return -1;
    render_canvas c = {W, H, malloc(sizeof(float) * W * H)};
    uint8_t *frame = malloc(W * H);
    render_rng rng = {21};
    int rc = 0;
    float *still = malloc(sizeof(float) * W * H); /* background and tag, drawn once */
    render_background(&c, 40);
    render_tag(&c, 0, 450, 360, 20.0 / (8 * MM_PER_PX), 200, 25);
    memcpy(still, c.v, sizeof(float) * W * H);
    for (int f = 0; f < N_FRAMES && rc == 0; f++) {
        memcpy(c.v, still, sizeof(float) * W * H);
        double kappa = f < 8 ? 0 : 0.01 * (f - 8) / (N_FRAMES - 9);
        for (int j = 0; j < N_MARKERS; j++) {
            double bx, by;
            beam_point(80, 100, 0.0, kappa, MM_PER_PX, MARKERS_MM[j], &truth[f][j][0],
                       &truth[f][j][1], &bx, &by);
            render_disc(&c, truth[f][j][0], truth[f][j][1], 4.0, 0.8, 150);
        }
        render_quantise(&c, frame, 2.0, &rng);
        rc = capture_writer_write(w, frame, W, &err);
    }
    free(still);
    free(c.v);
    free(frame);
    if (rc) {
        capture_writer_abort(w);
        return -1;
    }
    return capture_writer_close(w, &err);
}

static int run(const char *cmd)
{
    printf("$ %s\n", cmd);
    fflush(stdout);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

typedef struct markers_check {
    size_t rows;
    double ss;
    size_t n;
    int time_ok, header_ok;
} markers_check;

static int on_marker_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                         core_error *err)
{
    (void)err;
    markers_check *m = user;
    if (line == 1) {
        m->header_ok = n_fields == 8 && !strcmp(fields[0], "frame") &&
                       !strcmp(fields[7], "quality");
        return 0;
    }
    m->rows++;
    int f = atoi(fields[0]), j = atoi(fields[2]);
    double t, x, y;
    if (f < 0 || f >= N_FRAMES || j < 0 || j >= N_MARKERS || core_parse_double(fields[1], &t))
        return 0;
    if (fabs(t - f / 100.0) > 1e-9)
        m->time_ok = 0;
    if (!core_parse_double(fields[3], &x) && !core_parse_double(fields[4], &y)) {
        m->ss += (x - truth[f][j][0]) * (x - truth[f][j][0]) +
                 (y - truth[f][j][1]) * (y - truth[f][j][1]);
        m->n++;
    }
    return 0;
}

typedef struct xy_check {
    int header_ok;
    double first_x, first_y;
} xy_check;

static int on_xy_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                     core_error *err)
{
    (void)err;
    xy_check *c = user;
    if (line == 1)
        c->header_ok = n_fields == 2 * N_MARKERS && !strcmp(fields[0], "pt1_cam1_X") &&
                       !strcmp(fields[2 * N_MARKERS - 1], "pt6_cam1_Y");
    else if (line == 2) {
        core_parse_double(fields[0], &c->first_x);
        core_parse_double(fields[1], &c->first_y);
    }
    return 0;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_tracking_cli SMALAB\n");
        return 2;
    }
    const char *smalab = argv[1];
    char dir[] = "/tmp/smalab_track_cli_XXXXXX";
    if (!mkdtemp(dir))
        return 1;
    char path[512], cmd[2048];
    snprintf(path, sizeof path, "%s/clip.mov", dir);
    check_true("video written", write_video(path) == 0);
    snprintf(path, sizeof path, "%s/actuator.yaml", dir);
    write_file(path, "type: unimorph\n"
                     "markers_mm: [0, 15, 30, 45, 60, 75]\n");
    snprintf(path, sizeof path, "%s/recording.yaml", dir);
    write_file(path, "name: cli-test\n"
                     "video: clip.mov\n"
                     "capture_fps: 100\n"
                     "calibration:\n"
                     "  apriltag: {family: tag36h11, id: 0, size_mm: 20.0}\n"
                     "actuator: actuator.yaml\n");
    snprintf(cmd, sizeof cmd, "%s track %s -o %s/out", smalab, dir, dir);
    check_near("smalab track exits 0", run(cmd), 0, 0);

    core_error err;
    core_error_clear(&err);
    markers_check m = {0, 0, 0, 1, 0};
    snprintf(path, sizeof path, "%s/out/markers.csv", dir);
    core_csv_read(path, on_marker_row, &m, &err);
    check_true("markers.csv header", m.header_ok);
    check_near("markers.csv rows", (double)m.rows, N_FRAMES * N_MARKERS, 0);
    check_near("markers.csv positions found", (double)m.n, N_FRAMES * N_MARKERS, 0);
    check_below("markers.csv RMS error vs truth (px, H.264 CRF 23)", sqrt(m.ss / m.n), 0.08);
    check_true("time_s = frame / capture_fps, zero at frame 0", m.time_ok);

    xy_check xy = {0, NAN, NAN};
    snprintf(path, sizeof path, "%s/out/xypts.csv", dir);
    core_csv_read(path, on_xy_row, &xy, &err);
    check_true("xypts.csv DLTdv header", xy.header_ok);
    check_near("xypts.csv X = x_px + 1", xy.first_x, truth[0][0][0] + 1, 0.1);
    check_near("xypts.csv Y = height - y_px", xy.first_y, H - truth[0][0][1], 0.1);

    snprintf(path, sizeof path, "%s/out/calibration.json", dir);
    cJSON *cal = core_json_read(path, &err);
    check_true("calibration.json readable", cal != NULL);
    if (cal) {
        const cJSON *method = cJSON_GetObjectItem(cal, "method");
        check_true("calibration method apriltag",
                   cJSON_IsString(method) && !strcmp(method->valuestring, "apriltag"));
        check_near("calibration mm_per_px (0.5%)",
                   cJSON_GetObjectItem(cal, "mm_per_px")->valuedouble, MM_PER_PX,
                   0.005 * MM_PER_PX);
        const cJSON *origin = cJSON_GetObjectItem(cal, "origin_px");
        check_near("calibration origin x (the clamp, px)",
                   cJSON_GetArrayItem(origin, 0)->valuedouble, 80, 0.3);
        check_near("calibration origin y (px)", cJSON_GetArrayItem(origin, 1)->valuedouble, 100,
                   0.3);
        check_near("calibration axis angle (rad)",
                   cJSON_GetObjectItem(cal, "axis_angle_rad")->valuedouble, 0.0, 3e-3);
        check_near("calibration tag corners", cJSON_GetArraySize(cJSON_GetObjectItem(cal,
                                                                  "tag_corners_px")), 4, 0);
        cJSON_Delete(cal);
    }

    /* Errors: exit 2 for manifest problems, 1 for the video. */
    snprintf(path, sizeof path, "%s/recording.yaml", dir);
    write_file(path, "name: cli-test\nvideo: clip.mov\ncapture_fps: 100\nactuator: actuator.yaml\n");
    snprintf(cmd, sizeof cmd, "%s track %s -o %s/out2 2>&1", smalab, dir, dir);
    check_near("no calibration in the manifest: exit 2", run(cmd), 2, 0);
    snprintf(path, sizeof path, "%s/garbage.mov", dir);
    write_file(path, "this is not a video\n");
    snprintf(path, sizeof path, "%s/recording.yaml", dir);
    write_file(path, "name: cli-test\nvideo: garbage.mov\ncapture_fps: 100\n"
                     "calibration: {mm_per_px: 0.2}\nactuator: actuator.yaml\n");
    check_near("unreadable video: exit 1", run(cmd), 1, 0);
    snprintf(path, sizeof path, "%s/out2/markers.csv", dir);
    check_true("no output left behind by a failed run", access(path, F_OK) != 0);
    snprintf(cmd, sizeof cmd, "%s track 2>&1", smalab);
    check_near("no folder: exit 2", run(cmd), 2, 0);

    /* A video damaged mid-file (issue 19.6): an error naming the video and
     * the frame, unless --allow-truncated (then the frames before it). */
    snprintf(cmd, sizeof cmd, "cp %s/clip.mov %s/damaged.mov", dir, dir);
    check_near("copy", run(cmd), 0, 0);
    snprintf(path, sizeof path, "%s/damaged.mov", dir);
    /* The last frames' data end where the .mov index ("moov") begins. */
    FILE *fp = fopen(path, "r+b");
    long moov = -1;
    for (long pos = 0, c, match = 0; (c = fgetc(fp)) != EOF; pos++) {
        match = c == "moov"[match] ? match + 1 : c == 'm';
        if (match == 4) {
            moov = pos - 7; /* the box starts with its 4-byte size */
            break;
        }
    }
    check_true("video has its index at the end", moov > 1000);
    fseek(fp, moov - 600, SEEK_SET);
    for (int i = 0; i < 400; i++)
        fputc((int)((i * 2654435761u) >> 13) & 0xff, fp);
    fclose(fp);
    snprintf(path, sizeof path, "%s/recording.yaml", dir);
    write_file(path, "name: cli-test\nvideo: damaged.mov\ncapture_fps: 100\n"
                     "calibration: {mm_per_px: 0.2}\nactuator: actuator.yaml\n");
    snprintf(cmd, sizeof cmd, "%s track %s -o %s/out3 > %s/damaged.log 2>&1", smalab, dir, dir,
             dir);
    check_near("damaged video: exit 1", run(cmd), 1, 0);
    check_true("damaged video: message names the video and the frame",
               check_file_has(dir, "damaged.log", "damaged.mov: frame "));
    check_true("damaged video: message names --allow-truncated",
               check_file_has(dir, "damaged.log", "--allow-truncated"));
    snprintf(cmd, sizeof cmd, "%s track %s -o %s/out3 --allow-truncated > %s/damaged.log 2>&1",
             smalab, dir, dir, dir);
    check_near("damaged video, --allow-truncated: exit 0", run(cmd), 0, 0);
    check_true("--allow-truncated: warns how many frames were used",
               check_file_has(dir, "damaged.log", "frames used"));
    m = (markers_check){0, 0, 0, 1, 0};
    snprintf(path, sizeof path, "%s/out3/markers.csv", dir);
    core_csv_read(path, on_marker_row, &m, &err);
    check_true("--allow-truncated: markers.csv has the frames before the damage",
               m.rows > 0 && m.rows < N_FRAMES * N_MARKERS && m.rows % N_MARKERS == 0);

    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
    return check_exit_status();
}
