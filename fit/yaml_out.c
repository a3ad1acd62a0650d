/* yaml_out.c — the fitted actuator.yaml: the input file's own text, with
 * each fitted key's value replaced where the file gives it, or added to its
 * mapping (flow or block) where it does not, so that comments, order and
 * every other key stay as the lab wrote them. libyaml finds the nodes;
 * positions are taken from its line/column marks (columns count
 * characters, so UTF-8 comments do not shift them). */
#include "fit.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

typedef struct edit {
    size_t at, remove;
    char text[160];
} edit;

/* Byte offset of (line, column), both 0-based, column in characters. */
static size_t offset_of(const char *text, size_t line, size_t column)
{
    size_t i = 0;
    for (size_t l = 0; l < line && text[i]; i++)
        l += text[i] == '\n';
    for (size_t c = 0; c < column && text[i] && text[i] != '\n'; c++) {
        i++;
        while ((text[i] & 0xC0) == 0x80) /* UTF-8 continuation bytes */
            i++;
    }
    return i;
}

static size_t mark_offset(const char *text, yaml_mark_t m)
{
    return offset_of(text, m.line, m.column);
}

static yaml_node_t *map_value(yaml_document_t *doc, yaml_node_t *map, const char *key,
                              yaml_node_pair_t **last)
{
    *last = NULL;
    if (!map || map->type != YAML_MAPPING_NODE)
        return NULL;
    for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yaml_document_get_node(doc, p->key);
        *last = p;
        if (k && k->type == YAML_SCALAR_NODE && !strcmp((const char *)k->data.scalar.value, key))
            return yaml_document_get_node(doc, p->value);
    }
    return NULL;
}

/* The edit that gives `key` (dotted: "sma.k_A0_per_C") the text `value`. */
static int plan_edit(const char *text, yaml_document_t *doc, const char *key, const char *value,
                     edit *e)
{
    yaml_node_t *root = yaml_document_get_root_node(doc);
    const char *dot = strchr(key, '.');
    char parent[64] = "";
    const char *leaf = key;
    if (dot) {
        snprintf(parent, sizeof parent, "%.*s", (int)(dot - key), key);
        leaf = dot + 1;
    }
    yaml_node_pair_t *last = NULL;
    yaml_node_t *map = root;
    if (dot) {
        map = map_value(doc, root, parent, &last);
        if (!map) { /* no such mapping: add it at the end as a block */
            e->at = strlen(text);
            e->remove = 0;
            snprintf(e->text, sizeof e->text, "%s%s:\n  %s: %s\n",
                     e->at && text[e->at - 1] != '\n' ? "\n" : "", parent, leaf, value);
            return 0;
        }
    }
    if (!map || map->type != YAML_MAPPING_NODE)
        return -1;
    yaml_node_t *v = map_value(doc, map, leaf, &last);
    if (v && v->type == YAML_SCALAR_NODE) {
        e->at = mark_offset(text, v->start_mark);
        e->remove = mark_offset(text, v->end_mark) - e->at;
        snprintf(e->text, sizeof e->text, "%s", value);
        return 0;
    }
    if (v)
        return -1;
    if (map->data.mapping.style == YAML_FLOW_MAPPING_STYLE) {
        size_t close = mark_offset(text, map->end_mark) - 1; /* the '}' */
        e->at = close;
        e->remove = 0;
        snprintf(e->text, sizeof e->text, "%s%s: %s", last ? ", " : "", leaf, value);
        return 0;
    }
    if (!last) {
        return -1;
    }
    /* A block mapping: a new line after its last pair, at its keys' indent. */
    yaml_node_t *k0 = yaml_document_get_node(doc, map->data.mapping.pairs.start->key);
    yaml_node_t *lv = yaml_document_get_node(doc, last->value);
    size_t end = mark_offset(text, lv->end_mark);
    while (text[end] && text[end] != '\n')
        end++;
    e->at = end;
    e->remove = 0;
    snprintf(e->text, sizeof e->text, "%s%*s%s: %s", end > 0 ? "\n" : "", (int)k0->start_mark.column,
             "", leaf, value);
    if (!text[end] && end > 0 && text[end - 1] == '\n') { /* the file ends in this mapping */
        e->at = end;
        snprintf(e->text, sizeof e->text, "%*s%s: %s\n", (int)k0->start_mark.column, "", leaf, value);
    }
    return 0;
}

