/* core_actuator_set_number: setting a key on a loaded actuator gives the
 * actuator that loading the YAML with that key gives (the loader is the
 * reference), in the file's units; the SI values are the conversion factors
 * of docs/manifest.md (GPa -> 1e9 Pa, MPa/C -> 1e6 Pa/C, uOhm cm -> 1e-8
 * Ohm m, mm -> 1e-3 m); an unknown key is status 2. */
#include "check.h"
#include "core.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[] = "/tmp/smalab-setnum-XXXXXX";

static int load_text(const char *text, core_actuator *a)
{
    char path[512];
    snprintf(path, sizeof path, "%s/a.yaml", dir);
    FILE *fp = fopen(path, "w");
    if (!fp) {
        perror(path);
        exit(1);
    }
    fputs(text, fp);
    fclose(fp);
    core_error err;
    core_error_clear(&err);
    if (core_actuator_load(a, path, &err)) {
        printf("load failed: %s\n", err.message);
        return -1;
    }
    return 0;
}

static int same_list(const double *x, const double *y, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (x[i] != y[i])
            return 0;
    return 1;
}

/* Every field the loader fills, compared exactly. */
static int same_actuator(const core_actuator *a, const core_actuator *b)
{
    const core_sma_params *s = &a->sma, *t = &b->sma;
    int same = a->type == b->type && s->wires == t->wires && s->diameter_m == t->diameter_m &&
               s->prestrain == t->prestrain && s->E_A_Pa == t->E_A_Pa && s->E_M_Pa == t->E_M_Pa &&
               s->E_sma_ch2_Pa == t->E_sma_ch2_Pa && s->eps_tr == t->eps_tr &&
               s->C_A_Pa_per_C == t->C_A_Pa_per_C && s->C_M_Pa_per_C == t->C_M_Pa_per_C &&
               s->C_As_Pa_per_C == t->C_As_Pa_per_C && s->A_s_C == t->A_s_C &&
               s->A_f_C == t->A_f_C && s->A_pk_C == t->A_pk_C && s->M_pk_C == t->M_pk_C &&
               s->nu_A == t->nu_A && s->nu_M == t->nu_M && s->k_A0_per_C == t->k_A0_per_C &&
               s->k_M_per_C == t->k_M_per_C && s->rho_kg_m3 == t->rho_kg_m3 &&
               s->c_p_J_kgK == t->c_p_J_kgK && s->latent_J_kg == t->latent_J_kg &&
               s->nu_P == t->nu_P && s->rho_eA0_Ohm_m == t->rho_eA0_Ohm_m &&
               s->rho_eM0_Ohm_m == t->rho_eM0_Ohm_m &&
               s->alpha_eA_Ohm_m_per_C == t->alpha_eA_Ohm_m_per_C &&
               s->alpha_eM_Ohm_m_per_C == t->alpha_eM_Ohm_m_per_C &&
               s->convection_scale == t->convection_scale;
    same = same && a->length_m == b->length_m && a->width_m == b->width_m &&
           a->thickness_m == b->thickness_m && a->modulus_Pa == b->modulus_Pa &&
           a->shear_modulus_Pa == b->shear_modulus_Pa && a->density_kg_m3 == b->density_kg_m3 &&
           a->damping_bend_Nm2s == b->damping_bend_Nm2s && a->offset_m == b->offset_m &&
           a->payload_kg == b->payload_kg && a->gravity == b->gravity &&
           a->wire_length_m == b->wire_length_m && a->bias_mass_kg == b->bias_mass_kg &&
           a->damping_Ns_m == b->damping_Ns_m && a->n_profile == b->n_profile &&
           a->n_segments == b->n_segments && a->n_markers == b->n_markers &&
           a->n_taps == b->n_taps;
    same = same && same_list(a->markers_mm, b->markers_mm, a->n_markers) &&
           same_list(a->taps_mm, b->taps_mm, a->n_taps);
    for (size_t i = 0; same && i < a->n_segments; i++)
        same = a->segments[i].length_m == b->segments[i].length_m &&
               a->segments[i].offset_m == b->segments[i].offset_m &&
               a->segments[i].side == b->segments[i].side;
    for (size_t i = 0; same && i < a->n_profile; i++)
        same = a->profile[i].s_m == b->profile[i].s_m &&
               a->profile[i].width_m == b->profile[i].width_m &&
               a->profile[i].thickness_m == b->profile[i].thickness_m;
    return same;
}

