/* plan.c — the plan of one sample: its actuator (nominal and as built),
 * waveform, camera sidecar and frame clock, timeline, scene geometry and
 * motion (sample.c gives the timeline). */
#include "sample_plan.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LOG_TICK_S 20.48e-6 /* Keysight sample-interval quantum */
#define MOTION_DT_S 1e-3

/* The Edgertronic sidecar: one `Frame Rate:` (older firmware) or, with a
 * second rate, the Pre-trigger / Post-trigger 1 rates with their durations
 * (newer firmware). Sets p->n_frames. */
static int make_sidecar(samples_plan *p, core_error *err)
{
    const samples_options *o = &p->o;
    capture_sidecar *sc = &p->sidecar;
    capture_sidecar_init(sc);
    char num[64];
    int rc = 0;
#define ADD(g, label, value, unit) rc = rc ? rc : capture_sidecar_add(sc, g, label, value, unit, err)
    ADD(0, "Camera", "SC1", "");
    ADD(0, "Serial number", "SC1-10463", "");
    ADD(0, "Firmware", "2.4.1", "");
    snprintf(num, sizeof num, "%d", o->width);
    ADD(1, "Horizontal", num, "pixels");
    snprintf(num, sizeof num, "%d", o->height);
    ADD(1, "Vertical", num, "pixels");
    if (o->post_fps > 0) {
        /* the first 40 % of the video at --fps, the rest at --post-fps */
        long pre = lround(0.4 * o->duration_s * o->fps);
        long post = lround((o->duration_s - (double)pre / o->fps) * o->post_fps);
        p->n_frames = pre + post;
        snprintf(num, sizeof num, "%g", o->fps);
        ADD(1, "Pre-trigger Frame Rate", num, "fps");
        snprintf(num, sizeof num, "%.9g", (double)pre / o->fps);
        ADD(1, "Pre-trigger Duration", num, "s");
        snprintf(num, sizeof num, "%g", o->post_fps);
        ADD(1, "Post-trigger 1 Frame Rate", num, "fps");
        snprintf(num, sizeof num, "%.9g", (double)post / o->post_fps);
        ADD(1, "Post-trigger 1 Duration", num, "s");
    } else {
        p->n_frames = lround(o->duration_s * o->fps);
        snprintf(num, sizeof num, "%g", o->fps);
        ADD(1, "Frame Rate", num, "fps");
    }
    snprintf(num, sizeof num, "1/%ld", lround(1.0 / o->shutter_s));
    ADD(1, "Shutter", num, "");
    snprintf(num, sizeof num, "%ld", p->n_frames);
    ADD(1, "Frame count", num, "frames");
    ADD(1, "Pre-trigger frames", "0", "frames");
    ADD(1, "Trigger delay", "0", "us");
    ADD(1, "Sensitivity", "ISO 3200", "");
    ADD(2, "Date", "2020-09-01 16:19:49", "");
#undef ADD
    snprintf(sc->path, sizeof sc->path, "%s", p->video_name);
    return rc;
}

int samples_write_sidecar(const samples_plan *p, const char *dir, core_error *err)
{
    char video[4200], path[4300];
    snprintf(video, sizeof video, "%s/%s", dir, p->video_name);
    capture_sidecar_path(video, path, sizeof path);
    return capture_sidecar_write(&p->sidecar, path, err);
}

/* --- The plan: geometry, timeline, waveform ------------------------------ */

