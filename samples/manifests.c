/* manifests.c — the sample's actuator.yaml and recording.yaml. */
#include "sample_plan.h"

#include <stdio.h>

static void yaml_list(FILE *fp, const char *key, const double *v, size_t n)
{
    fprintf(fp, "%s: [", key);
    for (size_t i = 0; i < n; i++)
        fprintf(fp, "%s%g", i ? ", " : "", v[i]);
    fprintf(fp, "]\n");
}

int samples_write_actuator_yaml(const samples_plan *p, const char *dir, core_error *err)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/actuator.yaml", dir);
    core_atomic_file f;
    if (core_atomic_open(&f, path, "w", err))
        return -1;
    const core_actuator *a = &p->act;
    fprintf(f.fp, "# %s (smalab sample %s)\n", p->def->description, p->def->name);
    if (p->def->linear) {
        fprintf(f.fp, "type: linear\nwire_length_mm: %g\nbias_mass_kg: %g\n",
                a->wire_length_m * 1e3, a->bias_mass_kg);
        fprintf(f.fp, "sma: {diameter_mm: %g, prestrain: %g, wires: 1}\n", a->sma.diameter_m * 1e3,
                a->sma.prestrain);
    } else {
        fprintf(f.fp, "type: unimorph\nsma: {diameter_mm: %g, prestrain: %g, wires: %d}\n",
                a->sma.diameter_m * 1e3, a->sma.prestrain, a->sma.wires);
        fprintf(f.fp,
                "beam: {length_mm: %g, width_mm: %g, thickness_mm: %g, modulus_GPa: %g, "
                "density_kg_m3: %g}\noffset_mm: %g\n",
                a->length_m * 1e3, a->width_m * 1e3, a->thickness_m * 1e3, a->modulus_Pa * 1e-9,
                a->density_kg_m3, a->offset_m * 1e3);
    }
    yaml_list(f.fp, "markers_mm", a->markers_mm, a->n_markers);
    yaml_list(f.fp, "taps_mm", a->taps_mm, a->n_taps);
    return core_atomic_commit(&f, err);
}

int samples_write_recording_yaml(const samples_plan *p, const char *dir, core_error *err)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/recording.yaml", dir);
    core_atomic_file f;
    if (core_atomic_open(&f, path, "w", err))
        return -1;
    fprintf(f.fp, "name: %s-seed%llu\nvideo: %s\npower_log: %s\nchannels:\n", p->def->name,
            (unsigned long long)p->o.seed, p->video_name, p->log_name);
    samples_log_column cur = {1, 1}, total = {1, 0};
    size_t n_seg = p->act.n_taps > 1 ? p->act.n_taps - 1 : 0;
    if (p->o.log == SAMPLES_LOG_14585A_CSV) {
        char name[96];
        samples_log_column_name(p->o.log, &cur, name, sizeof name);
        fprintf(f.fp, "  current: \"%s\"\n", name);
        samples_log_column_name(p->o.log, &total, name, sizeof name);
        fprintf(f.fp, "  voltages:\n    total: \"%s\"\n", name);
        for (size_t k = 0; k < n_seg && k < 3; k++) {
            samples_log_column c = {(int)k + 2, 0};
            samples_log_column_name(p->o.log, &c, name, sizeof name);
            fprintf(f.fp, "    tap%zu: \"%s\"\n", k + 1, name);
        }
    } else {
        fprintf(f.fp, "  current: 1\n  voltages: {total: 1");
        for (size_t k = 0; k < n_seg && k < 3; k++)
            fprintf(f.fp, ", tap%zu: %zu", k + 1, k + 2);
        fprintf(f.fp, "}\n");
    }
    fprintf(f.fp,
            "sync:\n  led: auto\n  log_zero: waveform\ncalibration:\n"
            "  apriltag: {family: tag36h11, id: %d, size_mm: %g}\nambient_C: 21\n"
            "actuator: actuator.yaml\n",
            p->scene.tag_id, p->tag_size_mm);
    return core_atomic_commit(&f, err);
}
