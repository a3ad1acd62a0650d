/* actuator_manifest.c — actuator.yaml (interfaces.md §1): its sections, lists and defaults read
 * into a core_actuator. The numeric keys, their units and ranges are in actuator_keys.c. */
#include "manifest_internal.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ------------------------------------------------------------------------ */
/* Actuator                                                                 */
/* ------------------------------------------------------------------------ */

typedef struct actuator_parse {
    core_actuator *a;
    int has_markers, has_beam_length, has_C_As;
} actuator_parse;

static int sma_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k, yaml_node_t *v)
{
    actuator_parse *p = user;
    if (!strcmp(key, "wires")) {
        long w;
        if (manifest_get_int(d, v, "sma.wires", 1, 1000, &w))
            return -1;
        p->a->sma.wires = (int)w;
        return 0;
    }
    int r = manifest_set_number_key(d, MANIFEST_KEYS_SMA, &p->a->sma, key, v, "sma.");
    if (r < 0)
        return -1;
    if (r == 0) {
        char known[1024];
        manifest_list_keys(known, sizeof known, MANIFEST_KEYS_SMA, "wires");
        return manifest_fail(d, k, "unknown key 'sma.%s' (expected one of: %s)", key, known);
    }
    p->has_C_As |= !strcmp(key, "C_As_MPa_per_C");
    return 0;
}

/* profile_mm: [[s, width, thickness], ...] with s increasing. */
static int get_profile(manifest_doc *d, core_actuator *a, yaml_node_t *n)
{
    if (n->type != YAML_SEQUENCE_NODE)
        return manifest_fail(
            d, n, "beam.profile_mm: expected a list of [s, width, thickness] rows, found %s",
            manifest_node_kind(n));
    size_t len = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    core_profile_point *pts = calloc(len ? len : 1, sizeof *pts);
    if (!pts)
        return core_error_set(d->err, CORE_EXIT_FAILURE, "%s: out of memory", d->file);
    for (size_t i = 0; i < len; i++) {
        yaml_node_t *row = manifest_node_at(d, n->data.sequence.items.start[i]);
        double *v = NULL;
        size_t count = 0;
        if (manifest_get_number_list(d, row, "beam.profile_mm row", NONNEG, 0, &v, &count))
            return free(pts), -1;
        int bad =
            count != 3 || !(v[1] > 0) || !(v[2] > 0) || (i > 0 && !(v[0] * 1e-3 > pts[i - 1].s_m));
        if (!bad)
            pts[i] = (core_profile_point){v[0] * 1e-3, v[1] * 1e-3, v[2] * 1e-3};
        free(v);
        if (bad)
            return free(pts), manifest_fail(d, row,
                                            "beam.profile_mm: expected [s, width, thickness] in mm "
                                            "with width, thickness > 0 and s increasing");
    }
    if (len < 2)
        return free(pts), manifest_fail(d, n, "beam.profile_mm: expected at least 2 rows");
    free(a->profile);
    a->profile = pts;
    a->n_profile = len;
    return 0;
}

static int beam_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k, yaml_node_t *v)
{
    actuator_parse *p = user;
    if (!strcmp(key, "profile_mm"))
        return get_profile(d, p->a, v);
    int r = manifest_set_number_key(d, MANIFEST_KEYS_BEAM, p->a, key, v, "beam.");
    if (r == 0) {
        char known[512];
        manifest_list_keys(known, sizeof known, MANIFEST_KEYS_BEAM, "profile_mm");
        return manifest_fail(d, k, "unknown key 'beam.%s' (expected one of: %s)", key, known);
    }
    p->has_beam_length |= !strcmp(key, "length_mm");
    return r < 0 ? -1 : 0;
}

typedef struct segment_parse {
    core_segment *s;
    int has_length;
} segment_parse;

