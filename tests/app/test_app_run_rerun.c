/* `smalab run` into an output folder that is not fresh: a rerun after the
 * power log was emptied leaves none of the first run's model/score/sync
 * files and its report shows only this run; temporaries a killed run left
 * are removed; a second run into a locked folder exits 1 naming the
 * holder's pid; `track` or `sync` alone into a run's folder replaces its
 * own files and removes the run's products made from them (a failed sync
 * leaves no sync.json); SIGTERM mid-run leaves no temporary; a model that fails
 * on a current 1000 times too large names the log, its channel and the
 * actuator file.
 * usage: test_app_run_rerun PATH/TO/smalab */
#include "check.h"
#include "core.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static const char *smalab;
static char dir[] = "/tmp/smalab-app-rerun-XXXXXX";

static int run(const char *args) { return check_run_in(dir, smalab, args); }

static int exists(const char *rel)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    struct stat st;
    return stat(path, &st) == 0;
}

/* The names in folder `rel`, sorted, space-separated, into `out`. */
static void listing(const char *rel, char *out, size_t cap)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cd %s/%s && ls -A | sort | tr '\\n' ' ' > %s/ls.txt", dir, rel, dir);
    out[0] = '\0';
    if (system(cmd) != 0)
        return;
    char path[512];
    snprintf(path, sizeof path, "%s/ls.txt", dir);
    FILE *fp = fopen(path, "r");
    if (fp) {
        if (!fgets(out, (int)cap, fp))
            out[0] = '\0';
        fclose(fp);
    }
}

static void check_rerun_after_empty_log(void)
{
    long dead = check_dead_pid();
    char name[128];
    snprintf(name, sizeof name, "out/markers.csv.tmp.%ld", dead);
    check_write_file(dir, name, "half");
    snprintf(name, sizeof name, "out/plots/tip.png.tmp.%ld", dead);
    check_write_file(dir, name, "");
    check_write_file(dir, "rec/datalog.csv", "");
    check_true("the rerun with an empty log is 1", run("run rec -o out") == 1);
    char ls[2048];
    listing("out", ls, sizeof ls);
    printf("     out: %s\n", ls);
    check_true("only this run's files (track, report, plots) remain",
               !strcmp(ls, ".smalab.lock calibration.json markers.csv plots report.md xypts.csv "));
    listing("out/plots", ls, sizeof ls);
    printf("     out/plots: %s\n", ls);
    check_true("the temporaries a killed run left are gone, the figures are this run's",
               !strcmp(ls, "tip.png "));
    check_true("the report says sync failed", check_file_has(dir, "out/report.md", "| sync | failed |"));
    check_true("the report has no Sync section", !check_file_has(dir, "out/report.md", "## Sync"));
    check_true("nor a Scores section", !check_file_has(dir, "out/report.md", "## Scores"));
}

static void check_lock(void)
{
    char path[512];
    snprintf(path, sizeof path, "%s/out/%s", dir, CORE_OUTPUT_LOCK_NAME);
    int fd = open(path, O_RDWR | O_CREAT, 0666);
    char pid[32];
    int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
    check_true("this test holds the folder's lock",
               fd >= 0 && flock(fd, LOCK_EX | LOCK_NB) == 0 && ftruncate(fd, 0) == 0 &&
                   pwrite(fd, pid, (size_t)n, 0) == n);
    check_true("a run into the locked folder is 1", run("run rec -o out") == 1);
    char want[64];
    snprintf(want, sizeof want, "in use by another smalab (pid %ld)", (long)getpid());
    check_true("the message names the holder's pid", check_file_has(dir, "stderr.txt", want));
    check_true("and the run touched nothing", exists("out/report.md") &&
                                                  check_file_has(dir, "out/report.md",
                                                                 "| sync | failed |"));
    if (fd >= 0)
        close(fd);
    check_true("once released, the run goes through", run("run rec -o out") == 0);
    check_true("its sync.json is back", exists("out/sync.json") && exists("out/scores.json"));
}

/* After a whole run: `track` alone replaces the tracks and removes what was
 * made from the old ones (model, scores, figures, report), naming them,
 * and keeps sync's files; `sync` on an empty log fails leaving no sync.json
 * or signals.csv of the earlier run, and keeps the tracks. */
static void check_stage_commands_own_outputs(void)
{
    check_true("a whole run first", run("run rec -o out") == 0 && exists("out/report.md") &&
                                        exists("out/plots/strain.png"));
    check_true("track alone is 0", run("track rec -o out") == 0);
    char ls[2048];
    listing("out", ls, sizeof ls);
    printf("     out after track: %s\n", ls);
    check_true("track: its files and sync's remain, the run's products are gone",
               !strcmp(ls, ".smalab.lock calibration.json markers.csv plots signals.csv sync.json "
                           "xypts.csv "));
    listing("out/plots", ls, sizeof ls);
    check_true("track: no figure of the old tracks", !strcmp(ls, ""));
    check_true("track: stderr names what it removed",
               check_file_has(dir, "stderr.txt", "removed the earlier run's model.csv") &&
                   check_file_has(dir, "stderr.txt", "report.md"));
    check_write_file(dir, "rec/datalog.csv", "");
    check_true("sync alone on an empty log is 1", run("sync rec -o out") == 1);
    listing("out", ls, sizeof ls);
    printf("     out after the failed sync: %s\n", ls);
    check_true("sync: no sync.json or signals.csv of the earlier run, the tracks stay",
               !strcmp(ls, ".smalab.lock calibration.json markers.csv plots xypts.csv "));
}

