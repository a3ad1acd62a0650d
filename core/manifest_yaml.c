/* manifest_yaml.c — reading YAML documents for the manifests through
 * libyaml's document API: opening, walking mappings, typed values with
 * the offending line in every error. */
#include "manifest_internal.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
/* ------------------------------------------------------------------------ */
/* Document access                                                          */
/* ------------------------------------------------------------------------ */

yaml_node_t *manifest_node_at(manifest_doc *d, int id)
{
    return yaml_document_get_node(&d->yaml, id);
}

size_t manifest_line_of(const yaml_node_t *n)
{
    return n->start_mark.line + 1;
}

int manifest_fail(manifest_doc *d, const yaml_node_t *n, const char *fmt, ...)
{
    char what[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(what, sizeof what, fmt, ap);
    va_end(ap);
    return core_error_set(d->err, CORE_EXIT_USAGE, "%s:%zu: %s", d->file, manifest_line_of(n),
                          what);
}

const char *manifest_scalar_text(const yaml_node_t *n)
{
    return n->type == YAML_SCALAR_NODE ? (const char *)n->data.scalar.value : NULL;
}

const char *manifest_node_kind(const yaml_node_t *n)
{
    if (n->type == YAML_MAPPING_NODE)
        return "a mapping";
    if (n->type == YAML_SEQUENCE_NODE)
        return "a list";
    return "a value";
}

/* A manifest is a few kB; these bound what a hostile or broken file can cost
 * before libyaml builds a document from it (100k nested levels took 35-86 s). */
#define MANIFEST_MAX_BYTES (1 << 20)
#define MANIFEST_MAX_DEPTH 64

static int syntax_error(manifest_doc *d, const yaml_parser_t *parser)
{
    return core_error_set(d->err, CORE_EXIT_USAGE, "%s:%zu: YAML syntax error: %s", d->file,
                          parser->problem_mark.line + 1,
                          parser->problem ? parser->problem : "unknown");
}

/* One cheap pass of libyaml's event parser: the nesting depth of every
 * mapping and list, refused past MANIFEST_MAX_DEPTH at its line. */
static int check_depth(manifest_doc *d, const char *text, size_t len)
{
    yaml_parser_t parser;
    yaml_parser_initialize(&parser);
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, len);
    int depth = 0, rc = 0, done = 0;
    while (!done && rc == 0) {
        yaml_event_t ev;
        if (!yaml_parser_parse(&parser, &ev)) {
            rc = syntax_error(d, &parser);
            break;
        }
        if (ev.type == YAML_MAPPING_START_EVENT || ev.type == YAML_SEQUENCE_START_EVENT)
            depth++;
        else if (ev.type == YAML_MAPPING_END_EVENT || ev.type == YAML_SEQUENCE_END_EVENT)
            depth--;
        if (depth > MANIFEST_MAX_DEPTH)
            rc = core_error_set(d->err, CORE_EXIT_USAGE,
                                "%s:%zu: nested %d levels deep; a manifest nests at most %d",
                                d->file, ev.start_mark.line + 1, depth, MANIFEST_MAX_DEPTH);
        done = ev.type == YAML_STREAM_END_EVENT;
        yaml_event_delete(&ev);
    }
    yaml_parser_delete(&parser);
    return rc;
}

int manifest_doc_open_text(manifest_doc *d, const char *text, size_t len, const char *name,
                           core_error *err)
{
    d->file = name;
    d->err = err;
    if (len > MANIFEST_MAX_BYTES)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: more than %d bytes (1 MiB), the limit of a manifest", name,
                              MANIFEST_MAX_BYTES);
    if (check_depth(d, text, len))
        return -1;
    yaml_parser_t parser;
    yaml_parser_initialize(&parser);
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, len);
    int ok = yaml_parser_load(&parser, &d->yaml);
    if (!ok)
        syntax_error(d, &parser);
    yaml_parser_delete(&parser);
    if (!ok)
        return -1;
    yaml_node_t *root = yaml_document_get_root_node(&d->yaml);
    if (!root || root->type != YAML_MAPPING_NODE) {
        size_t line = root ? manifest_line_of(root) : 1;
        yaml_document_delete(&d->yaml);
        return core_error_set(err, CORE_EXIT_USAGE, "%s:%zu: expected a mapping of keys", name,
                              line);
    }
    return 0;
}