/* `base` with `key` set to `value` equals `base` + `line` loaded. */
static void check_same(const char *base, const char *key, double value, const char *line)
{
    core_actuator set, want;
    char text[2048], name[160];
    snprintf(text, sizeof text, "%s%s", base, line);
    if (load_text(base, &set) || load_text(text, &want)) {
        check_true("loads", 0);
        return;
    }
    core_error err;
    core_error_clear(&err);
    int rc = core_actuator_set_number(&set, key, value, &err);
    snprintf(name, sizeof name, "set %s = %g is the actuator loaded with '%s'", key, value, line);
    for (char *c = name; *c; c++)
        *c = *c == '\n' ? ' ' : *c;
    check_true(name, rc == 0 && same_actuator(&set, &want));
    core_actuator_free(&set);
    core_actuator_free(&want);
}

/* Setting `key` fails with status 2, a message naming the key and the docs,
 * and leaves the actuator as loaded. */
static void check_rejected(const char *base, const char *key, double value, const char *word)
{
    core_actuator a, ref;
    if (load_text(base, &a) || load_text(base, &ref)) {
        check_true("loads", 0);
        return;
    }
    core_error err;
    core_error_clear(&err);
    int rc = core_actuator_set_number(&a, key, value, &err);
    char name[1400];
    snprintf(name, sizeof name, "%s = %g: status 2 naming the key and '%s' (%s)", key, value,
             word, err.message);
    check_true(name, rc != 0 && err.status == CORE_EXIT_USAGE && strstr(err.message, key) &&
                         strstr(err.message, word));
    snprintf(name, sizeof name, "%s = %g: actuator unchanged", key, value);
    check_true(name, same_actuator(&a, &ref));
    core_actuator_free(&a);
    core_actuator_free(&ref);
}

static double set_si(const char *key, double value)
{
    core_actuator a;
    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    core_error err;
    core_error_clear(&err);
    if (core_actuator_set_number(&a, key, value, &err))
        printf("%s\n", err.message);
    double *fields[] = {&a.modulus_Pa, &a.sma.C_As_Pa_per_C, &a.sma.rho_eA0_Ohm_m, &a.offset_m};
    static const char *const keys[] = {"beam.modulus_GPa", "sma.C_As_MPa_per_C",
                                       "sma.rho_eA0_uOhm_cm", "offset_mm"};
    double v = NAN;
    for (size_t i = 0; i < 4; i++)
        if (!strcmp(key, keys[i]))
            v = *fields[i];
    core_actuator_free(&a);
    return v;
}

