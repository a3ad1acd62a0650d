/* sidecar.c — the Edgertronic metadata file `<video basename>.txt` as a
 * generic label -> (value, unit) map, and its writer. */
#include "capture.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

void capture_sidecar_init(capture_sidecar *sc) { memset(sc, 0, sizeof *sc); }

void capture_sidecar_free(capture_sidecar *sc)
{
    free(sc->entries);
    memset(sc, 0, sizeof *sc);
}

/* "100", "1/500", "-2.5e3" as a whole string; NaN otherwise. */
static double parse_number(const char *text)
{
    char *end;
    errno = 0;
    double a = strtod(text, &end);
    if (end == text || errno)
        return NAN;
    if (*end == '/') {
        const char *den_text = end + 1;
        double b = strtod(den_text, &end);
        if (end == den_text || b == 0.0)
            return NAN;
        a /= b;
    }
    while (isspace((unsigned char)*end))
        end++;
    return *end == '\0' && isfinite(a) ? a : NAN;
}

static void copy_trimmed(char *dst, size_t size, const char *src, size_t len)
{
    while (len && isspace((unsigned char)*src))
        src++, len--;
    while (len && isspace((unsigned char)src[len - 1]))
        len--;
    if (len >= size)
        len = size - 1;
    memcpy(dst, src, len);
    dst[len] = '\0';
}

static int add_entry(capture_sidecar *sc, core_error *err, const char *name)
{
    if (sc->n == sc->capacity) {
        size_t cap = sc->capacity ? 2 * sc->capacity : 32;
        capture_sidecar_entry *e = realloc(sc->entries, cap * sizeof *e);
        if (!e)
            return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", name);
        sc->entries = e;
        sc->capacity = cap;
    }
    memset(&sc->entries[sc->n], 0, sizeof sc->entries[sc->n]);
    sc->n++;
    return 0;
}

/* Splits the text after the label's ':' into value and unit: tab separated
 * fields when there are tabs; else "number unit" when it reads so; else the
 * whole text is the value. */
static void split_value(capture_sidecar_entry *e, const char *rest, size_t len)
{
    const char *tab = memchr(rest, '\t', len);
    while (tab && tab == rest) { /* leading tabs separate the label */
        rest++, len--;
        tab = memchr(rest, '\t', len);
    }
    if (tab) {
        copy_trimmed(e->value, sizeof e->value, rest, (size_t)(tab - rest));
        copy_trimmed(e->unit, sizeof e->unit, tab + 1, len - (size_t)(tab - rest) - 1);
    } else {
        copy_trimmed(e->value, sizeof e->value, rest, len);
        char *space = strrchr(e->value, ' ');
        if (space && isnan(parse_number(e->value))) {
            *space = '\0';
            if (!isnan(parse_number(e->value)) && strlen(space + 1) < sizeof e->unit)
                snprintf(e->unit, sizeof e->unit, "%s", space + 1);
            else
                *space = ' ';
        }
    }
    e->number = parse_number(e->value);
}

int capture_sidecar_parse(const char *text, size_t len, const char *name, capture_sidecar *sc,
                          core_error *err)
{
    capture_sidecar_init(sc);
    snprintf(sc->path, sizeof sc->path, "%s", name);
    if (memchr(text, '\0', len)) {
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: not a text sidecar (NUL byte); expected `Label:<TAB>value` "
                              "lines",
                              name);
    }
    int group = 0, group_used = 0;
    size_t line = 0;
    for (size_t pos = 0; pos < len;) {
        const char *start = text + pos;
        const char *nl = memchr(start, '\n', len - pos);
        size_t n = nl ? (size_t)(nl - start) : len - pos;
        pos += n + (nl != NULL);
        line++;
        if (n && start[n - 1] == '\r')
            n--;
        size_t blank = 0;
        while (blank < n && isspace((unsigned char)start[blank]))
            blank++;
        if (blank == n) { /* a blank line ends a group */
            if (group_used)
                group++, group_used = 0;
            continue;
        }
        if (add_entry(sc, err, name)) {
            capture_sidecar_free(sc);
            return -1;
        }
        capture_sidecar_entry *e = &sc->entries[sc->n - 1];
        e->line = line;
        e->group = group;
        group_used = 1;
        const char *colon = memchr(start, ':', n);
        if (!colon) { /* a heading or note: kept as a label without value */
            copy_trimmed(e->label, sizeof e->label, start, n);
            e->number = NAN;
            continue;
        }
        copy_trimmed(e->label, sizeof e->label, start, (size_t)(colon - start));
        split_value(e, colon + 1, n - (size_t)(colon - start) - 1);
    }
    return 0;
}

