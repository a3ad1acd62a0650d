/* output_guard.c — what keeps an output folder consistent when a run is
 * interrupted or when two runs meet there: the registry of this process's
 * live temporary files (removed by the SIGINT/SIGTERM handler), the removal
 * of temporaries that dead processes left, and the folder's lock.
 *
 * The registry is process-wide state on purpose: a signal handler can reach
 * nothing else. It is a fixed table of path copies with one atomic state per
 * slot, so that registering (from any thread) and the handler (which may
 * interrupt a registration) need no lock: the handler only reads slots whose
 * path is complete, and only calls unlink(2), sigaction(2) and raise(3),
 * which are async-signal-safe.
 */
#include "core.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

enum { TEMP_SLOTS = 64, TEMP_PATH_MAX = 4200 };
enum { SLOT_FREE = 0, SLOT_FILLING, SLOT_LIVE };

static char temp_paths[TEMP_SLOTS][TEMP_PATH_MAX];
static atomic_int temp_state[TEMP_SLOTS];
static atomic_int handlers_installed;

static void remove_temporaries_and_die(int sig)
{
    for (int i = 0; i < TEMP_SLOTS; i++)
        if (atomic_load(&temp_state[i]) == SLOT_LIVE)
            unlink(temp_paths[i]);
    /* The default action (installed by SA_RESETHAND) ends the process once
     * the handler returns: the parent sees "killed by SIGTERM" (a shell
     * prints status 128 + signal: 130 for SIGINT, 143 for SIGTERM). */
    raise(sig);
}

/* Installs the handler for `sig` unless the signal is ignored (a run under
 * nohup, or a background job of a non-interactive shell, must stay so). */
static void install_handler(int sig)
{
    struct sigaction old;
    if (sigaction(sig, NULL, &old) != 0 || old.sa_handler == SIG_IGN)
        return;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = remove_temporaries_and_die;
    sa.sa_flags = SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    sigaction(sig, &sa, NULL);
}

int core_temp_register(const char *tmp_path)
{
    if (atomic_exchange(&handlers_installed, 1) == 0) {
        install_handler(SIGINT);
        install_handler(SIGTERM);
    }
    if (strlen(tmp_path) >= TEMP_PATH_MAX)
        return -1;
    for (int i = 0; i < TEMP_SLOTS; i++) {
        int expected = SLOT_FREE;
        if (!atomic_compare_exchange_strong(&temp_state[i], &expected, SLOT_FILLING))
            continue;
        memcpy(temp_paths[i], tmp_path, strlen(tmp_path) + 1);
        atomic_store(&temp_state[i], SLOT_LIVE);
        return i;
    }
    return -1;
}

void core_temp_unregister(int slot)
{
    if (slot >= 0 && slot < TEMP_SLOTS)
        atomic_store(&temp_state[slot], SLOT_FREE);
}

/* The pid in a temporary's name: "<name>.tmp.<pid>" (core_atomic_open) or
 * ".<stem>.tmp.<pid>.<ext>" (capture_writer). 0 when `name` is neither. */
static long temporary_owner(const char *name)
{
    const char *at = NULL;
    for (const char *p = strstr(name, ".tmp."); p; p = strstr(p + 1, ".tmp."))
        at = p;
    if (!at || at == name)
        return 0;
    char *end = NULL;
    long pid = strtol(at + 5, &end, 10);
    if (end == at + 5 || pid <= 0)
        return 0;
    if (*end == '\0')
        return pid;
    if (name[0] == '.' && *end == '.' && !strchr(end + 1, '/'))
        return pid;
    return 0;
}

static int process_exists(long pid)
{
    return kill((pid_t)pid, 0) == 0 || errno != ESRCH;
}

int core_remove_stale_temporaries(const char *dir, int *n_removed, core_error *err)
{
    if (n_removed)
        *n_removed = 0;
    DIR *d = opendir(dir);
    if (!d)
        return errno == ENOENT ? 0
                               : core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot list: %s",
                                                dir, strerror(errno));
    struct dirent *e;
    int rc = 0;
    while ((e = readdir(d))) {
        long pid = temporary_owner(e->d_name);
        if (pid == 0 || pid == (long)getpid() || process_exists(pid))
            continue;
        char path[TEMP_PATH_MAX];
        if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path)
            continue;
        if (unlink(path) == 0) {
            if (n_removed)
                (*n_removed)++;
        } else if (errno != ENOENT && rc == 0) {
            rc = core_error_set(err, CORE_EXIT_FAILURE,
                                "%s: cannot remove a temporary file of process %ld: %s", path,
                                pid, strerror(errno));
        }
    }
    closedir(d);
    return rc;
}

/* The pid written in the lock file, or 0 when it holds none yet or names
 * a process that has ended (the holder is not smalab, or has not written
 * its pid yet). */
static long lock_holder(int fd)
{
    char buf[32] = "";
    ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
    if (n <= 0)
        return 0;
    buf[n] = '\0';
    long pid = strtol(buf, NULL, 10);
    return pid > 0 && process_exists(pid) ? pid : 0;
}

int core_output_lock(const char *dir, core_error *err)
{
    char path[TEMP_PATH_MAX];
    if (snprintf(path, sizeof path, "%s/%s", dir, CORE_OUTPUT_LOCK_NAME) >= (int)sizeof path)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: path too long", dir);
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot create the lock file: %s",
                              path, strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        int e = errno;
        long holder = lock_holder(fd);
        close(fd);
        if (e != EWOULDBLOCK)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot lock: %s", path,
                                  strerror(e));
        if (holder == (long)getpid())
            return 0; /* this process holds it already (one folder named twice) */
        if (holder > 0)
            return core_error_set(err, CORE_EXIT_FAILURE,
                                  "%s: output folder in use by another smalab (pid %ld); wait "
                                  "for it or choose another -o",
                                  dir, holder);
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: output folder in use: %s is locked by another process; "
                              "wait for it or choose another -o",
                              dir, path);
    }
    char pid[32];
    int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
    if (ftruncate(fd, 0) != 0 || pwrite(fd, pid, (size_t)n, 0) != n) {
        int e = errno;
        close(fd);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot write the lock file: %s",
                              path, strerror(e));
    }
    /* The descriptor stays open (and the lock held) until the process ends:
     * the kernel releases it however the process ends, even on SIGKILL. */
    return 0;
}