int samples_plan_make(samples_plan *p, const samples_options *o, core_error *err)
{
    memset(p, 0, sizeof *p);
    p->o = *o;
    p->def = samples_find_def(o->name);
    if (!p->def)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "sample '%s': unknown; expected one of unimorph-step, "
                              "unimorph-sine, unimorph-trapezoid, linear-step, linear-sine, "
                              "linear-trapezoid, unimorph-curl",
                              o->name);
    const double max_fps = fmax(o->fps, o->post_fps);
    if (!(o->fps >= 10 && o->fps <= 100000) || !(o->post_fps == 0 || (o->post_fps >= 10 && o->post_fps <= 100000)) ||
        !(o->duration_s >= 0.5 && o->duration_s <= 600) || o->width < 160 || o->height < 128 ||
        o->width > 4096 || o->height > 4096 || !(o->shutter_s > 0 && o->shutter_s <= 1.0 / max_fps))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "expected --fps and --post-fps 10..100000, --duration "
                              "0.5..600 s, --size from 160x128 to 4096x4096 and a shutter no "
                              "longer than one frame (got %g / %g fps, %g s, %dx%d, %g s)",
                              o->fps, o->post_fps, o->duration_s, o->width, o->height,
                              o->shutter_s);
    capture_write_options wo = {o->crf, o->preset};
    if (capture_write_options_check(&wo, err)) {
        core_error_prefix(err, "sample video: ");
        return -1;
    }
    snprintf(p->video_name, sizeof p->video_name, "slomo_%llu.mov",
             (unsigned long long)(1671234567ULL + o->seed % 100000000ULL));
    samples_rng rng;
    samples_rng_seed(&rng, o->seed);
    const int linear = p->def->linear;
    core_actuator_defaults(&p->act, linear ? CORE_ACTUATOR_LINEAR : CORE_ACTUATOR_UNIMORPH);
    if (p->def->length_mm > 0 && !linear) {
        p->act.length_m = p->def->length_mm * 1e-3;
        for (size_t j = 0; j < p->act.n_markers; j++)
            p->act.markers_mm[j] = p->def->length_mm * (double)j / (double)(p->act.n_markers - 1);
    }
    free(p->act.taps_mm);
    p->act.n_taps = 3;
    p->act.taps_mm = malloc(3 * sizeof(double));
    if (!p->act.taps_mm || !p->act.markers_mm)
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory");
    double len_mm = linear ? p->act.wire_length_m * 1e3 : p->act.length_m * 1e3;
    for (int i = 0; i < 3; i++)
        p->act.taps_mm[i] = len_mm * i / 2.0;
    if (core_actuator_copy(&p->built, &p->act))
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory");
    if (samples_as_built_apply(o->as_built, &p->built, &p->as_built, err))
        return -1;

    /* Waveform: shapes scaled to the video length (12 s: step 6 s,
     * sine period 9.6 s, trapezoid 3 + 3 + 3 s). */
    const double D = o->duration_s;
    samples_wave *w = &p->wave;
    w->floor_A = 0.038;
    w->peak_A = p->def->peak_A > 0 ? p->def->peak_A : 0.198;
    if (p->def->wave_kind == 0)
        snprintf(w->spec, sizeof w->spec, "step:floor=%g,peak=%g,start=0,width=%g", w->floor_A,
                 w->peak_A, 0.5 * D);
    else if (p->def->wave_kind == 1)
        snprintf(w->spec, sizeof w->spec, "sine:floor=%g,peak=%g,start=0,period=%g,cycles=1",
                 w->floor_A, w->peak_A, 0.8 * D);
    else
        snprintf(w->spec, sizeof w->spec,
                 "trapezoid:floor=%g,peak=%g,start=0,rise=%g,hold=%g,fall=%g", w->floor_A,
                 w->peak_A, 0.25 * D, 0.25 * D, 0.25 * D);
    if (model_drive_parse(&w->drive, w->spec, err))
        return -1;

    /* Timeline: the camera's clock, then the switch-on inside frame k0's exposure. */
    if (make_sidecar(p, err) || capture_clock_from_sidecar(&p->sidecar, &p->clock, err))
        return -1;
    p->shutter_s = p->clock.shutter_s;
    if (!(o->camera_lead_s >= 0 && o->camera_lead_s <= D - 0.5) || !(o->glint_s >= 0) ||
        ((o->leave_frame || o->start_outside) && linear) || (o->probe && (o->probe_marker >= p->act.n_markers ||
                      o->probe_last_marker >= p->act.n_markers)))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "expected --camera-lead 0..duration - 0.5 s, --glint >= 0 s, "
                              "--probe 0..%zu and leave-frame, start-outside for unimorph samples only",
                              p->act.n_markers - 1);
    double lead_v = o->camera_lead_s > 0 ? o->camera_lead_s : fmin(1.0, 0.15 * D);
    long k0 = lround(lead_v * o->fps) + (long)(samples_rng_uniform(&rng) * 8);
    double phase = samples_rng_range(&rng, -0.4, 0.4) * p->shutter_s;
    p->t_on_s = capture_clock_time(&p->clock, (double)k0) + phase;
    p->lead_s = samples_rng_range(&rng, 1.0, 3.0);
    p->interval_s = (o->log == SAMPLES_LOG_14585A_CSV ? 50 : 49) * LOG_TICK_S;

    /* Geometry, laid out on a 640 x 512 reference and scaled. */
    const double scale = fmin(o->width / 640.0, o->height / 512.0);
    samples_scene_config *c = &p->scene;
    c->width = o->width;
    c->height = o->height;
    c->linear = linear;
    c->seed = o->seed;
    c->tag_id = 0;
    double roll = samples_rng_range(&rng, -2.0, 2.0) * M_PI / 180.0;
    if (linear) {
        c->geom.mm_per_px = 0.7 / scale;
        c->geom.origin_x_px = (300 + samples_rng_range(&rng, -10, 10)) * scale;
        c->geom.origin_y_px = (50 + samples_rng_range(&rng, -4, 4)) * scale;
        c->geom.axis_angle_rad = M_PI / 2 + roll;
        c->strip_half_width_px = 0.35;
        p->tag_size_mm = 40.0;
        c->tag_center_px[0] = 480 * scale;
        c->tag_center_px[1] = 250 * scale;
        c->led_px[0] = 80 * scale;
        c->led_px[1] = 470 * scale;
    } else {
        c->geom.mm_per_px = (p->def->mm_per_px > 0 ? p->def->mm_per_px : 0.2) / scale;
        c->geom.origin_x_px = (95 + samples_rng_range(&rng, -6, 6)) * scale;
        c->geom.origin_y_px = (345 + samples_rng_range(&rng, -6, 6)) * scale;
        c->geom.axis_angle_rad = roll;
        c->strip_half_width_px = 1.0;
        c->wire_offset_mm = p->built.offset_m * 1e3;
        p->tag_size_mm = 20.0;
        c->tag_center_px[0] = 470 * scale;
        c->tag_center_px[1] = 440 * scale;
        c->led_px[0] = 45 * scale;
        c->led_px[1] = 478 * scale;
        double theta_fab = p->as_built.fabrication_bend_deg * M_PI / 180;
        double theta_max = (p->def->standin_max_deg > 0 ? p->def->standin_max_deg : 80.0) * M_PI / 180;
        p->kappa_fab = theta_fab / len_mm;
        p->kappa_act = (theta_max - theta_fab) / len_mm;
    }
    c->tag_size_mm = p->tag_size_mm;
    c->tag_angle_rad = roll + samples_rng_range(&rng, -1.0, 1.0) * M_PI / 180.0;
    double r = 4.5 * scale;
    c->marker_radius_px = r < 3 ? 3 : r > 6 ? 6 : r;

    snprintf(p->log_name, sizeof p->log_name, "%s",
             o->log == SAMPLES_LOG_DLOG ? "default.dlog"
             : o->log == SAMPLES_LOG_N6705_CSV ? "datalog.csv" : "waveform.csv");

    /* The motion on a 1 ms grid covering log and video: the model, or the
     * stand-in when asked for or when the model fails. */
    double t0 = -p->lead_s - 0.1;
    size_t n = (size_t)((D + p->lead_s + 1.5) / MOTION_DT_S);
    if (!o->standin_motion) {
        core_error model_err;
        core_error_clear(&model_err);
        if (samples_traj_model(&p->traj, &p->built, w, p->kappa_fab, p->as_built.ambient_C, t0,
                               MOTION_DT_S, n, &model_err) == 0)
            return 0;
        fprintf(stderr, "smalab sample: the model failed (%s); using the kinematic stand-in\n",
                model_err.message);
    }
    return samples_traj_standin(&p->traj, &p->built, w, p->kappa_fab, p->kappa_act, t0,
                                MOTION_DT_S, n, err);
}

