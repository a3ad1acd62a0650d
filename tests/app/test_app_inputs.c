/* The checks a lab expects on a recording's inputs (issue 19 item 7), end to
 * end on a small rendered sample: a sidecar whose frame size is not the
 * video's (a warning naming both sizes), a gap in the power log (report.md's
 * Warnings name it with its length and the limit, as does the sidecar's
 * size), and channels.current pointing at a voltage column (exit 1 naming
 * the column, the value and the limit). */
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
    check_true("run without a warning", run("run rec -o out0") == 0);
    check_true("report.md: no Warnings section", !check_file_has(dir, "out0/report.md", "## Warnings"));

    /* 100 samples (1500-1599) cut from the 1 kHz log: a gap of 101 intervals
     * of 1.00352 ms (the header's) = 0.101356 s, over the limit of 5
     * intervals = 0.0050176 s; and the sidecar's size wrong again */
    check_true("log cut", sh("cp rec/datalog.csv log.bak && (awk -F, 'NR <= 8 || $1 + 0 < 1500 "
                             "|| $1 + 0 >= 1600' log.bak > rec/datalog.csv)") == 0);
    sh("sed -i 's/^Horizontal:\t160\t/Horizontal:\t1280\t/' rec/slomo_*.txt");
    check_true("run with a log gap and a wrong sidecar size is 0", run("run rec -o out3") == 0);
    check_true("report.md has a Warnings section", check_file_has(dir, "out3/report.md", "## Warnings"));
    check_true("report.md: the gap, its length and the limit",
               check_file_has(dir, "out3/report.md", "1 gap(s) longer than the limit of 5 sample "
                                                     "intervals (0.0050176 s); the longest is "
                                                     "0.101356 s"));
    check_true("report.md: the sidecar's size against the video's",
               check_file_has(dir, "out3/report.md", "1280 x 128 px but the video is 160 x 128 px"));
    check_true("sync.json: log_gaps", check_file_has(dir, "out3/sync.json", "\"log_gaps\""));
    sh("sed -i 's/^Horizontal:\t1280\t/Horizontal:\t160\t/' rec/slomo_*.txt && "
       "cp log.bak rec/datalog.csv");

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