/* The file's bytes, at most MANIFEST_MAX_BYTES + 1 of them (so that a larger
 * file is seen as larger); a regular file only (not /dev/zero, a FIFO, a folder). */
static char *read_bounded(const char *path, size_t *len, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        core_error_set(err, CORE_EXIT_USAGE, "%s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    struct stat st;
    char *text = NULL;
    if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode))
        core_error_set(err, CORE_EXIT_USAGE, "%s: not a regular file; expected a YAML manifest",
                       path);
    else if (!(text = malloc(MANIFEST_MAX_BYTES + 1)))
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    else if ((*len = fread(text, 1, MANIFEST_MAX_BYTES + 1, fp)), ferror(fp)) {
        core_error_set(err, CORE_EXIT_USAGE, "%s: read error: %s", path, strerror(errno));
        free(text);
        text = NULL;
    }
    fclose(fp);
    return text;
}

int manifest_doc_open(manifest_doc *d, const char *path, core_error *err)
{
    size_t len = 0;
    char *text = read_bounded(path, &len, err);
    if (!text)
        return -1;
    int rc = manifest_doc_open_text(d, text, len, path, err);
    free(text);
    return rc;
}

/* Calls `on_pair` for each key of mapping `map`; keys must be plain text and
 * appear once. */

int manifest_each_pair(manifest_doc *d, yaml_node_t *map, const char *what,
                       manifest_pair_fn on_pair, void *user)
{
    if (map->type != YAML_MAPPING_NODE)
        return manifest_fail(d, map, "%s: expected a mapping of keys, found %s", what,
                             manifest_node_kind(map));
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = manifest_node_at(d, p->key), *v = manifest_node_at(d, p->value);
        const char *key = manifest_scalar_text(k);
        if (!key)
            return manifest_fail(d, k, "%s: expected a plain key, found %s", what,
                                 manifest_node_kind(k));
        for (yaml_node_pair_t *q = map->data.mapping.pairs.start; q < p; q++) {
            const char *earlier = manifest_scalar_text(manifest_node_at(d, q->key));
            if (earlier && !strcmp(earlier, key))
                return manifest_fail(d, k, "%s: key '%s' given twice", what, key);
        }
        if (on_pair(d, user, key, k, v))
            return -1;
    }
    return 0;
}

/* The value of `key` in mapping `map`, or NULL. */
yaml_node_t *manifest_find_key(manifest_doc *d, yaml_node_t *map, const char *key)
{
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        const char *k = manifest_scalar_text(manifest_node_at(d, p->key));
        if (k && !strcmp(k, key))
            return manifest_node_at(d, p->value);
    }
    return NULL;
}

/* ------------------------------------------------------------------------ */
/* Typed values                                                             */
/* ------------------------------------------------------------------------ */

const char *manifest_range_text(manifest_range r)
{
    switch (r) {
    case POSITIVE:
        return "a positive number";
    case NONNEG:
        return "a number >= 0";
    case FRACTION:
        return "a number in [0, 1)";
    default:
        return "a number";
    }
}

int manifest_in_range(manifest_range r, double v)
{
    return !((r == POSITIVE && !(v > 0)) || (r == NONNEG && !(v >= 0)) ||
             (r == FRACTION && !(v >= 0 && v < 1)));
}

