/* bench_run — `smalab run` end to end on the reference recording:
 * a 640x512, 100 fps, 25 s unimorph-step sample (written once to
 * /tmp/smalab_bench_run/rec and reused). Prints the wall time of every
 * stage, the total as a fraction of the recording's duration (goal <= 0.5
 * on the two cores), and, measured in the same run on the same file, the
 * baseline of one bare decoding pass (capture_read alone): the track stage
 * cannot be faster than that, so track / decode is the cost of tracking and
 * LED detection on top of decoding. Peak memory from getrusage.
 *
 * usage: bench_run [RECORDING_DIR] */
#include "app.h"
#include "capture.h"
#include "core.h"
#include "samples.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int decode_only(const char *video, double *seconds, long *frames)
{
    core_error err;
    core_error_clear(&err);
    double t0 = now_s();
    capture_reader *r = capture_open(video, &err);
    if (!r)
        return fprintf(stderr, "%s\n", err.message), -1;
    capture_frame f;
    int rc;
    while ((rc = capture_read(r, &f, &err)) == 1) {
    }
    *frames = capture_frames_read(r);
    capture_close(r);
    *seconds = now_s() - t0;
    return rc;
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "/tmp/smalab_bench_run/rec";
    const double duration_s = 25.0;
    core_error err;
    core_error_clear(&err);
    char manifest[4200];
    snprintf(manifest, sizeof manifest, "%s/recording.yaml", dir);
    struct stat st;
    if (argc <= 1 && stat(manifest, &st) != 0) {
        samples_options o;
        samples_options_default(&o, "unimorph-step");
        o.width = 640;
        o.height = 512;
        o.fps = 100;
        o.duration_s = duration_s;
        fprintf(stderr, "bench_run: writing the %g s sample to %s (once)\n", duration_s, dir);
        if (samples_generate(&o, dir, &err))
            return fprintf(stderr, "%s\n", err.message), 1;
    }
    core_recording rec;
    if (app_load_recording("bench_run", dir, &rec))
        return 1;
    double decode_s;
    long frames;
    if (decode_only(rec.video_path, &decode_s, &frames))
        return 1;
    char out[4200];
    snprintf(out, sizeof out, "%s/out", dir);
    if (core_mkdir_p(out, &err))
        return fprintf(stderr, "%s\n", err.message), 1;
    app_run_summary *sum = calloc(1, sizeof *sum); /* 25 KB: not on the stack */
    if (!sum)
        return fprintf(stderr, "bench_run: out of memory\n"), 1;
    snprintf(sum->recording, sizeof sum->recording, "%s", dir);
    double t0 = now_s();
    int status = app_pipeline_run(&rec, out, sum);
    double total_s = now_s() - t0;
    double recording_s = (double)frames / 100.0;
    printf("bench_run: %ld frames of 640x512 at 100 fps (%.1f s of recording), status %d\n",
           frames, recording_s, status);
    for (int s = 0; s < APP_STAGE_COUNT; s++)
        printf("  %-8s %-10s %8.3f s\n", app_stage_name((app_stage)s),
               app_stage_state_name(sum->stages[s].state), sum->stages[s].seconds);
    printf("  total             %8.3f s = %.3f x the recording's duration (goal <= 0.5)\n",
           total_s, total_s / recording_s);
    printf("  baseline: one bare decoding pass %.3f s; track stage / decode = %.2f\n", decode_s,
           sum->stages[APP_STAGE_TRACK].seconds / decode_s);
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    printf("  peak memory %.1f MB\n", (double)ru.ru_maxrss / 1024.0);
    core_recording_free(&rec);
    free(sum);
    return status;
}