void samples_plan_free(samples_plan *p)
{
    samples_traj_free(&p->traj);
    capture_sidecar_free(&p->sidecar);
    core_actuator_free(&p->act);
    core_actuator_free(&p->built);
}

/* --leave-frame: the view moved down the beam's bending side so that the
 * tip marker's highest point in the video lies three radii past the top
 * edge (the clamp, the tag and the LED stay in view). */
int samples_plan_leave_frame(samples_plan *p, core_error *err)
{
    samples_shape sh;
    if (samples_shape_alloc(p, &sh))
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory");
    const size_t tip = p->act.n_markers - 1;
    double top = INFINITY;
    for (long k = 0; k < p->n_frames; k++) {
        samples_traj_at(&p->traj, capture_clock_time(&p->clock, (double)k) - p->t_on_s, &sh.st);
        double x, y;
        samples_beam_to_px(&p->scene.geom, sh.st.mx[tip], sh.st.my[tip], &x, &y);
        top = fmin(top, y);
    }
    samples_shape_free(&sh);
    double shift = top + 3 * p->scene.marker_radius_px;
    p->scene.geom.origin_y_px -= fmin(fmax(shift, 0), p->scene.geom.origin_y_px - 60);
    return 0;
}

/* start-outside: the view moved along the image's x so that the tip marker
 * lies two radii past the right edge at rest (the chain is first found
 * without it); it must come into view as the beam bends. */
int samples_plan_start_outside(samples_plan *p, core_error *err)
{
    samples_shape sh;
    if (samples_shape_alloc(p, &sh))
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory");
    const size_t tip = p->act.n_markers - 1;
    double x_rest = NAN, x_min = INFINITY, y;
    for (long k = 0; k < p->n_frames; k++) {
        samples_traj_at(&p->traj, capture_clock_time(&p->clock, (double)k) - p->t_on_s, &sh.st);
        double x;
        samples_beam_to_px(&p->scene.geom, sh.st.mx[tip], sh.st.my[tip], &x, &y);
        if (k == 0)
            x_rest = x;
        x_min = fmin(x_min, x);
    }
    samples_shape_free(&sh);
    double R = p->scene.marker_radius_px, edge = p->scene.width - 1;
    double shift = edge + 2 * R - x_rest;
    if (x_min + shift > edge - 2 * R)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "--disturb start-outside: the tip marker moves %.1f px along x, "
                              "too little to come into view (needs %.1f px; a longer duration "
                              "or a larger bend)", x_rest - x_min, 4 * R);
    p->scene.geom.origin_x_px += shift;
    return 0;
}
