/* Interrupted and concurrent writers (core/output_guard.c): a SIGTERM or
 * SIGINT while atomic files are open removes their temporaries and ends the
 * process by that signal; an ignored SIGINT stays ignored; the temporaries
 * of dead processes are removed and those of live ones kept; the output
 * lock refuses a second holder naming its pid; a write that fails says why
 * (errno, here EFBIG under RLIMIT_FSIZE). */
#include "check.h"
#include "core.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char dir[] = "/tmp/smalab-guard-XXXXXX";

static int exists(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    struct stat st;
    return stat(path, &st) == 0;
}

static void touch(const char *name)
{
    check_write_file(dir, name, "x");
}

/* A child opens two atomic files (and a video-style temporary through the
 * registry), tells the parent through `ready`, and waits for `sig`. */
static pid_t child_with_open_files(int sig_ignored, int ready_fd)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid != 0)
        return pid;
    if (sig_ignored)
        signal(SIGINT, SIG_IGN);
    char a[512], b[512], v[512];
    snprintf(a, sizeof a, "%s/a.csv", dir);
    snprintf(b, sizeof b, "%s/b.json", dir);
    snprintf(v, sizeof v, "%s/.overlay.tmp.%ld.mp4", dir, (long)getpid());
    core_atomic_file fa, fb;
    core_error err;
    if (core_atomic_open(&fa, a, "w", &err) || core_atomic_open(&fb, b, "w", &err))
        _exit(3);
    fputs("half a file", fa.fp);
    fflush(fa.fp);
    FILE *fv = fopen(v, "w");
    if (!fv || core_temp_register(v) < 0)
        _exit(3);
    fclose(fv);
    if (write(ready_fd, "r", 1) != 1)
        _exit(3);
    for (;;)
        pause();
}

static int count_temporaries(void)
{
    return check_count_temporaries(dir);
}

/* Sends `sig` to a child holding open atomic files; its wait status. */
static int interrupt_child(int sig, int sig_ignored, int *temps_while_open)
{
    int fds[2];
    if (pipe(fds) != 0)
        return -1;
    pid_t pid = child_with_open_files(sig_ignored, fds[1]);
    char c;
    if (read(fds[0], &c, 1) != 1)
        return -1;
    *temps_while_open = count_temporaries();
    kill(pid, sig);
    if (sig_ignored) {
        usleep(100 * 1000);
        kill(pid, SIGKILL);
    }
    int ws = 0;
    waitpid(pid, &ws, 0);
    close(fds[0]);
    close(fds[1]);
    return ws;
}

static void check_signals(void)
{
    int open_n = 0;
    int ws = interrupt_child(SIGTERM, 0, &open_n);
    check_true("3 temporaries while the files are open", open_n == 3);
    check_true("SIGTERM ends the writer by SIGTERM (shell status 143)",
               WIFSIGNALED(ws) && WTERMSIG(ws) == SIGTERM);
    check_true("SIGTERM leaves no temporary", count_temporaries() == 0);
    check_true("and no final file", !exists("a.csv") && !exists("b.json"));

    ws = interrupt_child(SIGINT, 0, &open_n);
    check_true("SIGINT ends the writer by SIGINT (shell status 130)",
               WIFSIGNALED(ws) && WTERMSIG(ws) == SIGINT);
    check_true("SIGINT leaves no temporary", count_temporaries() == 0);

    ws = interrupt_child(SIGINT, 1, &open_n);
    check_true("an ignored SIGINT stays ignored (the SIGKILL ends it)",
               WIFSIGNALED(ws) && WTERMSIG(ws) == SIGKILL);
    check_true("SIGKILL leaves its 3 temporaries", count_temporaries() == 3);
}

static void check_stale(void)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -f %s/*.tmp.* %s/.*.tmp.*", dir, dir);
    if (system(cmd) != 0)
        exit(1);
    long dead = check_dead_pid(), live = (long)getppid();
    char name[128];
    snprintf(name, sizeof name, "markers.csv.tmp.%ld", dead);
    touch(name);
    snprintf(name, sizeof name, ".overlay.tmp.%ld.mp4", dead);
    touch(name);
    snprintf(name, sizeof name, "sync.json.tmp.%ld", live);
    touch(name);
    touch("notes.tmp.txt");      /* not a temporary's name */
    touch("data.tmp.12x");       /* nor this */
    int n = -1;
    core_error err;
    core_error_clear(&err);
    check_true("stale removal succeeds", core_remove_stale_temporaries(dir, &n, &err) == 0);
    check_true("2 temporaries of a dead process removed", n == 2 && count_temporaries() == 3);
    snprintf(name, sizeof name, "sync.json.tmp.%ld", live);
    check_true("a live process's temporary stays", exists(name));
    check_true("other names stay", exists("notes.tmp.txt") && exists("data.tmp.12x"));
    check_true("a missing folder is fine",
               core_remove_stale_temporaries("/nonexistent/smalab", &n, &err) == 0 && n == 0);
}

static void check_lock(void)
{
    core_error err;
    core_error_clear(&err);
    check_true("the lock is taken", core_output_lock(dir, &err) == 0);
    check_true("taking it again in this process succeeds", core_output_lock(dir, &err) == 0);
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        core_error e;
        core_error_clear(&e);
        int rc = core_output_lock(dir, &e);
        char want[64];
        snprintf(want, sizeof want, "(pid %ld)", (long)getppid());
        _exit(rc != 0 && e.status == CORE_EXIT_FAILURE && strstr(e.message, want) ? 0 : 1);
    }
    int ws = 0;
    waitpid(pid, &ws, 0);
    check_true("another process is refused, naming this pid", WIFEXITED(ws) && WEXITSTATUS(ws) == 0);
    /* The lock is flock(2) on the file: a holder that is not smalab counts. */
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, CORE_OUTPUT_LOCK_NAME);
    int fd = open(path, O_RDONLY);
    check_true("flock sees the lock held", fd >= 0 && flock(fd, LOCK_EX | LOCK_NB) != 0 &&
                                               errno == EWOULDBLOCK);
    if (fd >= 0)
        close(fd);
}

static void check_write_reason(void)
{
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        struct rlimit r = {10000, 10000};
        setrlimit(RLIMIT_FSIZE, &r);
        char path[512];
        snprintf(path, sizeof path, "%s/big.csv", dir);
        core_atomic_file f;
        core_error err;
        core_error_clear(&err);
        if (core_atomic_open(&f, path, "w", &err))
            _exit(3);
        for (int i = 0; i < 1000; i++)
            fputs("0123456789012345678901234567890123456789\n", f.fp);
        int rc = core_atomic_commit(&f, &err);
        printf("     commit: %s\n", err.message);
        fflush(stdout);
        _exit(rc != 0 && strstr(err.message, "write failed: File too large") ? 0 : 1);
    }
    int ws = 0;
    waitpid(pid, &ws, 0);
    check_true("a failed write names its reason (EFBIG)", WIFEXITED(ws) && WEXITSTATUS(ws) == 0);
    check_true("and leaves neither the file nor its temporary",
               !exists("big.csv") && count_temporaries() == 3);
}

int main(void)
{
    if (!mkdtemp(dir))
        return 1;
    check_signals();
    check_stale();
    check_lock();
    check_write_reason();
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0)
        return 1;
    return check_exit_status();
}