int capture_sidecar_read(const char *path, capture_sidecar *sc, core_error *err)
{
    capture_sidecar_init(sc);
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open sidecar: %s", path,
                              strerror(errno));
    /* Sidecars are a few hundred bytes; anything beyond 1 MB is not one. */
    enum { MAX_SIZE = 1 << 20 };
    char *text = malloc(MAX_SIZE);
    size_t len = text ? fread(text, 1, MAX_SIZE, fp) : 0;
    int too_big = text && len == MAX_SIZE && fgetc(fp) != EOF;
    int bad = ferror(fp);
    fclose(fp);
    int rc;
    if (!text)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    else if (bad)
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: read error", path);
    else if (too_big)
        rc = core_error_set(err, CORE_EXIT_FAILURE,
                            "%s: larger than 1 MB; expected an Edgertronic metadata text file",
                            path);
    else
        rc = capture_sidecar_parse(text, len, path, sc, err);
    free(text);
    return rc;
}

const capture_sidecar_entry *capture_sidecar_find(const capture_sidecar *sc, const char *label)
{
    size_t n = strlen(label);
    if (n && label[n - 1] == ':')
        n--;
    for (size_t i = 0; i < sc->n; i++)
        if (strlen(sc->entries[i].label) == n && strncasecmp(sc->entries[i].label, label, n) == 0)
            return &sc->entries[i];
    return NULL;
}

int capture_sidecar_add(capture_sidecar *sc, int group, const char *label, const char *value,
                        const char *unit, core_error *err)
{
    if (strlen(label) >= sizeof sc->entries[0].label ||
        strlen(value) >= sizeof sc->entries[0].value ||
        strlen(unit) >= sizeof sc->entries[0].unit || strchr(label, ':') ||
        strpbrk(value, "\t\n") || strpbrk(unit, "\t\n"))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "sidecar entry '%s': label, value or unit too long or contains "
                              "a separator",
                              label);
    if (add_entry(sc, err, "sidecar"))
        return -1;
    capture_sidecar_entry *e = &sc->entries[sc->n - 1];
    snprintf(e->label, sizeof e->label, "%s", label);
    snprintf(e->value, sizeof e->value, "%s", value);
    snprintf(e->unit, sizeof e->unit, "%s", unit);
    e->number = parse_number(value);
    e->group = group;
    return 0;
}

int capture_sidecar_write(const capture_sidecar *sc, const char *path, core_error *err)
{
    core_atomic_file f;
    if (core_atomic_open(&f, path, "wb", err))
        return -1;
    for (size_t i = 0; i < sc->n; i++) {
        const capture_sidecar_entry *e = &sc->entries[i];
        if (i > 0 && e->group != sc->entries[i - 1].group)
            fputc('\n', f.fp);
        if (e->unit[0])
            fprintf(f.fp, "%s:\t%s\t%s\n", e->label, e->value, e->unit);
        else
            fprintf(f.fp, "%s:\t%s\n", e->label, e->value);
    }
    return core_atomic_commit(&f, err);
}

void capture_sidecar_path(const char *video_path, char *out, size_t out_size)
{
    const char *slash = strrchr(video_path, '/');
    const char *base = slash ? slash + 1 : video_path;
    const char *dot = strrchr(base, '.');
    int stem = (int)(dot && dot != base ? dot - video_path : (long)strlen(video_path));
    snprintf(out, out_size, "%.*s.txt", stem, video_path);
}
