/* actuator_manifest.c — actuator.yaml (interfaces.md §1): the actuator keys, their units and
 * ranges, and core_actuator_set_number for sweeps and fits. Units are converted to SI here (mm → m,
 * GPa/MPa → Pa, μΩ·cm → Ω·m), once. */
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

/* A number field of a struct: YAML key, offset of the double, scale to SI. */
typedef struct number_key {
    const char *key;
    size_t offset;
    double to_si;
    manifest_range r;
} number_key;

#define SMA(field) offsetof(core_sma_params, field)
static const number_key SMA_KEYS[] = {
    {"diameter_mm", SMA(diameter_m), 1e-3, POSITIVE},
    {"prestrain", SMA(prestrain), 1, FRACTION},
    {"E_A_GPa", SMA(E_A_Pa), 1e9, POSITIVE},
    {"E_M_GPa", SMA(E_M_Pa), 1e9, POSITIVE},
    {"E_sma_GPa", SMA(E_sma_ch2_Pa), 1e9, POSITIVE},
    {"eps_tr", SMA(eps_tr), 1, FRACTION},
    {"C_A_MPa_per_C", SMA(C_A_Pa_per_C), 1e6, POSITIVE},
    {"C_M_MPa_per_C", SMA(C_M_Pa_per_C), 1e6, POSITIVE},
    {"C_As_MPa_per_C", SMA(C_As_Pa_per_C), 1e6, POSITIVE},
    {"A_s_C", SMA(A_s_C), 1, ANY},
    {"A_f_C", SMA(A_f_C), 1, ANY},
    {"A_pk_C", SMA(A_pk_C), 1, ANY},
    {"M_pk_C", SMA(M_pk_C), 1, ANY},
    {"nu_A", SMA(nu_A), 1, POSITIVE},
    {"nu_M", SMA(nu_M), 1, POSITIVE},
    {"k_A0_per_C", SMA(k_A0_per_C), 1, POSITIVE},
    {"k_M_per_C", SMA(k_M_per_C), 1, POSITIVE},
    {"density_kg_m3", SMA(rho_kg_m3), 1, POSITIVE},
    {"c_p_J_kgK", SMA(c_p_J_kgK), 1, POSITIVE},
    {"latent_J_kg", SMA(latent_J_kg), 1, NONNEG},
    {"poisson", SMA(nu_P), 1, FRACTION},
    {"rho_eA0_uOhm_cm", SMA(rho_eA0_Ohm_m), 1e-8, POSITIVE},
    {"rho_eM0_uOhm_cm", SMA(rho_eM0_Ohm_m), 1e-8, POSITIVE},
    {"alpha_eA_uOhm_cm_per_C", SMA(alpha_eA_Ohm_m_per_C), 1e-8, ANY},
    {"alpha_eM_uOhm_cm_per_C", SMA(alpha_eM_Ohm_m_per_C), 1e-8, ANY},
    {"convection_scale", SMA(convection_scale), 1, POSITIVE},
};
#undef SMA

#define ACT(field) offsetof(core_actuator, field)
static const number_key BEAM_KEYS[] = {
    {"length_mm", ACT(length_m), 1e-3, POSITIVE},
    {"width_mm", ACT(width_m), 1e-3, POSITIVE},
    {"thickness_mm", ACT(thickness_m), 1e-3, POSITIVE},
    {"modulus_GPa", ACT(modulus_Pa), 1e9, POSITIVE},
    {"shear_modulus_GPa", ACT(shear_modulus_Pa), 1e9, POSITIVE},
    {"density_kg_m3", ACT(density_kg_m3), 1, POSITIVE},
    {"damping_bend", ACT(damping_bend_Nm2s), 1, NONNEG},
};
static const number_key TOP_KEYS[] = {
    {"offset_mm", ACT(offset_m), 1e-3, POSITIVE},
    {"payload_kg", ACT(payload_kg), 1, NONNEG},
    {"wire_length_mm", ACT(wire_length_m), 1e-3, POSITIVE},
    {"bias_mass_kg", ACT(bias_mass_kg), 1, NONNEG},
    {"damping_Ns_m", ACT(damping_Ns_m), 1, NONNEG},
    {"holder_height_mm", ACT(holder_height_m), 1e-3, NONNEG},
};
#undef ACT

#define SEG(field) offsetof(core_segment, field)
static const number_key SEGMENT_KEYS[] = {
    {"length_mm", SEG(length_m), 1e-3, POSITIVE},
    {"offset_mm", SEG(offset_m), 1e-3, POSITIVE},
};
#undef SEG

static const number_key *find_number_key(const number_key *keys, size_t n_keys, const char *key)
{
    for (size_t i = 0; i < n_keys; i++)
        if (!strcmp(key, keys[i].key))
            return &keys[i];
    return NULL;
}

