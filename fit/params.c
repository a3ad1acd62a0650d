/* params.c — what `smalab fit -p` can identify, with default bounds and the
 * physical range a bound must stay in. Actuator parameters go through the
 * actuator.yaml key tables (core_actuator_set_number), so a fitted value is
 * range-checked exactly as a file's value is. */
#include "fit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const fit_param_def DEFS[] = {
    {"offset_mm", "offset_mm", "mm", 0.3, 1.5, 0.01, 20,
     "SMA offset h from the beam midline (holder tolerance)"},
    {"convection_scale", "sma.convection_scale", "1", 0.5, 2.0, 0.05, 20,
     "factor on the convection coefficient h_c of (3.17)-(3.24)"},
    {"k_A0_per_C", "sma.k_A0_per_C", "1/°C", 0.03, 1.0, 1e-3, 20,
     "M->A growth rate k_A0 (3.8): the heating kinetics"},
    {"k_M_per_C", "sma.k_M_per_C", "1/°C", 0.1, 2.5, 1e-3, 20,
     "A->M growth rate k_M: the cooling kinetics"},
    {"A_shift_C", NULL, "°C", -10, 10, -40, 40,
     "shift of A_s, A_f and A_pk together (the transformation band)"},
    {"eps_tr", "sma.eps_tr", "1", 0.02, 0.07, 1e-3, 0.12, "transformation strain eps_L"},
    {"E_A_GPa", "sma.E_A_GPa", "GPa", 40, 120, 1, 500, "austenite modulus"},
    {"E_M_GPa", "sma.E_M_GPa", "GPa", 20, 80, 1, 500, "martensite modulus"},
    {"prestrain", "sma.prestrain", "1", 0.01, 0.08, 0, 0.2, "wire prestrain eps_pre"},
    {"ambient_C", NULL, "°C", 5, 40, -30, 80, "room temperature T_E (recording.yaml)"},
    {NULL, NULL, NULL, 0, 0, 0, 0, NULL},
};

const fit_param_def *fit_param_defs(void)
{
    return DEFS;
}

const fit_param_def *fit_param_find(const char *name)
{
    for (const fit_param_def *d = DEFS; d->name; d++)
        if (!strcmp(d->name, name))
            return d;
    return NULL;
}

const char *fit_default_params(core_actuator_type type)
{
    /* What one step, sine or trapezoid determines: the beam's amplitude
     * (offset) and thermal time scale (convection); the wire's stroke
     * (eps_tr), its heating kinetics and its time scale. */
    return type == CORE_ACTUATOR_LINEAR ? "eps_tr,k_A0_per_C,convection_scale"
                                        : "offset_mm,convection_scale";
}

double fit_param_get(const fit_param_def *d, const core_actuator *a, double ambient_C)
{
    if (!strcmp(d->name, "ambient_C"))
        return ambient_C;
    if (!d->key)
        return 0; /* a shift: 0 on the loaded actuator */
    double v = NAN;
    core_error err;
    core_error_clear(&err);
    core_actuator_get_number(a, d->key, &v, &err);
    return v;
}

int fit_param_set(const fit_param_def *d, core_actuator *a, double *ambient_C, double value,
                  core_error *err)
{
    if (!isfinite(value))
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: not a finite value", d->name);
    if (!strcmp(d->name, "ambient_C")) {
        *ambient_C = value;
        return 0;
    }
    if (d->key)
        return core_actuator_set_number(a, d->key, value, err);
    /* A_shift_C: moves the whole austenite band (its temperatures at 0 Pa). */
    a->sma.A_s_C += value;
    a->sma.A_f_C += value;
    a->sma.A_pk_C += value;
    return 0;
}

/* One "NAME" or "NAME=LO:HI" item. */
static int parse_item(char *item, const core_actuator *a, double ambient_C, fit_param *p,
                      core_error *err)
{
    char *eq = strchr(item, '=');
    if (eq)
        *eq = '\0';
    const fit_param_def *d = fit_param_find(item);
    if (!d) {
        char known[512] = "";
        for (const fit_param_def *k = DEFS; k->name; k++)
            snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s",
                     k == DEFS ? "" : ", ", k->name);
        return core_error_set(err, CORE_EXIT_USAGE, "-p: unknown parameter '%s' (expected one "
                              "of: %s)", item, known);
    }
    p->def = d;
    p->lo = d->lo;
    p->hi = d->hi;
    if (eq) {
        char *colon = strchr(eq + 1, ':'), *end;
        if (!colon)
            return core_error_set(err, CORE_EXIT_USAGE, "-p %s: expected =LO:HI, found '%s'",
                                  d->name, eq + 1);
        *colon = '\0';
        p->lo = strtod(eq + 1, &end);
        int bad = end == eq + 1 || *end;
        p->hi = strtod(colon + 1, &end);
        if (bad || end == colon + 1 || *end || !isfinite(p->lo) || !isfinite(p->hi))
            return core_error_set(err, CORE_EXIT_USAGE, "-p %s: expected numbers LO:HI", d->name);
    }
    if (!(p->lo >= d->phys_lo && p->hi <= d->phys_hi))
        return core_error_set(err, CORE_EXIT_USAGE, "-p %s: bounds %g:%g %s leave its physical "
                              "range %g to %g", d->name, p->lo, p->hi, d->unit, d->phys_lo, d->phys_hi);
    if (!(p->lo < p->hi))
        return core_error_set(err, CORE_EXIT_USAGE, "-p %s: expected LO < HI, found %g:%g",
                              d->name, p->lo, p->hi);
    p->start = fit_param_get(d, a, ambient_C);
    if (!(p->start > p->lo && p->start < p->hi))
        return core_error_set(err, CORE_EXIT_USAGE, "-p %s: the start (the nominal %g %s) lies "
                              "outside its bounds %g:%g", d->name, p->start, d->unit, p->lo, p->hi);
    return 0;
}

int fit_params_parse(const char *text, const core_actuator *a, double ambient_C,
                     fit_param *out, size_t *n_out, size_t max, core_error *err)
{
    char buf[1024];
    if (strlen(text) >= sizeof buf)
        return core_error_set(err, CORE_EXIT_USAGE, "-p: longer than %zu characters", sizeof buf - 1);
    snprintf(buf, sizeof buf, "%s", text);
    size_t n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        if (n == max)
            return core_error_set(err, CORE_EXIT_USAGE, "-p: more than %zu parameters", max);
        if (parse_item(tok, a, ambient_C, &out[n], err))
            return -1;
        for (size_t i = 0; i < n; i++)
            if (out[i].def == out[n].def)
                return core_error_set(err, CORE_EXIT_USAGE, "-p: %s given twice", out[n].def->name);
        n++;
    }
    if (n == 0)
        return core_error_set(err, CORE_EXIT_USAGE, "-p: expected at least one parameter");
    *n_out = n;
    return 0;
}