static int segment_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                        yaml_node_t *v)
{
    segment_parse *p = user;
    if (!strcmp(key, "side")) {
        double x;
        if (manifest_get_number(d, v, "segments.side", ANY, &x))
            return -1;
        if (x != 1 && x != -1)
            return manifest_fail(d, v, "segments.side: expected +1 or -1, found %g", x);
        p->s->side = (int)x;
        return 0;
    }
    int r = manifest_set_number_key(d, MANIFEST_KEYS_SEGMENT, p->s, key, v, "segments.");
    if (r == 0)
        return manifest_fail(
            d, k, "unknown key 'segments.%s' (expected one of: length_mm, offset_mm, side)", key);
    p->has_length |= !strcmp(key, "length_mm");
    return r < 0 ? -1 : 0;
}

static int get_segments(manifest_doc *d, core_actuator *a, yaml_node_t *n)
{
    if (n->type != YAML_SEQUENCE_NODE)
        return manifest_fail(d, n,
                             "segments: expected a list of {length_mm, offset_mm, side}, found %s",
                             manifest_node_kind(n));
    size_t len = (size_t)(n->data.sequence.items.top - n->data.sequence.items.start);
    if (len == 0)
        return manifest_fail(d, n, "segments: expected at least one segment");
    core_segment *segs = calloc(len, sizeof *segs);
    if (!segs)
        return core_error_set(d->err, CORE_EXIT_FAILURE, "%s: out of memory", d->file);
    for (size_t i = 0; i < len; i++) {
        yaml_node_t *item = manifest_node_at(d, n->data.sequence.items.start[i]);
        segs[i] = (core_segment){0, NAN, +1};
        segment_parse sp = {&segs[i], 0};
        if (manifest_each_pair(d, item, "segments entry", segment_pair, &sp))
            return free(segs), -1;
        if (!sp.has_length)
            return free(segs), manifest_fail(d, item, "segments: missing required key 'length_mm'");
    }
    free(a->segments);
    a->segments = segs;
    a->n_segments = len;
    return 0;
}

/* wiring: continuous | per_segment (spec §4.3). */
static int get_wiring(manifest_doc *d, yaml_node_t *n, core_wiring *out)
{
    char text[32];
    if (manifest_get_text(d, n, "wiring", text, sizeof text))
        return -1;
    if (!strcmp(text, "continuous"))
        *out = CORE_WIRING_CONTINUOUS;
    else if (!strcmp(text, "per_segment"))
        *out = CORE_WIRING_PER_SEGMENT;
    else
        return manifest_fail(d, n, "wiring: expected continuous or per_segment, found '%s'", text);
    return 0;
}

static int actuator_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                         yaml_node_t *v)
{
    actuator_parse *p = user;
    core_actuator *a = p->a;
    if (!strcmp(key, "type"))
        return 0; /* read first, by manifest_actuator_parse_map */
    if (!strcmp(key, "sma"))
        return manifest_each_pair(d, v, "sma", sma_pair, p);
    if (!strcmp(key, "beam"))
        return manifest_each_pair(d, v, "beam", beam_pair, p);
    if (!strcmp(key, "segments"))
        return get_segments(d, a, v);
    if (!strcmp(key, "gravity"))
        return manifest_get_bool(d, v, "gravity", &a->gravity);
    if (!strcmp(key, "markers_mm")) {
        p->has_markers = 1;
        if (manifest_get_number_list(d, v, "markers_mm", NONNEG, 1, &a->markers_mm, &a->n_markers))
            return -1;
        return a->n_markers ? 0 : manifest_fail(d, v, "markers_mm: expected at least one marker");
    }
    if (!strcmp(key, "taps_mm"))
        return manifest_get_number_list(d, v, "taps_mm", NONNEG, 1, &a->taps_mm, &a->n_taps);
    if (!strcmp(key, "holders_mm")) {
        if (manifest_get_number_list(d, v, "holders_mm", POSITIVE, 1, &a->holders_mm,
                                     &a->n_holders))
            return -1;
        return a->n_holders ? 0 : manifest_fail(d, v, "holders_mm: expected at least one holder");
    }
    if (!strcmp(key, "wiring"))
        return get_wiring(d, v, &a->wiring);
    int r = manifest_set_number_key(d, MANIFEST_KEYS_TOP, a, key, v, "");
    if (r == 0) {
        char known[512];
        manifest_list_keys(
            known, sizeof known, MANIFEST_KEYS_TOP,
            "type, sma, beam, segments, wiring, gravity, markers_mm, taps_mm, holders_mm");
        return manifest_fail(d, k, "unknown key '%s' (expected one of: %s)", key, known);
    }
    a->has_holder_height |= r > 0 && !strcmp(key, "holder_height_mm");
    return r < 0 ? -1 : 0;
}
/* Markers every 10 mm from the clamp to the tip (the seed's layout), for a
 * beam whose markers are not listed. */
