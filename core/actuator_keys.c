/* actuator_keys.c — the numeric keys of actuator.yaml: their YAML names, units (converted
 * to SI once, here), ranges and plausible ranges, shared by the reader (actuator_manifest.c) and
 * core_actuator_set_number / get_number for sweeps and fits. */
#include "manifest_internal.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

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

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

static const struct {
    const number_key *keys;
    size_t n;
} TABLES[] = {
    [MANIFEST_KEYS_SMA] = {SMA_KEYS, COUNT(SMA_KEYS)},
    [MANIFEST_KEYS_BEAM] = {BEAM_KEYS, COUNT(BEAM_KEYS)},
    [MANIFEST_KEYS_TOP] = {TOP_KEYS, COUNT(TOP_KEYS)},
    [MANIFEST_KEYS_SEGMENT] = {SEGMENT_KEYS, COUNT(SEGMENT_KEYS)},
};

static const number_key *key_table(manifest_key_table table, size_t *n)
{
    *n = TABLES[table].n;
    return TABLES[table].keys;
}

/* The range a real actuator's value lies in (docs/manifest.md, "Plausible
 * ranges"): a value outside it is a typo or a unit slip (0.1 m written as
 * 100 mm twice, 1e-9 for 1e-1), and the models fail on it far downstream
 * with a message about a time step. Bounds in the key's own unit. */
typedef struct plausible_range {
    const char *key; /* as written in actuator.yaml, with its section */
    double lo, hi;
    const char *why;
} plausible_range;

static const plausible_range PLAUSIBLE[] = {
    {"sma.diameter_mm", 0.01, 5, "NiTi actuator wire is 0.025-0.5 mm"},
    {"sma.prestrain", 0, 0.1, "NiTi recovers at most ~8 % strain"},
    {"sma.eps_tr", 0, 0.1, "NiTi recovers at most ~8 % strain"},
    {"sma.E_A_GPa", 1, 300, "NiTi austenite ~75-83 GPa"},
    {"sma.E_M_GPa", 1, 300, "NiTi martensite ~28-45 GPa"},
    {"sma.E_sma_GPa", 1, 300, "NiTi 28-83 GPa"},
    {"sma.C_A_MPa_per_C", 0.1, 100, "NiTi stress rates 4-20 MPa/°C"},
    {"sma.C_M_MPa_per_C", 0.1, 100, "NiTi stress rates 4-20 MPa/°C"},
    {"sma.C_As_MPa_per_C", 0.1, 100, "NiTi stress rates 4-20 MPa/°C"},
    {"sma.A_s_C", -200, 300, "SMA transformation temperatures"},
    {"sma.A_f_C", -200, 300, "SMA transformation temperatures"},
    {"sma.A_pk_C", -200, 300, "SMA transformation temperatures"},
    {"sma.M_pk_C", -200, 300, "SMA transformation temperatures"},
    {"sma.density_kg_m3", 1000, 20000, "NiTi 6450 kg/m3"},
    {"sma.c_p_J_kgK", 100, 10000, "NiTi ~840 J/(kg K)"},
    {"sma.latent_J_kg", 0, 1e6, "NiTi ~20-25 kJ/kg"},
    {"sma.rho_eA0_uOhm_cm", 1, 1000, "NiTi 70-100 µΩ·cm"},
    {"sma.rho_eM0_uOhm_cm", 1, 1000, "NiTi 70-100 µΩ·cm"},
    {"beam.length_mm", 1, 5000, "a bench-top actuator"},
    {"beam.width_mm", 0.01, 1000, "a bench-top actuator"},
    {"beam.thickness_mm", 0.001, 100, "a bench-top actuator"},
    {"beam.modulus_GPa", 1e-4, 1000, "silicone 1e-3, steel 200 GPa"},
    {"beam.shear_modulus_GPa", 1e-4, 1000, "silicone 3e-4, steel 80 GPa"},
    {"beam.density_kg_m3", 10, 25000, "foams to tungsten"},
    {"offset_mm", 0, 100, "the wire's distance from the beam's mid-plane"},
    {"segments.offset_mm", 0, 100, "the wire's distance from the beam's mid-plane"},
    {"segments.length_mm", 0.1, 5000, "a bench-top actuator"},
    {"holder_height_mm", 0, 100, "the wire's distance from the beam's surface"},
    {"payload_kg", 0, 10, "a tip load a bench-top bender lifts"},
    {"wire_length_mm", 1, 10000, "a bench-top wire"},
    {"bias_mass_kg", 0, 100, "a bench-top bias mass"},
};

/* Refuses `x` (in the key's unit) outside its plausible range, at the line
 * of node `v`. */
static int check_plausible(manifest_doc *d, yaml_node_t *v, const char *key, double x)
{
    for (size_t i = 0; i < sizeof PLAUSIBLE / sizeof PLAUSIBLE[0]; i++) {
        const plausible_range *p = &PLAUSIBLE[i];
        if (strcmp(p->key, key))
            continue;
        if (x >= p->lo && x <= p->hi)
            return 0;
        return manifest_fail(d, v,
                             "%s: %g is not plausible: expected %g to %g (%s; "
                             "docs/manifest.md)",
                             key, x, p->lo, p->hi, p->why);
    }
    return 0;
}

static const number_key *find_number_key(const number_key *keys, size_t n_keys, const char *key)
{
    for (size_t i = 0; i < n_keys; i++)
        if (!strcmp(key, keys[i].key))
            return &keys[i];
    return NULL;
}

int manifest_set_number_key(manifest_doc *d, manifest_key_table table, void *base, const char *key,
                            yaml_node_t *v, const char *prefix)
{
    size_t n_keys;
    const number_key *keys = key_table(table, &n_keys);
    const number_key *k = find_number_key(keys, n_keys, key);
    if (!k)
        return 0;
    char full[128];
    snprintf(full, sizeof full, "%s%s", prefix, key);
    double x;
    if (manifest_get_number(d, v, full, k->r, &x) || check_plausible(d, v, full, x))
        return -1;
    *(double *)((char *)base + k->offset) = x * k->to_si;
    return 1;
}

void manifest_list_keys(char *buf, size_t cap, manifest_key_table table, const char *extra)
{
    size_t n;
    const number_key *keys = key_table(table, &n);
    size_t used = (size_t)snprintf(buf, cap, "%s", extra);
    for (size_t i = 0; i < n && used < cap; i++)
        used += (size_t)snprintf(buf + used, cap - used, "%s%s", used ? ", " : "", keys[i].key);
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
    int is_default = a->n_markers == manifest_default_marker_count(old);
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
    int rc = manifest_set_default_markers(a);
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