int manifest_get_number(manifest_doc *d, yaml_node_t *n, const char *key, manifest_range r,
                        double *out)
{
    const char *text = manifest_scalar_text(n);
    double v = 0;
    *out = 0;
    if (!text || core_parse_double(text, &v))
        return manifest_fail(d, n, "%s: expected %s, found %s%s%s", key, manifest_range_text(r),
                             text ? "'" : manifest_node_kind(n), text ? text : "", text ? "'" : "");
    if (!manifest_in_range(r, v))
        return manifest_fail(d, n, "%s: expected %s, found %s", key, manifest_range_text(r), text);
    *out = v;
    return 0;
}

int manifest_get_int(manifest_doc *d, yaml_node_t *n, const char *key, long lo, long hi, long *out)
{
    const char *text = manifest_scalar_text(n);
    char *end = NULL;
    long v = text ? strtol(text, &end, 10) : 0;
    *out = 0;
    if (!text || end == text || *end != '\0' || v < lo || v > hi)
        return manifest_fail(d, n, "%s: expected a whole number from %ld to %ld, found %s%s%s", key,
                             lo, hi, text ? "'" : manifest_node_kind(n), text ? text : "",
                             text ? "'" : "");
    *out = v;
    return 0;
}

int manifest_get_bool(manifest_doc *d, yaml_node_t *n, const char *key, int *out)
{
    static const char *const yes[] = {"true", "True", "TRUE", "yes", "on"};
    static const char *const no[] = {"false", "False", "FALSE", "no", "off"};
    const char *text = manifest_scalar_text(n);
    for (size_t i = 0; text && i < 5; i++) {
        if (!strcmp(text, yes[i]))
            return *out = 1, 0;
        if (!strcmp(text, no[i]))
            return *out = 0, 0;
    }
    return manifest_fail(d, n, "%s: expected true or false, found %s%s%s", key,
                         text ? "'" : manifest_node_kind(n), text ? text : "", text ? "'" : "");
}

int manifest_get_text(manifest_doc *d, yaml_node_t *n, const char *key, char *out, size_t cap)
{
    const char *text = manifest_scalar_text(n);
    if (!text || !*text)
        return manifest_fail(d, n, "%s: expected text, found %s", key,
                             text ? "nothing" : manifest_node_kind(n));
    if (strlen(text) >= cap)
        return manifest_fail(d, n, "%s: text longer than %zu characters", key, cap - 1);
    snprintf(out, cap, "%s", text);
    return 0;
}

/* Resolves a manifest path against `dir` (absolute paths are kept). */
int manifest_get_path(manifest_doc *d, yaml_node_t *n, const char *key, const char *dir, char *out,
                      size_t cap)
{
    char text[4096];
    if (manifest_get_text(d, n, key, text, sizeof text))
        return -1;
    int len = text[0] == '/' || !dir[0] ? snprintf(out, cap, "%s", text)
                                        : snprintf(out, cap, "%s/%s", dir, text);
    if (len < 0 || (size_t)len >= cap)
        return manifest_fail(d, n, "%s: path too long", key);
    return 0;
}

/* A list of numbers, each in range `r`, strictly increasing when asked. */
int manifest_get_number_list(manifest_doc *d, yaml_node_t *n, const char *key, manifest_range r,
                             int increasing, double **out, size_t *count)
{
    if (n->type != YAML_SEQUENCE_NODE)
        return manifest_fail(d, n, "%s: expected a list of numbers, found %s", key,
                             manifest_node_kind(n));
    size_t len = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    double *v = malloc((len ? len : 1) * sizeof *v);
    if (!v)
        return core_error_set(d->err, CORE_EXIT_FAILURE, "%s: out of memory", d->file);
    for (size_t i = 0; i < len; i++) {
        yaml_node_t *item = manifest_node_at(d, n->data.sequence.items.start[i]);
        if (manifest_get_number(d, item, key, r, &v[i]))
            return free(v), -1;
        if (increasing && i > 0 && !(v[i] > v[i - 1])) {
            manifest_fail(d, item, "%s: expected increasing values, found %g after %g", key, v[i],
                          v[i - 1]);
            free(v);
            return -1;
        }
    }
    free(*out);
    *out = v;
    *count = len;
    return 0;
}
