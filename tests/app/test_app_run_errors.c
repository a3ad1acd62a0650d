/* `smalab run` on broken input: exit statuses 0/1/2 as interfaces.md §2,
 * messages naming the file and line, and no half-written file left.
 * usage: test_app_run_errors PATH/TO/smalab */
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *smalab;
static char dir[] = "/tmp/smalab-app-errors-XXXXXX";

static void write_file(const char *rel, const char *text)
{
    check_write_file(dir, rel, text);
}

/* Runs `smalab ARGS` in `dir`, stderr to dir/stderr.txt; the exit status. */
static int run(const char *args) { return check_run_in(dir, smalab, args); }

static int stderr_has(const char *text)
{
    return check_file_has(dir, "stderr.txt", text);
}

/* No temporary ("*.tmp.*") file in folder `rel`. */
static int no_temporaries(const char *rel)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    return check_count_temporaries(path) == 0;
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(dir))
        return 1;
    smalab = argv[1];

    check_true("run --help is 0", run("run --help") == 0);
    check_true("run without a folder is 2", run("run") == 2);
    check_true("run with an unknown option is 2", run("run --fast x") == 2);
    check_true("run -j 0 is 2", run("run -j 0 x") == 2);
    check_true("a folder that does not exist is 2", run("run nowhere") == 2);

    char cmd[1024];
    snprintf(cmd, sizeof cmd, "mkdir -p %s/bad %s/novideo %s/nofps", dir, dir, dir);
    if (system(cmd) != 0)
        return 1;
    write_file("bad/recording.yaml", "video: v.mov\nactuator: {type: unimorph}\ncapture_fsp: 100\n");
    check_true("unknown manifest key is 2", run("run bad") == 2);
    check_true("the message names recording.yaml:3", stderr_has("bad/recording.yaml:3:"));
    check_true("the message names the key", stderr_has("capture_fsp"));

    write_file("novideo/recording.yaml",
               "video: missing.mov\ncapture_fps: 100\ncalibration: {mm_per_px: 0.1}\n"
               "actuator: {type: unimorph}\n");
    check_true("missing video is 1", run("run novideo") == 1);
    check_true("the message names the video", stderr_has("missing.mov"));
    check_true("no temporary file in novideo/out", no_temporaries("novideo/out"));

    write_file("nofps/recording.yaml",
               "video: frames/%05d.png\ncalibration: {mm_per_px: 0.1}\nactuator: {type: linear}\n");
    check_true("image sequence without capture_fps is 2", run("run nofps") == 2);
    check_true("the message asks for capture_fps", stderr_has("capture_fps"));

    check_true("several recordings, all broken, is 1", run("run -j 2 bad novideo") == 1);
    check_true("each recording is reported", stderr_has("bad: bad manifest") &&
                                                 stderr_has("novideo: failed"));
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        return 1;
    return check_exit_status();
}
