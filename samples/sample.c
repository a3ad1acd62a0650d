/* sample.c — samples_generate: the recording folder of one synthetic
 * experiment (samples.h). The timeline, in seconds:
 *   video time  t_v: frame k is exposed over one shutter time centred on the
 *               sidecar's frame clock, capture_clock_time(k) (k/fps per segment);
 *   wave time   t_w = t_v - t_on: the waveform (and the LED) start at t_w = 0;
 *   log time    t_l = t_v + offset_s: the logger started `lead` s before the
 *               waveform, so offset_s = lead - t_on. */
#include "sample_plan.h"

#include <stdio.h>
#include <string.h>

static const samples_def SAMPLES[] = {
    {"unimorph-step", 0, 0, "100 mm steel unimorph, 198 mA step (the default)", 0, 0, 0, 0},
    {"unimorph-sine", 0, 1, "100 mm steel unimorph, one 38-198 mA sine cycle", 0, 0, 0, 0},
    {"unimorph-trapezoid", 0, 2, "100 mm steel unimorph, 38-198 mA trapezoid", 0, 0, 0, 0},
    {"linear-step", 1, 0, "272 mm vertical wire lifting 57 g, 198 mA step", 0, 0, 0, 0},
    {"linear-sine", 1, 1, "272 mm vertical wire lifting 57 g, one sine cycle", 0, 0, 0, 0},
    {"linear-trapezoid", 1, 2, "272 mm vertical wire lifting 57 g, trapezoid", 0, 0, 0, 0},
    /* The curl of issue #14's rig: a 135 mm beam of the same section at
     * 240 mA (the model: 198 mA curls it to ~100 deg, 230 mA ~150 deg,
     * 250 mA ~190 deg), filmed at 0.3 mm/px so that it stays in view. */
    {"unimorph-curl", 0, 0, "135 mm steel unimorph, 240 mA step: curls to about 180 deg", 135,
     0.240, 0.3, 175},
};
#define N_SAMPLES (sizeof SAMPLES / sizeof SAMPLES[0])

const char *const *samples_names(void)
{
    static const char *names[N_SAMPLES + 1];
    for (size_t i = 0; i < N_SAMPLES; i++)
        names[i] = SAMPLES[i].name;
    names[N_SAMPLES] = NULL;
    return names;
}

const samples_def *samples_find_def(const char *name)
{
    for (size_t i = 0; i < N_SAMPLES; i++)
        if (!strcmp(SAMPLES[i].name, name))
            return &SAMPLES[i];
    return NULL;
}

const char *samples_describe(const char *name)
{
    const samples_def *d = samples_find_def(name);
    return d ? d->description : NULL;
}

void samples_options_default(samples_options *o, const char *name)
{
    memset(o, 0, sizeof *o);
    snprintf(o->name, sizeof o->name, "%s", name ? name : "unimorph-step");
    o->seed = 1;
    o->log = SAMPLES_LOG_DLOG;
    o->fps = 100;
    o->duration_s = 12;
    o->width = 640;
    o->height = 512;
    o->shutter_s = 1.0 / 500;
    o->crf = CAPTURE_DEFAULT_CRF;
    snprintf(o->preset, sizeof o->preset, "%s", CAPTURE_DEFAULT_PRESET);
}


int samples_generate(const samples_options *o, const char *dir, core_error *err)
{
    samples_plan p;
    int rc = samples_plan_make(&p, o, err);
    if (!rc && o->leave_frame)
        rc = samples_plan_leave_frame(&p, err);
    if (!rc && o->start_outside)
        rc = samples_plan_start_outside(&p, err);
    if (!rc)
        rc = core_mkdir_p(dir, err);
    if (!rc)
        rc = samples_write_actuator_yaml(&p, dir, err);
    if (!rc)
        rc = samples_write_recording_yaml(&p, dir, err);
    if (!rc)
        rc = samples_write_sidecar(&p, dir, err);
    if (!rc)
        rc = samples_write_power_log(&p, dir, err);
    if (!rc)
        rc = samples_write_video_and_truth(&p, dir, err);
    samples_plan_free(&p);
    return rc;
}