static int temporaries_in(const char *rel)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, rel);
    return check_count_temporaries(path);
}

/* SIGTERM after `delay_us`: the run ends by the signal (or had finished,
 * exit 0), and leaves no temporary whenever it came. */
static void check_sigterm(long delay_us)
{
    char out[512], rec[512];
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(rec, sizeof rec, "%s/rec", dir);
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        int null = open("/dev/null", O_WRONLY);
        dup2(null, 2);
        execl(smalab, smalab, "run", rec, "-o", out, (char *)NULL);
        _exit(127);
    }
    usleep((useconds_t)delay_us);
    kill(pid, SIGTERM);
    int ws = 0;
    waitpid(pid, &ws, 0);
    char label[128];
    snprintf(label, sizeof label, "SIGTERM after %.1f s: ended by it (or done before)",
             delay_us / 1e6);
    check_true(label, (WIFSIGNALED(ws) && WTERMSIG(ws) == SIGTERM) ||
                          (WIFEXITED(ws) && WEXITSTATUS(ws) == 0));
    check_true("no temporary left", temporaries_in("out") + temporaries_in("out/plots") == 0);
}

/* rec/datalog.csv (N6705 CSV: Sample,Volt avg 1,Curr avg 1,...) with the
 * current column times `factor`. */
static int scale_current(double factor)
{
    char in[512], out[512], line[512];
    snprintf(in, sizeof in, "%s/log.bak", dir);
    snprintf(out, sizeof out, "%s/rec/datalog.csv", dir);
    FILE *fi = fopen(in, "r"), *fo = fopen(out, "w");
    if (!fi || !fo)
        return -1;
    while (fgets(line, sizeof line, fi)) {
        long sample;
        double v1, c, v2, v3;
        if (sscanf(line, "%ld,%lf,%lf,%lf,%lf", &sample, &v1, &c, &v2, &v3) == 5)
            fprintf(fo, "%ld,%.9g,%.9g,%.9g,%.9g\n", sample, v1, c * factor, v2, v3);
        else
            fputs(line, fo);
    }
    fclose(fi);
    return fclose(fo);
}

static void check_model_failure_names_inputs(void)
{
    /* x1000 (a log in mA) is refused at sync, before the model (docs/checks.md). */
    check_true("the log's current scaled by 1000", scale_current(1000) == 0);
    check_true("the run is 1", run("run rec -o out") == 1);
    check_true("sync names the channel and the limit",
               check_file_has(dir, "stderr.txt", "not a current for this actuator"));
    /* x3.9 (0.77 A) is plausible for the wire but drives the model past its
     * jump conditions. */
    check_true("the log's current scaled by 3.9", scale_current(3.9) == 0);
    check_true("the run is 1", run("run rec -o out") == 1);
    check_true("the model failed", check_file_has(dir, "stderr.txt", "model failed"));
    check_true("the message names the log and its channel",
               check_file_has(dir, "stderr.txt", "current from rec/datalog.csv, channels.current "
                                                 "output 1, peak"));
    check_true("the actuator file and the ambient",
               check_file_has(dir, "stderr.txt", "actuator rec/actuator.yaml") &&
                   check_file_has(dir, "stderr.txt", "ambient_C 21 from rec/recording.yaml"));
    check_true("and the run left no model.csv", !exists("out/model.csv"));
}

int main(int argc, char **argv)
{
    if (argc < 2 || !mkdtemp(dir))
        return 1;
    smalab = argv[1];
    if (run("sample linear-step -o rec --duration 3 --size 320x256 --log n6705-csv") != 0)
        return 1;
    check_true("the first run is 0", run("run rec -o out") == 0);
    check_true("it wrote sync.json, model.csv, scores.json",
               exists("out/sync.json") && exists("out/model.csv") && exists("out/scores.json"));
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cp %s/rec/datalog.csv %s/log.bak", dir, dir);
    if (system(cmd) != 0)
        return 1;
    check_rerun_after_empty_log();
    snprintf(cmd, sizeof cmd, "cp %s/log.bak %s/rec/datalog.csv", dir, dir);
    if (system(cmd) != 0)
        return 1;
    check_lock();
    check_stage_commands_own_outputs();
    snprintf(cmd, sizeof cmd, "cp %s/log.bak %s/rec/datalog.csv", dir, dir);
    if (system(cmd) != 0)
        return 1;
    for (long us = 300000; us <= 1500000; us += 600000)
        check_sigterm(us);
    check_model_failure_names_inputs();
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        return 1;
    return check_exit_status();
}