size_t manifest_default_marker_count(double length_m)
{
    return (size_t)floor(length_m * 1e3 / 10.0 + 1e-9) + 1;
}

/* Replaces the markers of `a` by the default layout; -1 when out of memory. */
int manifest_set_default_markers(core_actuator *a)
{
    size_t n = manifest_default_marker_count(a->length_m);
    double *m = malloc(n * sizeof *m);
    if (!m)
        return -1;
    for (size_t j = 0; j < n; j++)
        m[j] = 10.0 * (double)j;
    free(a->markers_mm);
    a->markers_mm = m;
    a->n_markers = n;
    return 0;
}

static int default_beam_markers(manifest_doc *d, core_actuator *a)
{
    if (manifest_set_default_markers(a))
        return core_error_set(d->err, CORE_EXIT_FAILURE, "%s: out of memory", d->file);
    return 0;
}

/* The yield stress a NiTi wire's static load must stay below: the
 * transformation plateaus lie at 100-600 MPa and the wire breaks near
 * 1000-1900 MPa (Dynalloy's Flexinol data: 170 MPa recommended). */
#define WIRE_STRESS_LIMIT_MPA 1500.0

/* What the models can hold (core.h) and a linear wire's load against its
 * strength; checked here so that the message names the line before track
 * and sync have run. */
static int model_limits(manifest_doc *d, const core_actuator *a, yaml_node_t *map)
{
    if (a->n_holders > CORE_ACTUATOR_MAX_HOLDERS)
        return manifest_fail(d, manifest_find_key(d, map, "holders_mm"),
                             "holders_mm: %zu holders; the models hold at most %d", a->n_holders,
                             CORE_ACTUATOR_MAX_HOLDERS);
    if (a->wiring == CORE_WIRING_PER_SEGMENT && a->n_segments > CORE_ACTUATOR_MAX_WIRE_GROUPS)
        return manifest_fail(d, manifest_find_key(d, map, "segments"),
                             "segments: %zu segments with wiring: per_segment; the models hold "
                             "at most %d wire groups",
                             a->n_segments, CORE_ACTUATOR_MAX_WIRE_GROUPS);
    if (a->type != CORE_ACTUATOR_LINEAR)
        return 0;
    double area_m2 = a->sma.wires * M_PI * a->sma.diameter_m * a->sma.diameter_m / 4;
    double stress_MPa = a->bias_mass_kg * 9.81 / area_m2 * 1e-6;
    if (stress_MPa <= WIRE_STRESS_LIMIT_MPA)
        return 0;
    yaml_node_t *at = manifest_find_key(d, map, "bias_mass_kg");
    return manifest_fail(d, at ? at : map,
                         "bias_mass_kg: %g kg stresses %d wire(s) of %g mm to %.4g MPa; NiTi "
                         "breaks near 1000-1900 MPa (expected at most %.4g kg for %g MPa)",
                         a->bias_mass_kg, a->sma.wires, a->sma.diameter_m * 1e3, stress_MPa,
                         WIRE_STRESS_LIMIT_MPA * 1e6 * area_m2 / 9.81, WIRE_STRESS_LIMIT_MPA);
}

/* Consistency that needs the whole mapping: lengths, markers, defaults that
 * follow other keys. */
