/* Tests of capture/'s sidecar and frame clock: both firmware schemas, the
 * round trip, implausible sidecars refused with the line, and the clock
 * found for a video (sidecar beside it, else the manifest's capture_fps).
 * The video reader and writer: test_capture_video.c. */
#include "capture.h"
#include "check.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char dir[4096];

/* Older firmware: one `Frame Rate:`. */
static const char OLD_SCHEMA[] =
    "Camera:\tSC1\t\n"
    "Serial number:\t1234\t\n"
    "\n"
    "Horizontal:\t1280\tpixels\n"
    "Vertical:\t1024\tpixels\n"
    "Frame Rate:\t500\tfps\n"
    "Shutter:\t1/1000\t\n"
    "Frame count:\t2500\tframes\n"
    "Pre-trigger frames:\t100\tframes\n"
    "Trigger delay:\t0\tus\n"
    "\n"
    "Date:\t2020-09-01 16:19:49\t\n";

/* Newer firmware, CRLF, three rate segments with durations. */
static const char NEW_SCHEMA[] =
    "Camera:\tSC2+\t\r\n"
    "\r\n"
    "Horizontal:\t640\tpixels\r\n"
    "Vertical:\t512\tpixels\r\n"
    "Pre-trigger Frame Rate:\t100\tfps\r\n"
    "Pre-trigger Duration:\t2\ts\r\n"
    "Post-trigger 1 Frame Rate:\t1000\tfps\r\n"
    "Post-trigger 1 Duration:\t0.5\ts\r\n"
    "Post-trigger 2 Frame Rate:\t200\tfps\r\n"
    "Post-trigger 2 Duration:\t3\ts\r\n"
    "Shutter:\t1/2000\t\r\n"
    "Frame count:\t1300\tframes\r\n"
    "Sensor gain:\t2.0\tx\r\n";

