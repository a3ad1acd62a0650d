/* sample_plan.h — one sample's plan and the writers that share it (the
 * files of samples_generate only: sample.c, plan.c, shape.c, wire_log.c,
 * manifests.c, truth_video.c). */
#ifndef SMALAB_SAMPLE_PLAN_H
#define SMALAB_SAMPLE_PLAN_H

#include "capture.h"
#include "samples_internal.h"

/* One entry of the sample catalogue (sample.c). */
typedef struct samples_def {
    const char *name;
    int linear;
    int wave_kind; /* 0 step, 1 sine, 2 trapezoid */
    const char *description;
    /* A beam other than the project default's (0: the default's): */
    double length_mm;    /* beam length; the 11 markers spread evenly along it */
    double peak_A;       /* drive peak current (0: 0.198 A) */
    double mm_per_px;    /* view scale on the 640 x 512 reference (0: 0.2) */
    double standin_max_deg; /* the stand-in motion's tip angle at full drive (0: 80) */
} samples_def;

/* The catalogue entry named `name`, NULL when unknown. */
const samples_def *samples_find_def(const char *name);

/* Everything about one generation that the writers share. */
typedef struct samples_plan {
    const samples_def *def;
    samples_options o;
    core_actuator act;       /* nominal: what actuator.yaml states */
    core_actuator built;     /* as built (--as-built): what moves and what the log measures */
    samples_as_built as_built;
    samples_wave wave;
    samples_traj traj;
    samples_scene_config scene;
    capture_sidecar sidecar; /* the camera's metadata, as written */
    capture_clock clock;     /* frame index -> video time, from that sidecar */
    double shutter_s;        /* exposure, as the sidecar states it */
    long n_frames;
    double t_on_s;       /* waveform start, video time */
    double lead_s;       /* log time of the waveform start */
    double interval_s;   /* log sample interval */
    double kappa_fab, kappa_act; /* unimorph curvatures, 1/mm */
    double tag_size_mm;
    char video_name[64];
    char log_name[32];
} samples_plan;
/* --- The actuator's shape at wave time t ---------------------------------- */

/* plan.c: checks the options (status 2 naming them) and lays out the
 * sample: actuators, waveform, sidecar and clock, timeline, geometry and
 * motion. Free with samples_plan_free (also after a failure). */
int samples_plan_make(samples_plan *p, const samples_options *o, core_error *err);
void samples_plan_free(samples_plan *p);
/* --leave-frame: moves the view so that the tip marker leaves the top edge. */
int samples_plan_leave_frame(samples_plan *p, core_error *err);
int samples_plan_start_outside(samples_plan *p, core_error *err);
/* The Edgertronic sidecar beside the video in `dir`. */
int samples_write_sidecar(const samples_plan *p, const char *dir, core_error *err);

/* shape.c: the actuator's shape at wave time t. */
typedef struct samples_shape {
    samples_traj_state st;
    double *x_mm, *y_mm; /* centre line (strip or wire) */
    size_t n, cap;
    double mass_x_mm;
} samples_shape;

int samples_shape_alloc(const samples_plan *p, samples_shape *sh);
void samples_shape_free(samples_shape *sh);
void samples_shape_at(const samples_plan *p, double t_w, samples_shape *sh);

/* wire_log.c, manifests.c, truth_video.c: the files of the folder `dir`. */
int samples_write_power_log(const samples_plan *p, const char *dir, core_error *err);
int samples_write_actuator_yaml(const samples_plan *p, const char *dir, core_error *err);
int samples_write_recording_yaml(const samples_plan *p, const char *dir, core_error *err);
int samples_write_video_and_truth(const samples_plan *p, const char *dir, core_error *err);

#endif
