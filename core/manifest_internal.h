/* manifest_internal.h — the YAML document helpers shared by the
 * recording.yaml and actuator.yaml readers (core/ only, not public).
 *
 * Every value is checked where it is read, so an error names the line of the
 * offending node: "FILE:LINE: what was found, what was expected" (status 2).
 */
#ifndef SMALAB_CORE_MANIFEST_INTERNAL_H
#define SMALAB_CORE_MANIFEST_INTERNAL_H

#include "core.h"

#include <stddef.h>
#include <yaml.h>

/* A parsed YAML file and where its errors go. */
typedef struct manifest_doc {
    yaml_document_t yaml;
    const char *file; /* the name errors are reported under */
    core_error *err;
} manifest_doc;

/* Called for each key of a mapping (manifest_each_pair). */
typedef int (*manifest_pair_fn)(manifest_doc *d, void *user, const char *key, yaml_node_t *key_node,
                                yaml_node_t *value);

/* What a number must be. */
typedef enum manifest_range { ANY, POSITIVE, NONNEG, FRACTION } manifest_range;

/* The node of id `id` in the document. */
yaml_node_t *manifest_node_at(manifest_doc *d, int id);
/* The 1-based line where node `n` starts. */
size_t manifest_line_of(const yaml_node_t *n);
/* Sets d->err to "FILE:LINE: what" (status 2) for node `n`; returns -1. */
int manifest_fail(manifest_doc *d, const yaml_node_t *n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* The text of a scalar node, NULL for a mapping or a list. */
const char *manifest_scalar_text(const yaml_node_t *n);
/* "a mapping", "a list" or "a value", for messages. */
const char *manifest_node_kind(const yaml_node_t *n);
/* Opens and parses `path` into `d`; a syntax error names its line. Only a
 * regular file of at most 1 MiB, nested at most 64 levels, is parsed. */
int manifest_doc_open(manifest_doc *d, const char *path, core_error *err);
/* The same for `len` bytes of YAML text in memory, errors named `name`
 * (the fuzz target's entry: no file system). `text` is only borrowed. */
int manifest_doc_open_text(manifest_doc *d, const char *text, size_t len, const char *name,
                           core_error *err);
/* Calls `on_pair` for each key of mapping `map`; keys must be plain text and
 * appear once. */
int manifest_each_pair(manifest_doc *d, yaml_node_t *map, const char *what,
                       manifest_pair_fn on_pair, void *user);
/* The value of `key` in mapping `map`, or NULL. */
yaml_node_t *manifest_find_key(manifest_doc *d, yaml_node_t *map, const char *key);
/* What range `r` asks for, for messages. */
const char *manifest_range_text(manifest_range r);
/* Whether `v` lies in range `r`. */
int manifest_in_range(manifest_range r, double v);
/* Each getter reads node `n` as the value of `key` into `out`, or fails naming
 * the line and what was expected (-1, d->err set). */
int manifest_get_number(manifest_doc *d, yaml_node_t *n, const char *key, manifest_range r,
                        double *out);
int manifest_get_int(manifest_doc *d, yaml_node_t *n, const char *key, long lo, long hi, long *out);
int manifest_get_bool(manifest_doc *d, yaml_node_t *n, const char *key, int *out);
int manifest_get_text(manifest_doc *d, yaml_node_t *n, const char *key, char *out, size_t cap);
/* Resolves a manifest path against `dir` (absolute paths are kept). */
int manifest_get_path(manifest_doc *d, yaml_node_t *n, const char *key, const char *dir, char *out,
                      size_t cap);
/* A list of numbers, each in range `r`, strictly increasing when asked. */
int manifest_get_number_list(manifest_doc *d, yaml_node_t *n, const char *key, manifest_range r,
                             int increasing, double **out, size_t *count);

/* The numeric key tables of actuator.yaml (actuator_keys.c): one per section. */
typedef enum manifest_key_table {
    MANIFEST_KEYS_SMA,     /* sma.*: core_sma_params */
    MANIFEST_KEYS_BEAM,    /* beam.*: core_actuator */
    MANIFEST_KEYS_TOP,     /* top-level numbers: core_actuator */
    MANIFEST_KEYS_SEGMENT, /* segments[i].*: core_segment */
} manifest_key_table;
/* Reads node `v` as key `key` of `table` (named `prefix` + key in messages),
 * checks its range and plausible range, and stores it in SI at its offset in
 * the struct `base`. Returns 1 when set, 0 when `key` is not in the table,
 * -1 on error (d->err set). */
int manifest_set_number_key(manifest_doc *d, manifest_key_table table, void *base, const char *key,
                            yaml_node_t *v, const char *prefix);
/* Writes `extra` and the table's keys, comma separated, into `buf`. */
void manifest_list_keys(char *buf, size_t cap, manifest_key_table table, const char *extra);
/* How many markers the default layout (every 10 mm from the clamp) puts on a
 * beam of `length_m`. */
size_t manifest_default_marker_count(double length_m);
/* Replaces the markers of `a` by the default layout; -1 when out of memory. */
int manifest_set_default_markers(core_actuator *a);

/* Reads an actuator mapping (a file's root or recording.yaml's inline
 * `actuator:`) into `a`, with defaults for every key not given. */
int manifest_actuator_parse_map(manifest_doc *d, yaml_node_t *map, core_actuator *a);
/* recording.yaml's defaults (ambient 21 C, LED auto, ...) in a zeroed `r`. */
void manifest_recording_defaults(core_recording *r);
/* Reads the recording keys of the open document `d` into `r` (defaults,
 * r->dir and r->name already set) and deletes the document; 0 or -1. */
int manifest_recording_parse(manifest_doc *d, core_recording *r);

#endif
