/* check.h — the few assertions smalab's tests share.
 *
 * Each check prints one line ("ok"/"FAIL", the name, got vs want) and
 * counts failures; a test's main returns check_exit_status(). Every number
 * a test asserts must come from an independent reference (closed form,
 * published table, finite difference, rendered truth).
 */
#ifndef SMALAB_TESTS_CHECK_H
#define SMALAB_TESTS_CHECK_H

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

static int check_failures;

/* |got - want| <= tol (NaN fails). */
static inline int check_near(const char *name, double got, double want, double tol)
{
    int ok = fabs(got - want) <= tol;
    printf("%s %s: got %.10g, want %.10g +- %.3g\n", ok ? "ok  " : "FAIL", name, got, want, tol);
    check_failures += !ok;
    return ok;
}

/* got <= limit (NaN fails). */
static inline int check_below(const char *name, double got, double limit)
{
    int ok = got <= limit;
    printf("%s %s: got %.10g, limit %.10g\n", ok ? "ok  " : "FAIL", name, got, limit);
    check_failures += !ok;
    return ok;
}

/* A boolean condition with a description. */
static inline int check_true(const char *name, int cond)
{
    printf("%s %s\n", cond ? "ok  " : "FAIL", name);
    check_failures += !cond;
    return cond;
}

/* Writes `text` to DIR/NAME for a test's input files; a failure to write
 * ends the test (exit 1), since nothing after it would mean anything. */
static inline void check_write_file(const char *dir, const char *name, const char *text)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "w");
    if (!fp || fputs(text, fp) < 0 || fclose(fp) != 0) {
        perror(path);
        exit(1);
    }
}

/* 1 when DIR/NAME opens and its first 16 KiB contain `text`. */
static inline int check_file_has(const char *dir, const char *name, const char *text)
{
    char path[512], buf[16384];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *fp = fopen(path, "r");
    if (!fp)
        return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    return strstr(buf, text) != NULL;
}

/* 1 when the files at `a` and `b` both open and hold the same bytes. */
static inline int check_same_bytes(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb;
    while (same) {
        int ca = fgetc(fa), cb = fgetc(fb);
        same = ca == cb;
        if (ca == EOF || cb == EOF)
            break;
    }
    if (fa)
        fclose(fa);
    if (fb)
        fclose(fb);
    return same;
}

/* Runs `smalab ARGS` in folder `dir`, stdout and stderr to dir/stdout.txt
 * and dir/stderr.txt; its exit status (-1 when it did not exit). */
static inline int check_run_in(const char *dir, const char *smalab, const char *args)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd %s && %s %s >stdout.txt 2>stderr.txt", dir, smalab, args);
    int ws = system(cmd);
    return WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
}

/* The names in folder `dir` that hold ".tmp." (temporary files, hidden
 * ones too); 0 when the folder does not exist. */
static inline int check_count_temporaries(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strstr(e->d_name, ".tmp.") != NULL;
    closedir(d);
    return n;
}

/* A pid that no process has now: a child that has exited and been reaped. */
static inline long check_dead_pid(void)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0)
        _exit(0);
    waitpid(pid, NULL, 0);
    return (long)pid;
}

/* Removes a test's scratch folder `dir` and all in it; says so when it cannot. */
static inline void check_remove_tree(const char *dir)
{
    char cmd[4200 + 16];
    snprintf(cmd, sizeof cmd, "rm -rf '%.4190s'", dir);
    if (system(cmd) != 0)
        printf("could not remove %s\n", dir);
}

static inline int check_exit_status(void)
{
    printf("%d check(s) failed\n", check_failures);
    return check_failures ? 1 : 0;
}

#endif