int main(void)
{
    if (!mkdtemp(dir)) {
        perror("mkdtemp");
        return 1;
    }
    static const char *const uni = "type: unimorph\n";
    static const char *const uni_sma = "type: unimorph\nsma:\n  latent_J_kg: 20800\n";
    check_same(uni, "offset_mm", 1.25, "offset_mm: 1.25\n");
    check_same(uni, "payload_kg", 0.004, "payload_kg: 0.004\n");
    check_same(uni, "beam.thickness_mm", 0.08, "beam:\n  thickness_mm: 0.08\n");
    check_same(uni, "beam.modulus_GPa", 193, "beam:\n  modulus_GPa: 193\n");
    check_same(uni, "beam.length_mm", 120, "beam:\n  length_mm: 120\n"); /* markers follow */
    check_same(uni_sma, "sma.prestrain", 0.03, "  prestrain: 0.03\n");
    check_same(uni_sma, "sma.C_As_MPa_per_C", 7.5, "  C_As_MPa_per_C: 7.5\n");
    check_same(uni_sma, "sma.C_A_MPa_per_C", 5.9, "  C_A_MPa_per_C: 5.9\n"); /* C_As follows */
    check_same(uni_sma, "sma.rho_eA0_uOhm_cm", 80, "  rho_eA0_uOhm_cm: 80\n");
    check_same(uni_sma, "sma.wires", 4, "  wires: 4\n");
    check_same(uni_sma, "sma.convection_scale", 0.95, "  convection_scale: 0.95\n");
    check_same("type: linear\n", "wire_length_mm", 300, "wire_length_mm: 300\n");
    static const char *const series = "type: series\nsegments:\n"
                                      "  - {length_mm: 50, side: 1}\n"
                                      "  - {length_mm: 50, side: -1}\n";
    check_same(series, "offset_mm", 0.9, "offset_mm: 0.9\n"); /* both segments follow */

    /* Units: the SI value is the file's number times the documented factor. */
    check_near("beam.modulus_GPa 193 -> Pa", set_si("beam.modulus_GPa", 193), 193e9, 1e-3);
    check_near("sma.C_As_MPa_per_C 7.5 -> Pa/C", set_si("sma.C_As_MPa_per_C", 7.5), 7.5e6, 1e-9);
    check_near("sma.rho_eA0_uOhm_cm 80 -> Ohm m", set_si("sma.rho_eA0_uOhm_cm", 80), 80e-8, 1e-20);
    check_near("offset_mm 1.25 -> m", set_si("offset_mm", 1.25), 1.25e-3, 1e-18);

    /* A series segment's offset alone. */
    core_actuator s;
    core_error err;
    core_error_clear(&err);
    if (load_text(series, &s) == 0) {
        check_true("segments.1.offset_mm sets it",
                   core_actuator_set_number(&s, "segments.1.offset_mm", 1.5, &err) == 0);
        check_near("segment 1 offset (m)", s.segments[1].offset_m, 1.5e-3, 1e-18);
        check_near("segment 0 offset kept (m)", s.segments[0].offset_m, 0.675e-3, 1e-18);
        core_actuator_free(&s);
    }

    /* The getter reads back what the setter wrote, in the file's units. */
    core_actuator g;
    core_actuator_defaults(&g, CORE_ACTUATOR_UNIMORPH);
    double v = NAN;
    check_true("get offset_mm", core_actuator_get_number(&g, "offset_mm", &v, &err) == 0);
    check_near("offset_mm default (mm)", v, 0.675, 1e-12);
    check_true("get sma.convection_scale", core_actuator_get_number(&g, "sma.convection_scale", &v, &err) == 0);
    check_near("convection_scale default", v, 1, 0);
    core_actuator_set_number(&g, "beam.modulus_GPa", 193, &err);
    core_actuator_get_number(&g, "beam.modulus_GPa", &v, &err);
    check_near("beam.modulus_GPa read back", v, 193, 1e-9);
    check_true("get of an unknown key fails",
               core_actuator_get_number(&g, "beam.thikness_mm", &v, &err) && err.status == CORE_EXIT_USAGE);
    core_actuator_free(&g);

    check_rejected(uni, "beam.thikness_mm", 0.1, "docs/manifest.md");
    check_rejected(uni, "gravity", 1, "docs/manifest.md");  /* a boolean, not a number */
    check_rejected(uni, "markers_mm", 1, "docs/manifest.md"); /* a list */
    check_rejected(uni, "sma.prestrain", 1.2, "[0, 1)");
    check_rejected(uni, "beam.thickness_mm", -0.1, "positive");
    check_rejected(uni, "sma.wires", 2.5, "whole number");
    check_rejected(series, "segments.2.offset_mm", 1, "2 segment");
    check_rejected(series, "segments.0.length_mm", 1, "docs/manifest.md");
    check_rejected(series, "beam.length_mm", 120, "sum");
    check_rejected(uni, "offset_mm", NAN, "finite");
    return check_exit_status();
}