static int actuator_finish(manifest_doc *d, actuator_parse *p, yaml_node_t *map)
{
    core_actuator *a = p->a;
    if (!p->has_C_As)
        a->sma.C_As_Pa_per_C = a->sma.C_A_Pa_per_C; /* spec §3.2: default C_As = C_A */
    if (a->type == CORE_ACTUATOR_SERIES) {
        if (!a->n_segments)
            return manifest_fail(d, map,
                                 "missing required key 'segments' (a series actuator lists its "
                                 "segments)");
        double total = 0;
        for (size_t i = 0; i < a->n_segments; i++) {
            if (isnan(a->segments[i].offset_m))
                a->segments[i].offset_m = a->offset_m;
            total += a->segments[i].length_m;
        }
        if (p->has_beam_length && fabs(total - a->length_m) > 1e-9)
            return manifest_fail(d, manifest_find_key(d, map, "segments"),
                                 "segments: lengths add up to %g mm but beam.length_mm is %g",
                                 total * 1e3, a->length_m * 1e3);
        a->length_m = total;
    }
    if (a->type == CORE_ACTUATOR_LINEAR) {
        if (!p->has_markers && a->n_markers == 2)
            a->markers_mm[1] = a->wire_length_m * 1e3;
        return model_limits(d, a, map);
    }
    if (!p->has_markers && default_beam_markers(d, a))
        return -1;
    double len_mm = a->length_m * 1e3;
    if (a->markers_mm[a->n_markers - 1] > len_mm + 1e-9)
        return manifest_fail(d, manifest_find_key(d, map, "markers_mm"),
                             "markers_mm: marker at %g mm lies beyond the beam's %g mm length",
                             a->markers_mm[a->n_markers - 1], len_mm);
    if (a->n_profile && a->profile[a->n_profile - 1].s_m > a->length_m + 1e-12)
        return manifest_fail(d,
                             manifest_find_key(d, manifest_find_key(d, map, "beam"), "profile_mm"),
                             "beam.profile_mm: s reaches %g mm, beyond the beam's %g mm length",
                             a->profile[a->n_profile - 1].s_m * 1e3, len_mm);
    if (a->n_holders && a->holders_mm[a->n_holders - 1] > len_mm + 1e-9)
        return manifest_fail(d, manifest_find_key(d, map, "holders_mm"),
                             "holders_mm: holder at %g mm lies beyond the beam's %g mm length",
                             a->holders_mm[a->n_holders - 1], len_mm);
    if (a->wiring == CORE_WIRING_PER_SEGMENT && a->type != CORE_ACTUATOR_SERIES)
        return manifest_fail(d, manifest_find_key(d, map, "wiring"),
                             "wiring: per_segment needs type series (one wire group per segment)");
    return model_limits(d, a, map);
}

/* Parses an actuator mapping (a whole actuator.yaml, or inline). */
int manifest_actuator_parse_map(manifest_doc *d, yaml_node_t *map, core_actuator *a)
{
    if (map->type != YAML_MAPPING_NODE)
        return manifest_fail(d, map, "actuator: expected a mapping of keys, found %s",
                             manifest_node_kind(map));
    yaml_node_t *type = manifest_find_key(d, map, "type");
    if (!type)
        return manifest_fail(d, map, "missing required key 'type' (linear, unimorph or series)");
    const char *t = manifest_scalar_text(type);
    core_actuator_type kind;
    if (t && !strcmp(t, "linear"))
        kind = CORE_ACTUATOR_LINEAR;
    else if (t && !strcmp(t, "unimorph"))
        kind = CORE_ACTUATOR_UNIMORPH;
    else if (t && !strcmp(t, "series"))
        kind = CORE_ACTUATOR_SERIES;
    else
        return manifest_fail(d, type, "type: expected linear, unimorph or series, found %s%s%s",
                             t ? "'" : manifest_node_kind(type), t ? t : "", t ? "'" : "");
    core_actuator_defaults(a, kind);
    actuator_parse p = {a, 0, 0, 0};
    if (manifest_each_pair(d, map, "actuator", actuator_pair, &p) || actuator_finish(d, &p, map)) {
        core_actuator_free(a);
        return -1;
    }
    return 0;
}

int core_actuator_load(core_actuator *a, const char *path, core_error *err)
{
    memset(a, 0, sizeof *a);
    manifest_doc d;
    if (manifest_doc_open(&d, path, err))
        return -1;
    int rc = manifest_actuator_parse_map(&d, yaml_document_get_root_node(&d.yaml), a);
    yaml_document_delete(&d.yaml);
    if (rc == 0)
        snprintf(a->source_path, sizeof a->source_path, "%s", path);
    return rc;
}