static void test_old_schema(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    check_true("old schema parses",
               capture_sidecar_parse(OLD_SCHEMA, strlen(OLD_SCHEMA), "old.txt", &sc, &err) == 0);
    check_near("old: entries kept (unknown labels too)", (double)sc.n, 10, 0);
    const capture_sidecar_entry *e = capture_sidecar_find(&sc, "camera:");
    check_true("old: unknown label kept", e && strcmp(e->value, "SC1") == 0);
    e = capture_sidecar_find(&sc, "Date");
    check_true("old: value with colons kept whole", e && strcmp(e->value, "2020-09-01 16:19:49") == 0);
    check_near("old: Date line number", e ? (double)e->line : 0, 12, 0);
    check_near("old: groups", e ? e->group : -1, 2, 0);
    e = capture_sidecar_find(&sc, "Frame Rate");
    check_true("old: unit", e && strcmp(e->unit, "fps") == 0);
    capture_clock clk;
    check_true("old: clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("old: one segment", (double)clk.n_segments, 1, 0);
    check_near("old: shutter 1/1000 s", clk.shutter_s, 1e-3, 1e-15);
    check_near("old: frame count", (double)clk.frame_count, 2500, 0);
    check_near("old: width", clk.width, 1280, 0);
    check_near("old: height", clk.height, 1024, 0);
    check_near("old: t(1234) = 1234/500", capture_clock_time(&clk, 1234), 1234.0 / 500, 1e-12);
    check_near("old: frame(t) inverse", capture_clock_frame(&clk, 2.468), 1234, 1e-9);
    char warning[8192];
    check_true("count agrees: no warning",
               capture_clock_check_count(&clk, 2500, "v.mov", warning, sizeof warning) == 0);
    check_true("count differs: warning",
               capture_clock_check_count(&clk, 2499, "v.mov", warning, sizeof warning) == 1);
    check_true("warning names both numbers",
               strstr(warning, "2500") && strstr(warning, "2499") && strstr(warning, "v.mov"));
    capture_sidecar_free(&sc);
}

static void test_new_schema(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    check_true("new schema parses (CRLF)",
               capture_sidecar_parse(NEW_SCHEMA, strlen(NEW_SCHEMA), "new.txt", &sc, &err) == 0);
    const capture_sidecar_entry *e = capture_sidecar_find(&sc, "Sensor gain");
    check_true("new: unknown label kept, no CR in unit", e && strcmp(e->unit, "x") == 0);
    capture_clock clk;
    check_true("new: clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("new: three segments", (double)clk.n_segments, 3, 0);
    check_near("new: segment 1 starts at frame 200", (double)clk.segments[1].first_frame, 200, 0);
    check_near("new: segment 2 starts at frame 700", (double)clk.segments[2].first_frame, 700, 0);
    check_near("new: shutter", clk.shutter_s, 0.0005, 1e-15);
    /* Independent reference: segment-wise k / fps with the earlier segments' durations. */
    check_near("new: t(150) pre-trigger", capture_clock_time(&clk, 150), 1.5, 1e-12);
    check_near("new: t(200) = 2 s", capture_clock_time(&clk, 200), 2.0, 1e-12);
    check_near("new: t(450) = 2 + 250/1000", capture_clock_time(&clk, 450), 2.25, 1e-12);
    check_near("new: t(900) = 2.5 + 200/200", capture_clock_time(&clk, 900), 3.5, 1e-12);
    check_near("new: fps at 450", capture_clock_fps(&clk, 450), 1000, 0);
    check_near("new: fps at 1299", capture_clock_fps(&clk, 1299), 200, 0);
    check_near("new: frame(2.25)", capture_clock_frame(&clk, 2.25), 450, 1e-9);
    check_near("new: frame(3.5)", capture_clock_frame(&clk, 3.5), 900, 1e-9);
    capture_sidecar_free(&sc);

    /* A zero-duration segment is dropped. */
    const char zero[] = "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t0\ts\n"
                        "Post-trigger 1 Frame Rate:\t250\tfps\n";
    check_true("zero-duration parse",
               capture_sidecar_parse(zero, strlen(zero), "z.txt", &sc, &err) == 0);
    check_true("zero-duration clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("zero-duration: one segment", (double)clk.n_segments, 1, 0);
    check_near("zero-duration: t(25) at 250 fps", capture_clock_time(&clk, 25), 0.1, 1e-12);
    capture_sidecar_free(&sc);

    /* Space-separated values with units, a heading line without a colon. */
    const char spaced[] = "Metadata\nFrame Rate: 250 fps\nShutter: 500 us\nNotes: a b c\n";
    check_true("space-separated parse",
               capture_sidecar_parse(spaced, strlen(spaced), "sp.txt", &sc, &err) == 0);
    check_true("space-separated clock", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("space-separated rate", capture_clock_fps(&clk, 0), 250, 0);
    check_near("shutter 500 us", clk.shutter_s, 500e-6, 1e-15);
    const capture_sidecar_entry *notes = capture_sidecar_find(&sc, "Notes");
    check_true("text value kept whole", notes && strcmp(notes->value, "a b c") == 0 && !notes->unit[0]);
    check_true("heading kept as a label", capture_sidecar_find(&sc, "Metadata") != NULL);
    capture_sidecar_free(&sc);

    const char none[] = "Camera:\tSC1\nShutter:\t1/500\n";
    capture_sidecar_parse(none, strlen(none), "none.txt", &sc, &err);
    check_true("no rate: error", capture_clock_from_sidecar(&sc, &clk, &err) != 0);
    check_true("no rate: message names file", strstr(err.message, "none.txt") != NULL);
    capture_sidecar_free(&sc);

    core_error_clear(&err);
    const char bad[] = "Frame Rate:\tfast\tfps\n";
    capture_sidecar_parse(bad, strlen(bad), "bad.txt", &sc, &err);
    check_true("bad rate: error", capture_clock_from_sidecar(&sc, &clk, &err) != 0);
    check_true("bad rate: names file:line", strstr(err.message, "bad.txt:1") != NULL);
    capture_sidecar_free(&sc);
}

static void test_round_trip(void)
{
    capture_sidecar sc;
    core_error err;
    core_error_clear(&err);
    capture_sidecar_init(&sc);
    capture_sidecar_add(&sc, 0, "Camera", "SC1", "", &err);
    capture_sidecar_add(&sc, 1, "Frame Rate", "250", "fps", &err);
    capture_sidecar_add(&sc, 1, "Shutter", "1/500", "", &err);
    capture_sidecar_add(&sc, 1, "Frame count", "77", "frames", &err);
    capture_sidecar_add(&sc, 2, "Notes", "left: clamp", "", &err);
    char path[4200];
    snprintf(path, sizeof path, "%s/rt.txt", dir);
    check_true("sidecar write", capture_sidecar_write(&sc, path, &err) == 0);
    capture_sidecar back;
    check_true("sidecar read back", capture_sidecar_read(path, &back, &err) == 0);
    check_near("round trip: count", (double)back.n, (double)sc.n, 0);
    int same = back.n == sc.n;
    for (size_t i = 0; same && i < sc.n; i++)
        same = strcmp(sc.entries[i].label, back.entries[i].label) == 0 &&
               strcmp(sc.entries[i].value, back.entries[i].value) == 0 &&
               strcmp(sc.entries[i].unit, back.entries[i].unit) == 0 &&
               sc.entries[i].group == back.entries[i].group;
    check_true("round trip: labels, values, units, groups", same);
    FILE *fp = fopen(path, "rb");
    char text[512] = "";
    size_t n = fread(text, 1, sizeof text - 1, fp);
    fclose(fp);
    text[n] = '\0';
    check_true("written layout is Label:\\tvalue\\tunit with blank lines between groups",
               strcmp(text, "Camera:\tSC1\n\nFrame Rate:\t250\tfps\nShutter:\t1/500\n"
                            "Frame count:\t77\tframes\n\nNotes:\tleft: clamp\n") == 0);
    capture_sidecar_free(&sc);
    capture_sidecar_free(&back);
}

/* One sidecar text that the clock must refuse, with a message naming
 * `where` (file:line) and `what` (the value or the limit). */
static void check_refused(const char *name, const char *text, const char *where, const char *what)
{
    capture_sidecar sc;
    capture_clock clk;
    core_error err;
    core_error_clear(&err);
    int parsed = capture_sidecar_parse(text, strlen(text), "imp.txt", &sc, &err) == 0;
    int refused = parsed && capture_clock_from_sidecar(&sc, &clk, &err) != 0;
    check_true(name, refused && strstr(err.message, where) && strstr(err.message, what));
    printf("  (message: %s)\n", err.message);
    capture_sidecar_free(&sc);
}

/* Implausible or self-contradicting sidecars (issue 19 items 4, 5, 11). */
static void test_implausible(void)
{
    check_refused("rate 1e9 refused", "Frame Rate:\t1e9\tfps\n", "imp.txt:1", "1e+07");
    check_refused("rate 1e300 refused", "Frame Rate:\t1e300\tfps\n", "imp.txt:1", "1e+300");
    check_refused("rate 1e-6 refused", "Frame Rate:\t1e-6\tfps\n", "imp.txt:1", "0.1 to");
    check_refused("shutter 10 s refused", "Frame Rate:\t100\tfps\nShutter:\t10\ts\n",
                  "imp.txt:2", "0.01 s");
    check_refused("multi-rate shutter beyond the fastest interval",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\nShutter:\t1/500\n",
                  "imp.txt:4", "0.001 s");
    check_refused("missing post-trigger rate",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Duration:\t2\ts\n",
                  "imp.txt:3", "without a Post-trigger 1 Frame Rate");
    check_refused("pre-trigger only", "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n",
                  "imp.txt:1", "Post-trigger 1 Frame Rate");
    check_refused("single rate beside multi-rate lines",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\nFrame Rate:\t500\tfps\n",
                  "imp.txt:4", "contradicts");
    check_refused("pre-trigger duration 1e300",
                  "Pre-trigger Frame Rate:\t100\tfps\nPre-trigger Duration:\t1e300\ts\n"
                  "Post-trigger 1 Frame Rate:\t1000\tfps\n",
                  "imp.txt:2", "86400");
    check_refused("frame count 1e30", "Frame Rate:\t100\tfps\nFrame count:\t1e30\n",
                  "imp.txt:2", "1000000000000");
    check_refused("horizontal 1e30", "Horizontal:\t1e30\nFrame Rate:\t100\tfps\n",
                  "imp.txt:1", "65536");
    check_refused("vertical -4", "Vertical:\t-4\nFrame Rate:\t100\tfps\n", "imp.txt:1", "65536");

    /* Agreeing single and multi-rate lines, and limits reached exactly, pass. */
    const char ok[] = "Post-trigger 1 Frame Rate:\t1e7\tfps\nFrame Rate:\t1e7\tfps\n"
                      "Shutter:\t0.1\tus\nHorizontal:\t65536\n";
    capture_sidecar sc;
    capture_clock clk;
    core_error err;
    core_error_clear(&err);
    capture_sidecar_parse(ok, strlen(ok), "ok.txt", &sc, &err);
    check_true("limits reached exactly: accepted", capture_clock_from_sidecar(&sc, &clk, &err) == 0);
    check_near("limits: width", clk.width, 65536, 0);
    capture_sidecar_free(&sc);
    check_true("capture_fps 1e9 refused", capture_clock_constant(1e9, &clk, &err) != 0 &&
                                              err.status == CORE_EXIT_USAGE);
}

static void test_errors(void)
{
    core_error err;
    core_error_clear(&err);
    char path[4200];
    snprintf(path, sizeof path, "%s/missing.mov", dir);
    check_true("missing video: NULL", capture_open(path, &err) == NULL);
    check_true("missing video: message names file", strstr(err.message, "missing.mov") != NULL);
    core_error_clear(&err);
    snprintf(path, sizeof path, "%s/garbage.mov", dir);
    FILE *fp = fopen(path, "wb");
    for (int i = 0; i < 5000; i++)
        fputc((i * 7919) & 0xff, fp);
    fclose(fp);
    check_true("garbage video: NULL", capture_open(path, &err) == NULL);
    check_true("garbage video: message names file", strstr(err.message, "garbage.mov") != NULL);
    printf("  (message: %s)\n", err.message);

    capture_clock clk;
    core_error_clear(&err);
    check_true("no sidecar, no fps: error",
               capture_clock_for_video(path, 0, &clk, &err) != 0 && err.status == CORE_EXIT_USAGE);
    check_true("no sidecar: names capture_fps", strstr(err.message, "capture_fps") != NULL);
    core_error_clear(&err);
    check_true("no sidecar, manifest fps",
               capture_clock_for_video(path, 120, &clk, &err) == 0 &&
                   capture_clock_time(&clk, 60) == 0.5);
    snprintf(path, sizeof path, "%s/garbage.txt", dir);
    fp = fopen(path, "w");
    fputs("Frame Rate:\t400\tfps\n", fp);
    fclose(fp);
    snprintf(path, sizeof path, "%s/garbage.mov", dir);
    check_true("sidecar found next to the video, beats capture_fps",
               capture_clock_for_video(path, 120, &clk, &err) == 0 &&
                   capture_clock_fps(&clk, 0) == 400);
    char side[4200];
    capture_sidecar_path("a/b.c/slomo_1.mov", side, sizeof side);
    check_true("sidecar path", strcmp(side, "a/b.c/slomo_1.txt") == 0);
}

int main(void)
{
    snprintf(dir, sizeof dir, "/tmp/smalab_test_capture_clock.%ld", (long)getpid());
    mkdir(dir, 0777);
    test_old_schema();
    test_new_schema();
    test_round_trip();
    test_errors();
    test_implausible();
    check_remove_tree(dir);
    return check_exit_status();
}
