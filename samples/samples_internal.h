/* samples_internal.h — shared between the files of samples/ only. */
#ifndef SMALAB_SAMPLES_INTERNAL_H
#define SMALAB_SAMPLES_INTERNAL_H

#include "model.h"
#include "samples.h"

#include <stddef.h>
#include <stdint.h>

/* --- rng.c: splitmix64 (Steele, Lea, Flood 2014), seeded, no global state */
typedef struct samples_rng {
    uint64_t state;
} samples_rng;

void samples_rng_seed(samples_rng *r, uint64_t seed);
uint64_t samples_rng_next(samples_rng *r);
double samples_rng_uniform(samples_rng *r);                 /* [0, 1) */
double samples_rng_range(samples_rng *r, double lo, double hi); /* [lo, hi) */
double samples_rng_gauss(samples_rng *r);                   /* N(0, 1), Box-Muller */

/* --- motion.c: the kinematic stand-in ------------------------------------ */

/* The drive waveform on the waveform clock (t = 0 at the waveform start,
 * the floor current before and after): the model's drive (model.h) parsed
 * from an interfaces.md §2 spec. */
typedef struct samples_wave {
    double floor_A, peak_A;
    char spec[160];    /* "step:floor=0.038,peak=0.198,start=0,width=6" */
    model_drive drive; /* model_drive_parse(spec) */
} samples_wave;

/* I(t), A (model_drive_current). */
double samples_wave_current(const samples_wave *w, double t_s);

/* The stand-in's state on a uniform time grid (waveform clock). */
typedef struct samples_motion {
    size_t n;
    double t0_s, dt_s;   /* grid: t_i = t0 + i dt */
    double *activation;  /* a(t) in [0, 1] */
    double *temperature_C;
    double ambient_C;
} samples_motion;

/* Integrates the lags exactly per grid step (piecewise-constant drive). */
int samples_motion_run(samples_motion *m, const samples_wave *w, double t0_s, double dt_s,
                       size_t n, double ambient_C, core_error *err);
void samples_motion_free(samples_motion *m);

/* --- trajectory.c: motion + wire state on a uniform grid ---------------- */

typedef struct samples_traj {
    size_t n, n_markers;
    double t0_s, dt_s;      /* grid on the wave clock */
    double *mx, *my;        /* n x n_markers marker positions, beam frame, mm */
    double *tip_angle_rad;  /* n (0 for linear) */
    double *strain;         /* n wire strain (linear; NaN for beams) */
    double *temperature_C, *stress_Pa, *xi; /* n: the wire's SMA state (stress NaN: unknown) */
    char model[256];        /* which motion model produced it */
} samples_traj;

typedef struct samples_traj_state {
    double tip_angle_rad, strain, temperature_C, stress_Pa, xi;
    double *mx, *my;        /* caller-provided, n_markers each */
} samples_traj_state;

int samples_traj_alloc(samples_traj *t, size_t n, size_t n_markers, double t0_s, double dt_s);
void samples_traj_free(samples_traj *t);
/* Linear interpolation at wave time t (ends held). */
void samples_traj_at(const samples_traj *t, double time_s, samples_traj_state *s);
/* The kinematic stand-in (motion.c) on the grid. */
int samples_traj_standin(samples_traj *t, const core_actuator *a, const samples_wave *w,
                         double kappa_fab_per_mm, double kappa_act_per_mm, double t0_s,
                         double dt_s, size_t n, core_error *err);
/* The project's model (model_unimorph_simulate / model_linear_simulate). */
int samples_traj_model(samples_traj *t, const core_actuator *a, const samples_wave *w,
                       double kappa_fab_per_mm, double ambient_C, double t0_s, double dt_s,
                       size_t n, core_error *err);
/* (3.14)-(3.16) resistivity through model_sma_resistivity, Ohm m. */
double samples_resistivity(const core_sma_params *p, double xi, double T_C);

/* --- as_built.c: the actuator the motion comes from ---------------------- */

#define SAMPLES_AS_BUILT_MAX 16
typedef struct samples_as_built {
    size_t n;                         /* keys given */
    struct {
        char key[64];                 /* actuator key (core_actuator_set_number) or a sample key */
        double nominal, value;        /* in the key's file unit */
    } items[SAMPLES_AS_BUILT_MAX];
    double fabrication_bend_deg;      /* the rest bend's tip angle, ° (nominal 2.5) */
    double ambient_C;                 /* the room while filming, °C (recording.yaml: 21) */
} samples_as_built;

