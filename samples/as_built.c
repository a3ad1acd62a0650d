/* as_built.c — `smalab sample --as-built KEY=VALUE,...`: the actuator the
 * motion and voltages come from differs from the nominal one written to
 * actuator.yaml, as a prototype differs from its drawing. truth.json names
 * both values of every key, so a fit's answer can be checked. */
#include "samples_internal.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NOMINAL_BEND_DEG 2.5 /* the samples' fabrication bend (tip angle at rest) */
#define NOMINAL_AMBIENT_C 21.0 /* what recording.yaml states */

void samples_as_built_default(samples_as_built *ab)
{
    memset(ab, 0, sizeof *ab);
    ab->fabrication_bend_deg = NOMINAL_BEND_DEG;
    ab->ambient_C = NOMINAL_AMBIENT_C;
}

/* The sample-level keys (not in actuator.yaml): their field, or NULL. */
static double *sample_key(samples_as_built *ab, const char *key, double *nominal)
{
    if (!strcmp(key, "fabrication_bend_deg")) {
        *nominal = NOMINAL_BEND_DEG;
        return &ab->fabrication_bend_deg;
    }
    if (!strcmp(key, "ambient_C")) {
        *nominal = NOMINAL_AMBIENT_C;
        return &ab->ambient_C;
    }
    return NULL;
}

/* VALUE is a number in the key's file unit, or xF / *F: F times the nominal. */
static int parse_value(const char *key, const char *text, double nominal, double *out,
                       core_error *err)
{
    int factor = text[0] == 'x' || text[0] == '*';
    char *end;
    double v = strtod(text + factor, &end);
    if (end == text + factor || *end || !isfinite(v))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "--as-built %s: expected a number or xFACTOR (x1.03), found '%s'",
                              key, text);
    *out = factor ? v * nominal : v;
    return 0;
}

static int apply_one(const char *item, core_actuator *built, samples_as_built *ab,
                     core_error *err)
{
    const char *eq = strchr(item, '=');
    char key[64];
    if (!eq || eq == item || (size_t)(eq - item) >= sizeof key)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "--as-built: expected KEY=VALUE (offset_mm=x1.03), found '%s'", item);
    snprintf(key, sizeof key, "%.*s", (int)(eq - item), item);
    if (ab->n == SAMPLES_AS_BUILT_MAX)
        return core_error_set(err, CORE_EXIT_USAGE, "--as-built: more than %d keys",
                              SAMPLES_AS_BUILT_MAX);
    for (size_t i = 0; i < ab->n; i++)
        if (!strcmp(ab->items[i].key, key))
            return core_error_set(err, CORE_EXIT_USAGE, "--as-built: %s given twice", key);
    double nominal = 0, value = 0;
    double *field = sample_key(ab, key, &nominal);
    core_error why;
    core_error_clear(&why);
    if (!field && core_actuator_get_number(built, key, &nominal, &why))
        return core_error_set(err, CORE_EXIT_USAGE, "--as-built: %s", why.message);
    if (parse_value(key, eq + 1, nominal, &value, err))
        return -1;
    if (field)
        *field = value;
    else if (core_actuator_set_number(built, key, value, &why))
        return core_error_set(err, CORE_EXIT_USAGE, "--as-built: %s", why.message);
    snprintf(ab->items[ab->n].key, sizeof ab->items[ab->n].key, "%s", key);
    ab->items[ab->n].nominal = nominal;
    ab->items[ab->n].value = value;
    ab->n++;
    return 0;
}

int samples_as_built_apply(const char *spec, core_actuator *built, samples_as_built *ab,
                           core_error *err)
{
    samples_as_built_default(ab);
    if (!spec || !spec[0])
        return 0;
    char buf[sizeof ((samples_options *)0)->as_built];
    snprintf(buf, sizeof buf, "%s", spec);
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save))
        if (apply_one(tok, built, ab, err))
            return -1;
    return 0;
}

cJSON *samples_as_built_json(const samples_as_built *ab)
{
    cJSON *o = cJSON_CreateObject();
    for (size_t i = 0; i < ab->n; i++) {
        cJSON *k = cJSON_AddObjectToObject(o, ab->items[i].key);
        cJSON_AddNumberToObject(k, "nominal", ab->items[i].nominal);
        cJSON_AddNumberToObject(k, "as_built", ab->items[i].value);
    }
    return o;
}
