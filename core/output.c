#include "core.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int core_atomic_open(core_atomic_file *f, const char *path, const char *mode, core_error *err)
{
    memset(f, 0, sizeof *f);
    f->temp_slot = -1;
    if (strlen(path) + 32 >= sizeof f->path)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: path too long", path);
    snprintf(f->path, sizeof f->path, "%s", path);
    snprintf(f->tmp_path, sizeof f->tmp_path, "%s.tmp.%ld", path, (long)getpid());
    f->temp_slot = core_temp_register(f->tmp_path);
    f->fp = fopen(f->tmp_path, mode);
    if (!f->fp) {
        int e = errno;
        core_temp_unregister(f->temp_slot);
        f->temp_slot = -1;
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open for writing: %s", path,
                              strerror(e));
    }
    return 0;
}

/* Why writing `tmp_path` fails. A stdio write that failed inside fputs
 * leaves only the stream's error flag (glibc may drop the bytes, and errno
 * is long overwritten), so one more byte is written to learn the reason:
 * a full disk, a quota or a size limit refuse it the same way. 0 when the
 * write now succeeds (the file is removed anyway). */
static int write_error_reason(const char *tmp_path)
{
    int fd = open(tmp_path, O_WRONLY | O_APPEND);
    if (fd < 0)
        return errno;
    int e = write(fd, "\n", 1) < 0 ? errno : 0;
    close(fd);
    return e;
}

int core_atomic_commit(core_atomic_file *f, core_error *err)
{
    if (!f->fp)
        return 0;
    /* The flush reports the reason (ENOSPC, EFBIG...) when the bytes of a
     * failed write are still buffered; otherwise write_error_reason asks. */
    errno = 0;
    int e = fflush(f->fp) != 0 || ferror(f->fp) ? errno : 0;
    int bad = e != 0 || ferror(f->fp);
    if (fclose(f->fp) != 0 && !bad) {
        e = errno;
        bad = 1;
    }
    f->fp = NULL;
    int rc = 0;
    if (bad && !e)
        e = write_error_reason(f->tmp_path);
    if (bad) {
        remove(f->tmp_path);
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: write failed: %s", f->path,
                            e ? strerror(e) : "the system gave no reason");
    } else if (rename(f->tmp_path, f->path) != 0) {
        e = errno;
        remove(f->tmp_path);
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot rename into place: %s", f->path,
                            strerror(e));
    }
    /* After the rename: a signal between the two finds nothing to remove. */
    core_temp_unregister(f->temp_slot);
    f->temp_slot = -1;
    return rc;
}

void core_atomic_abort(core_atomic_file *f)
{
    if (!f->fp)
        return;
    fclose(f->fp);
    f->fp = NULL;
    remove(f->tmp_path);
    core_temp_unregister(f->temp_slot);
    f->temp_slot = -1;
}

int core_mkdir_p(const char *path, core_error *err)
{
    char buf[4096];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: path too long", path);
    for (char *p = buf + 1;; p++) {
        char c = *p;
        if (c != '/' && c != '\0')
            continue;
        *p = '\0';
        if (mkdir(buf, 0777) != 0 && errno != EEXIST)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot create folder: %s", buf,
                                  strerror(errno));
        *p = c;
        if (c == '\0')
            break;
    }
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISDIR(st.st_mode))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: not a folder", path);
    return 0;
}

int core_write_text_atomic(const char *path, const char *text, core_error *err)
{
    core_atomic_file f;
    if (core_atomic_open(&f, path, "w", err))
        return -1;
    fputs(text, f.fp);
    return core_atomic_commit(&f, err);
}

int core_json_write(const char *path, const cJSON *root, core_error *err)
{
    char *text = cJSON_Print(root);
    if (!text)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot serialise JSON", path);
    core_atomic_file f;
    int rc = core_atomic_open(&f, path, "w", err);
    if (rc == 0) {
        fputs(text, f.fp);
        fputc('\n', f.fp);
        rc = core_atomic_commit(&f, err);
    }
    cJSON_free(text);
    return rc;
}

cJSON *core_json_read(const char *path, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        if (n + 1 >= cap) {
            char *p = realloc(buf, cap * 2);
            if (!p) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = p;
            cap *= 2;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, fp);
        if (got == 0)
            break;
        n += got;
    }
    fclose(fp);
    if (!buf) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        return NULL;
    }
    buf[n] = '\0';
    cJSON *root = cJSON_ParseWithLength(buf, n);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        size_t line = 1;
        for (const char *p = buf; at && p < at && *p; p++)
            line += *p == '\n';
        core_error_set(err, CORE_EXIT_FAILURE, "%s:%zu: invalid JSON", path, line);
    }
    free(buf);
    return root;
}

void core_json_add_number(cJSON *obj, const char *key, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(obj, key, v);
    else
        cJSON_AddNullToObject(obj, key);
}