static char *read_all(const char *path, core_error *err)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot open", path);
        return NULL;
    }
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    char *t = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (!t || fread(t, 1, (size_t)n, fp) != (size_t)n) {
        free(t);
        fclose(fp);
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot read", path);
        return NULL;
    }
    t[n] = '\0';
    fclose(fp);
    return t;
}

static int by_position_desc(const void *a, const void *b)
{
    const edit *x = a, *y = b;
    return x->at < y->at ? 1 : x->at > y->at ? -1 : 0;
}

int fit_write_actuator_yaml_keys(const char *source_yaml, const char *path, const char *const *keys,
                                 const double *values, size_t n, const char *comment,
                                 core_error *err)
{
    char *text = read_all(source_yaml, err);
    if (!text)
        return -1;
    yaml_parser_t parser;
    yaml_document_t doc;
    int parsed = yaml_parser_initialize(&parser);
    yaml_parser_set_input_string(&parser, (const unsigned char *)text, strlen(text));
    parsed = parsed && yaml_parser_load(&parser, &doc);
    yaml_parser_delete(&parser);
    if (!parsed) {
        free(text);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: does not parse as YAML", source_yaml);
    }
    edit *edits = calloc(n + 1, sizeof *edits);
    int rc = edits ? 0 : core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t i = 0; !rc && i < n; i++) {
        char v[64];
        snprintf(v, sizeof v, "%.9g", values[i]); /* run --actuator reproduces the fit */
        if (plan_edit(text, &doc, keys[i], v, &edits[i]))
            rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot place %s in it", source_yaml,
                                keys[i]);
    }
    yaml_document_delete(&doc);
    if (!rc) {
        /* Apply from the end so earlier offsets stay valid; the comment first. */
        qsort(edits, n, sizeof *edits, by_position_desc);
        core_atomic_file f;
        rc = core_atomic_open(&f, path, "w", err);
        if (!rc) {
            fprintf(f.fp, "# %s\n", comment);
            size_t pos = 0;
            for (size_t i = n; i-- > 0;) { /* ascending */
                fwrite(text + pos, 1, edits[i].at - pos, f.fp);
                fputs(edits[i].text, f.fp);
                pos = edits[i].at + edits[i].remove;
            }
            fputs(text + pos, f.fp);
            rc = core_atomic_commit(&f, err);
        }
    }
    free(edits);
    free(text);
    return rc;
}

int fit_write_actuator_yaml(const char *source_yaml, const core_actuator *a, const fit_result *res,
                            const char *path, const char *comment, core_error *err)
{
    core_actuator fitted;
    if (core_actuator_copy(&fitted, a))
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    double ambient = 0;
    const char *keys[3 * FIT_MAX_PARAMS];
    double values[3 * FIT_MAX_PARAMS];
    size_t n = 0;
    int rc = fit_apply(res->params, res->n_params, res->value, &fitted, &ambient, err);
    for (size_t i = 0; !rc && i < res->n_params; i++) {
        const fit_param_def *d = res->params[i].def;
        static const char *const band[] = {"sma.A_s_C", "sma.A_f_C", "sma.A_pk_C"};
        if (!strcmp(d->name, "A_shift_C"))
            for (int b = 0; b < 3; b++)
                keys[n++] = band[b];
        else if (d->key)
            keys[n++] = d->key;
    }
    for (size_t i = 0; !rc && i < n; i++)
        rc = core_actuator_get_number(&fitted, keys[i], &values[i], err);
    if (!rc)
        rc = fit_write_actuator_yaml_keys(source_yaml, path, keys, values, n, comment, err);
    core_actuator_free(&fitted);
    return rc;
}
