/* The checks a lab expects on a recording's inputs (issue 19 item 7), end to
 * end on a small rendered sample: a sidecar whose frame size is not the
 * video's (a warning naming both sizes), and channels.current pointing at a
 * voltage column (exit 1 naming the column, the value and the limit). */
#include "check.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *smalab;
static char dir[] = "/tmp/smalab-app-inputs-XXXXXX";

/* Runs `cd dir && ARGS` (with "smalab" as the program); the exit status. */
static int sh(const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd %s && %s >stdout.txt 2>stderr.txt", dir, args);
    int rc = system(cmd);
    return rc == -1 ? -1 : WEXITSTATUS(rc);
}

static int run(const char *args)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s %s", smalab, args);
    return sh(cmd);
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(dir))
        return 1;
    smalab = argv[1];
    check_true("sample writes the recording",
               run("sample unimorph-step --size 160x128 --fps 50 --duration 2 --log n6705-csv "
                   "-o rec") == 0);

    /* the sample's sidecar says 160 px wide; make it say 1280 */
    check_true("sidecar edited", sh("sed -i 's/^Horizontal:\\t160\\t/Horizontal:\\t1280\\t/' "
                                    "rec/slomo_*.txt") == 0);
    run("track rec -o out1");
    check_true("sidecar size differs from the video: a warning naming both sizes",
               check_file_has(dir, "stderr.txt", "1280 x 128 px but the video is 160 x 128 px"));
    sh("sed -i 's/^Horizontal:\\t1280\\t/Horizontal:\\t160\\t/' rec/slomo_*.txt");
    run("track rec -o out1b");
    check_true("matching sizes: no warning", !check_file_has(dir, "stderr.txt", "is it this video"));

    /* channels.current on the total-voltage column (~0.8 V idle, ~4.5 V heating) */
    sh("sed -i 's/^  current: 1$/  current: \"Volt avg 1\"/' rec/recording.yaml");
    check_true("a voltage column as the current is exit 1", run("sync rec -o out2") == 1);
    check_true("the message names the column, the value and the limit",
               check_file_has(dir, "stderr.txt", "channels.current (column \"Volt avg 1\") reads") &&
                   check_file_has(dir, "stderr.txt", "more than 1.571 A (100 A/mm^2 through 2 "
                                                     "wire(s) of 0.1 mm)"));
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        return 1;
    return check_exit_status();
}