/* Sets the double at `base + key->offset` when `key` is one of `keys`.
 * Returns 1 when handled, 0 when the key is not in the table, -1 on error. */
static int set_number_key(manifest_doc *d, const number_key *keys, size_t n_keys, void *base,
                          const char *key, yaml_node_t *v, const char *prefix)
{
    const number_key *k = find_number_key(keys, n_keys, key);
    if (!k)
        return 0;
    char full[128];
    snprintf(full, sizeof full, "%s%s", prefix, key);
    double x;
    if (manifest_get_number(d, v, full, k->r, &x))
        return -1;
    *(double *)((char *)base + k->offset) = x * k->to_si;
    return 1;
}

static void list_keys(char *buf, size_t cap, const number_key *keys, size_t n, const char *extra)
{
    size_t used = (size_t)snprintf(buf, cap, "%s", extra);
    for (size_t i = 0; i < n && used < cap; i++)
        used += (size_t)snprintf(buf + used, cap - used, "%s%s", used ? ", " : "", keys[i].key);
}

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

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
    int r = set_number_key(d, SMA_KEYS, COUNT(SMA_KEYS), &p->a->sma, key, v, "sma.");
    if (r < 0)
        return -1;
    if (r == 0) {
        char known[1024];
        list_keys(known, sizeof known, SMA_KEYS, COUNT(SMA_KEYS), "wires");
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
    int r = set_number_key(d, BEAM_KEYS, COUNT(BEAM_KEYS), p->a, key, v, "beam.");
    if (r == 0) {
        char known[512];
        list_keys(known, sizeof known, BEAM_KEYS, COUNT(BEAM_KEYS), "profile_mm");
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
    int r = set_number_key(d, SEGMENT_KEYS, COUNT(SEGMENT_KEYS), p->s, key, v, "segments.");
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
    int r = set_number_key(d, TOP_KEYS, COUNT(TOP_KEYS), a, key, v, "");
    if (r == 0) {
        char known[512];
        list_keys(known, sizeof known, TOP_KEYS, COUNT(TOP_KEYS),
                  "type, sma, beam, segments, wiring, gravity, markers_mm, taps_mm, holders_mm");
        return manifest_fail(d, k, "unknown key '%s' (expected one of: %s)", key, known);
    }
    a->has_holder_height |= r > 0 && !strcmp(key, "holder_height_mm");
    return r < 0 ? -1 : 0;
}

/* Markers every 10 mm from the clamp to the tip (the seed's layout), for a
 * beam whose markers are not listed. */
static size_t default_marker_count(double length_m)
{
    return (size_t)floor(length_m * 1e3 / 10.0 + 1e-9) + 1;
}

/* Replaces the markers of `a` by the default layout; -1 when out of memory. */
static int set_default_markers(core_actuator *a)
{
    size_t n = default_marker_count(a->length_m);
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
    if (set_default_markers(a))
        return core_error_set(d->err, CORE_EXIT_FAILURE, "%s: out of memory", d->file);
    return 0;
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
        return 0;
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
    return 0;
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

/* ------------------------------------------------------------------------ */
/* One number of a loaded actuator (design sweeps)                          */
/* ------------------------------------------------------------------------ */

static int unknown_number_key(const char *key, core_error *err)
{
    return core_error_set(err, CORE_EXIT_USAGE,
                          "unknown numeric actuator key '%s' (the numeric keys of actuator.yaml, "
                          "written as offset_mm, beam.thickness_mm, sma.prestrain, "
                          "segments.0.offset_mm, are listed in docs/manifest.md)",
                          key);
}

static int out_of_range(const number_key *k, const char *key, double value, core_error *err)
{
    if (manifest_in_range(k->r, value))
        return 0;
    return core_error_set(err, CORE_EXIT_USAGE, "%s: expected %s, found %g", key,
                          manifest_range_text(k->r), value);
}

/* "segments.N.offset_mm": a segment's length_mm is not set alone (it is part
 * of the beam's length) and side is not a number to sweep. */
static int set_segment_number(core_actuator *a, const char *key, double value, core_error *err)
{
    const char *text = key + strlen("segments.");
    char *end = NULL;
    unsigned long i = strtoul(text, &end, 10);
    const number_key *k = end != text && *text != '-' && *end == '.'
                              ? find_number_key(SEGMENT_KEYS, COUNT(SEGMENT_KEYS), end + 1)
                              : NULL;
    if (!k || strcmp(k->key, "offset_mm"))
        return unknown_number_key(key, err);
    if (i >= a->n_segments)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: the actuator has %zu segment(s)", key,
                              a->n_segments);
    if (out_of_range(k, key, value, err))
        return -1;
    *(double *)((char *)&a->segments[i] + k->offset) = value * k->to_si;
    return 0;
}

/* The loader derives some values from others when they are not given (spec
 * §3.2 C_As = C_A, segment offsets = offset_mm, default markers); a value that
 * still equals what it was derived from is taken as derived and follows. */
static int follow_derived(core_actuator *a, const double *field, double old, double si,
                          const char *key, core_error *err)
{
    for (size_t i = 0; field == &a->offset_m && i < a->n_segments; i++)
        if (a->segments[i].offset_m == old)
            a->segments[i].offset_m = si;
    if (field == &a->sma.C_A_Pa_per_C && a->sma.C_As_Pa_per_C == old)
        a->sma.C_As_Pa_per_C = si;
    if (field == &a->wire_length_m && a->type == CORE_ACTUATOR_LINEAR && a->n_markers == 2 &&
        a->markers_mm[1] == old * 1e3)
        a->markers_mm[1] = si * 1e3;
    if (field != &a->length_m || a->type == CORE_ACTUATOR_LINEAR)
        return 0;
    if (a->type == CORE_ACTUATOR_SERIES)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: a series actuator's length is the sum "
                              "of its segments' length_mm",
                              key);
    int is_default = a->n_markers == default_marker_count(old);
    for (size_t j = 0; is_default && j < a->n_markers; j++)
        is_default = a->markers_mm[j] == 10.0 * (double)j;
    if (!is_default && a->n_markers && a->markers_mm[a->n_markers - 1] > si * 1e3 + 1e-9)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: marker at %g mm lies beyond a %g mm beam",
                              key, a->markers_mm[a->n_markers - 1], si * 1e3);
    if (a->n_profile && a->profile[a->n_profile - 1].s_m > si + 1e-12)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: beam.profile_mm reaches %g mm, beyond a "
                              "%g mm beam",
                              key, a->profile[a->n_profile - 1].s_m * 1e3, si * 1e3);
    if (a->n_holders && a->holders_mm[a->n_holders - 1] > si * 1e3 + 1e-9)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "%s: holders_mm reaches %g mm, beyond a %g mm "
                              "beam",
                              key, a->holders_mm[a->n_holders - 1], si * 1e3);
    if (!is_default)
        return 0;
    double kept = a->length_m;
    a->length_m = si;
    int rc = set_default_markers(a);
    a->length_m = kept;
    return rc ? core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", key) : 0;
}