void samples_as_built_default(samples_as_built *ab);
/* Parses o->as_built ("KEY=VALUE,..."; VALUE a number or xFACTOR of the
 * nominal) into `built` (a copy of the nominal actuator) and `ab`. Bad key
 * or value: status 2 naming it. */
int samples_as_built_apply(const char *spec, core_actuator *built, samples_as_built *ab,
                           core_error *err);
/* {"KEY": {"nominal": v, "as_built": v}, ...} */
struct cJSON *samples_as_built_json(const samples_as_built *ab);

/* --- scene.c: rendering --------------------------------------------------- */

typedef struct samples_scene samples_scene;

/* Beam frame -> image: p = origin + R(axis) (x, -y) / mm_per_px; beam y
 * (the bending side) points to the image's "up" when axis = 0. */
typedef struct samples_geometry {
    double mm_per_px;
    double origin_x_px, origin_y_px;
    double axis_angle_rad; /* angle of the beam x axis in the image (x right, y down) */
} samples_geometry;

void samples_beam_to_px(const samples_geometry *g, double x_mm, double y_mm, double *px,
                        double *py);
void samples_px_to_beam(const samples_geometry *g, double px, double py, double *x_mm,
                        double *y_mm);

/* What moves in one sub-exposure, in the beam frame (mm). */
typedef struct samples_pose {
    size_t n_points;       /* the strip / wire centre line, from the clamp out */
    const double *x_mm, *y_mm;
    size_t n_markers;
    const double *marker_x_mm, *marker_y_mm;
    double mass_x_mm;      /* linear: the bias mass's top (beam x), NaN for none */
} samples_pose;

typedef struct samples_scene_config {
    int width, height;
    int linear;            /* 1: vertical wire + bias mass; 0: clamp + strip */
    samples_geometry geom;
    double marker_radius_px;
    double strip_half_width_px;
    double wire_offset_mm; /* SMA wire beside the strip (unimorph) */
    double tag_size_mm;    /* black-border edge */
    double tag_center_px[2];
    double tag_angle_rad;
    int tag_id;
    double led_px[2];
    uint64_t seed;
} samples_scene_config;

samples_scene *samples_scene_create(const samples_scene_config *c, core_error *err);
void samples_scene_destroy(samples_scene *s);

/* The four corners (px) of the tag's black border, in AprilTag's order
 * (as apriltag_detection's p[]: counter-clockwise in the image from the
 * tag's bottom-left when upright). */
void samples_scene_tag_corners(const samples_scene *s, double corners[4][2]);

/* Renders one frame into `out` (width*height bytes): the `n_sub` poses
 * are the sub-exposures (motion blur), `led_lit` the fraction of the
 * exposure the LED was on. Writes the rendered intensity centroid of each
 * marker to centroid_px[2 j], [2 j + 1]. */
int samples_scene_render(samples_scene *s, const samples_pose *poses, size_t n_sub,
                         double led_lit, uint8_t *out, double *centroid_px);

/* What a real rig adds to a frame (samples/disturb.c fills it). */
typedef struct samples_extras {
    int n_spots;
    double spot[4][4];     /* glints: x, y (px), sigma (px), amplitude (DN) */
    int n_discs;
    double disc[4][2];     /* marker-like reflective discs (px), drawn as markers */
    int probe;             /* 1: a dark rod in front of everything */
    double probe_rect[4];  /* its x0, y0, x1, y1, px */
} samples_extras;

/* samples_scene_render with the extras drawn over the scene (NULL: none;
 * then exactly samples_scene_render). */
int samples_scene_render_extras(samples_scene *s, const samples_pose *poses, size_t n_sub,
                                double led_lit, const samples_extras *ex, uint8_t *out,
                                double *centroid_px);

/* --- disturb.c: a real rig's disturbances (samples_options) -------------- */

/* 1 when any disturbance option is set. */
int samples_disturb_any(const samples_options *o);
/* The extras of the frame at video time t_v (s); `marker_px` (2 per
 * marker) the markers' positions in this frame; `rest_px` at rest. The
 * glint's flicker comes from `rng` (a generator of its own, so that the
 * scene's noise is the same with or without disturbances). */
void samples_disturb_frame(const samples_options *o, const samples_scene_config *c,
                           const double *rest_px, size_t n_markers, double t_v,
                           samples_rng *rng, samples_extras *ex);
/* visible[j] = 1 when marker j (centre marker_px) lies wholly inside the
 * image and nothing of `ex` covers it. */
void samples_disturb_visible(const samples_scene_config *c, const samples_extras *ex,
                             const double *marker_px, size_t n_markers, int *visible);

#endif