int core_actuator_set_number(core_actuator *a, const char *key, double value, core_error *err)
{
    if (!isfinite(value))
        return core_error_set(err, CORE_EXIT_USAGE, "%s: expected a finite number, found %g", key,
                              value);
    if (!strcmp(key, "sma.wires")) {
        if (!(value >= 1 && value <= 1000 && value == floor(value)))
            return core_error_set(err, CORE_EXIT_USAGE,
                                  "sma.wires: expected a whole number from "
                                  "1 to 1000, found %g",
                                  value);
        a->sma.wires = (int)value;
        return 0;
    }
    if (!strncmp(key, "segments.", strlen("segments.")))
        return set_segment_number(a, key, value, err);
    void *base = a;
    const number_key *k;
    if (!strncmp(key, "sma.", 4)) {
        base = &a->sma;
        k = find_number_key(SMA_KEYS, COUNT(SMA_KEYS), key + 4);
    } else if (!strncmp(key, "beam.", 5)) {
        k = find_number_key(BEAM_KEYS, COUNT(BEAM_KEYS), key + 5);
    } else {
        k = find_number_key(TOP_KEYS, COUNT(TOP_KEYS), key);
    }
    if (!k)
        return unknown_number_key(key, err);
    if (out_of_range(k, key, value, err))
        return -1;
    double *field = (double *)((char *)base + k->offset), si = value * k->to_si;
    if (follow_derived(a, field, *field, si, key, err))
        return -1;
    *field = si;
    a->has_holder_height |= field == &a->holder_height_m;
    return 0;
}

int core_actuator_get_number(const core_actuator *a, const char *key, double *value,
                             core_error *err)
{
    if (!strcmp(key, "sma.wires")) {
        *value = a->sma.wires;
        return 0;
    }
    const void *base = a;
    const number_key *k = NULL;
    if (!strncmp(key, "sma.", 4)) {
        base = &a->sma;
        k = find_number_key(SMA_KEYS, COUNT(SMA_KEYS), key + 4);
    } else if (!strncmp(key, "beam.", 5)) {
        k = find_number_key(BEAM_KEYS, COUNT(BEAM_KEYS), key + 5);
    } else if (strncmp(key, "segments.", strlen("segments."))) {
        k = find_number_key(TOP_KEYS, COUNT(TOP_KEYS), key);
    }
    if (!k)
        return unknown_number_key(key, err);
    *value = *(const double *)((const char *)base + k->offset) / k->to_si;
    return 0;
}
