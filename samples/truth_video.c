/* truth_video.c — the sample's video (rendered frame by frame, with motion
 * blur and any disturbances) and its truth.json. */
#include "sample_plan.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_SUB_EXPOSURES 4

static double led_lit_fraction(const samples_plan *p, long k)
{
    double start = capture_clock_time(&p->clock, (double)k) - 0.5 * p->shutter_s;
    double f = (start + p->shutter_s - p->t_on_s) / p->shutter_s;
    return f < 0 ? 0 : f > 1 ? 1 : f;
}

static cJSON *number_array(const double *v, size_t n)
{
    cJSON *a = cJSON_CreateArray();
    for (size_t i = 0; i < n; i++)
        cJSON_AddItemToArray(a, isfinite(v[i]) ? cJSON_CreateNumber(v[i]) : cJSON_CreateNull());
    return a;
}

static cJSON *truth_header(const samples_plan *p, samples_scene *scene)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "sample", p->def->name);
    cJSON_AddStringToObject(root, "description", p->def->description);
    cJSON_AddNumberToObject(root, "seed", (double)p->o.seed);
    cJSON_AddStringToObject(root, "motion_model", p->traj.model);
    cJSON_AddStringToObject(root, "video", p->video_name);
    cJSON_AddStringToObject(root, "power_log", p->log_name);
    cJSON_AddStringToObject(root, "power_log_format", samples_log_format_name(p->o.log));
    cJSON_AddNumberToObject(root, "capture_fps", p->o.fps);
    cJSON_AddNumberToObject(root, "shutter_s", p->shutter_s);
    cJSON *segs = cJSON_AddArrayToObject(root, "rate_segments");
    for (size_t i = 0; i < p->clock.n_segments; i++) {
        const capture_rate_segment *g = &p->clock.segments[i];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "first_frame", (double)g->first_frame);
        cJSON_AddNumberToObject(o, "fps", g->fps);
        cJSON_AddNumberToObject(o, "start_video_s", g->start_time_s);
        cJSON_AddItemToArray(segs, o);
    }
    cJSON_AddNumberToObject(root, "container_fps", 30);
    cJSON_AddNumberToObject(root, "video_crf", p->o.crf);
    cJSON_AddStringToObject(root, "video_preset", p->o.preset);
    cJSON_AddNumberToObject(root, "n_frames", (double)p->n_frames);
    cJSON_AddNumberToObject(root, "width", p->o.width);
    cJSON_AddNumberToObject(root, "height", p->o.height);
    cJSON_AddNumberToObject(root, "mm_per_px", p->scene.geom.mm_per_px);
    double o[2] = {p->scene.geom.origin_x_px, p->scene.geom.origin_y_px};
    cJSON_AddItemToObject(root, "origin_px", number_array(o, 2));
    cJSON_AddNumberToObject(root, "axis_angle_rad", p->scene.geom.axis_angle_rad);
    cJSON_AddStringToObject(root, "beam_frame",
                            "px = origin + (x cos a + y sin a, x sin a - y cos a) / mm_per_px, "
                            "a = axis_angle_rad measured in the image (x right, y down); beam y "
                            "is the bending side");
    cJSON_AddNumberToObject(root, "marker_radius_px", p->scene.marker_radius_px);
    cJSON_AddItemToObject(root, "markers_mm", number_array(p->act.markers_mm, p->act.n_markers));
    cJSON_AddItemToObject(root, "taps_mm", number_array(p->act.taps_mm, p->act.n_taps));
    if (!p->def->linear) {
        cJSON_AddNumberToObject(root, "rest_curvature_per_mm", p->kappa_fab);
        cJSON_AddNumberToObject(root, "fabrication_tip_angle_deg",
                                p->kappa_fab * p->act.length_m * 1e3 * 180 / M_PI);
    }
    cJSON_AddItemToObject(root, "as_built", samples_as_built_json(&p->as_built));
    cJSON *tag = cJSON_AddObjectToObject(root, "apriltag");
    cJSON_AddStringToObject(tag, "family", "tag36h11");
    cJSON_AddNumberToObject(tag, "id", p->scene.tag_id);
    cJSON_AddNumberToObject(tag, "size_mm", p->tag_size_mm);
    double corners[4][2];
    samples_scene_tag_corners(scene, corners);
    cJSON *cs = cJSON_AddArrayToObject(tag, "corners_px");
    for (int k = 0; k < 4; k++)
        cJSON_AddItemToArray(cs, number_array(corners[k], 2));
    cJSON *led = cJSON_AddObjectToObject(root, "led");
    cJSON_AddItemToObject(led, "center_px", number_array(p->scene.led_px, 2));
    cJSON_AddNumberToObject(led, "on_video_s", p->t_on_s);
    cJSON_AddNumberToObject(root, "led_on_frame", capture_clock_frame(&p->clock, p->t_on_s));
    cJSON_AddStringToObject(root, "waveform", p->wave.spec);
    cJSON_AddNumberToObject(root, "waveform_start_video_s", p->t_on_s);
    cJSON_AddNumberToObject(root, "waveform_start_log_s", p->lead_s);
    cJSON_AddNumberToObject(root, "offset_s", p->lead_s - p->t_on_s);
    cJSON_AddNumberToObject(root, "log_sample_interval_s", p->interval_s);
    if (samples_disturb_any(&p->o)) {
        cJSON *d = cJSON_AddObjectToObject(root, "disturbances");
        cJSON_AddNumberToObject(d, "glint_s", p->o.glint_s);
        cJSON_AddNumberToObject(d, "probe_marker", p->o.probe ? (double)p->o.probe_marker : -1);
        if (p->o.probe && p->o.probe_last_marker > p->o.probe_marker)
            cJSON_AddNumberToObject(d, "probe_last_marker", (double)p->o.probe_last_marker);
        cJSON_AddBoolToObject(d, "second_object", p->o.second_object);
        cJSON_AddBoolToObject(d, "leave_frame", p->o.leave_frame);
        cJSON_AddBoolToObject(d, "start_outside", p->o.start_outside);
        cJSON_AddNumberToObject(d, "camera_lead_s", p->o.camera_lead_s);
    }
    return root;
}

/* The per-frame part of truth.json. Everything but the rendered centroids
 * is recomputed here from the frame index, so the render loop keeps no
 * allocations alive between frames. */
static cJSON *truth_frames(const samples_plan *p, const double *centroids, const int *visible,
                           samples_shape *mid)
{
    const size_t nm = p->act.n_markers;
    cJSON *frames = cJSON_CreateArray();
    double *v = malloc(4 * nm * sizeof *v);
    if (!v)
        return frames;
    double *cx = v, *cy = v + nm, *xs = v + 2 * nm, *ys = v + 3 * nm;
    for (long k = 0; k < p->n_frames; k++) {
        double t_w = capture_clock_time(&p->clock, (double)k) - p->t_on_s;
        samples_traj_at(&p->traj, t_w, &mid->st);
        cJSON *fr = cJSON_CreateObject();
        cJSON_AddNumberToObject(fr, "frame", (double)k);
        cJSON_AddNumberToObject(fr, "time_s", t_w);
        cJSON_AddNumberToObject(fr, "current_A", samples_wave_current(&p->wave, t_w));
        cJSON_AddNumberToObject(fr, "led_lit_fraction", led_lit_fraction(p, k));
        cJSON_AddNumberToObject(fr, "temperature_C", mid->st.temperature_C);
        core_json_add_number(fr, "stress_MPa", mid->st.stress_Pa * 1e-6);
        cJSON_AddNumberToObject(fr, "martensite_fraction", mid->st.xi);
        if (p->def->linear)
            cJSON_AddNumberToObject(fr, "strain", mid->st.strain);
        else
            cJSON_AddNumberToObject(fr, "tip_angle_deg", mid->st.tip_angle_rad * 180 / M_PI);
        const double *c = centroids + (size_t)k * 2 * nm;
        for (size_t j = 0; j < nm; j++) {
            cx[j] = c[2 * j];
            cy[j] = c[2 * j + 1];
            samples_px_to_beam(&p->scene.geom, cx[j], cy[j], &xs[j], &ys[j]);
        }
        cJSON_AddItemToObject(fr, "x_px", number_array(cx, nm));
        cJSON_AddItemToObject(fr, "y_px", number_array(cy, nm));
        cJSON_AddItemToObject(fr, "x_mm", number_array(xs, nm));
        cJSON_AddItemToObject(fr, "y_mm", number_array(ys, nm));
        if (visible) {
            cJSON *vis = cJSON_AddArrayToObject(fr, "visible");
            for (size_t j = 0; j < nm; j++)
                cJSON_AddItemToArray(vis, cJSON_CreateBool(visible[(size_t)k * nm + j]));
        }
        cJSON_AddItemToArray(frames, fr);
    }
    free(v);
    return frames;
}

int samples_write_video_and_truth(const samples_plan *p, const char *dir, core_error *err)
{
    samples_scene *scene = samples_scene_create(&p->scene, err);
    if (!scene)
        return -1;
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, p->video_name);
    capture_write_options wo = {p->o.crf, p->o.preset};
    capture_writer *w = capture_writer_open_with(path, p->o.width, p->o.height, 1, 30.0, &wo, err);
    uint8_t *img = malloc((size_t)p->o.width * p->o.height);
    const size_t nm = p->act.n_markers;
    double *centroids = malloc((size_t)p->n_frames * 2 * nm * sizeof(double));
    samples_shape sh[N_SUB_EXPOSURES], mid;
    memset(sh, 0, sizeof sh);
    memset(&mid, 0, sizeof mid);
    const int disturbed = samples_disturb_any(&p->o);
    int *visible = disturbed ? malloc((size_t)p->n_frames * nm * sizeof(int)) : NULL;
    double *rest_px = malloc(2 * nm * sizeof(double));
    samples_rng flicker;
    samples_rng_seed(&flicker, p->o.seed * 31 + 5);
    int ok = w && img && centroids && rest_px && (!disturbed || visible) &&
             samples_shape_alloc(p, &mid) == 0;
    if (ok) { /* the markers at rest: the pose of the first frame */
        samples_traj_at(&p->traj, capture_clock_time(&p->clock, 0) - p->t_on_s, &mid.st);
        for (size_t j = 0; j < nm; j++)
            samples_beam_to_px(&p->scene.geom, mid.st.mx[j], mid.st.my[j], &rest_px[2 * j],
                               &rest_px[2 * j + 1]);
    }
    for (int k = 0; ok && k < N_SUB_EXPOSURES; k++)
        ok = samples_shape_alloc(p, &sh[k]) == 0;
    core_progress prog;
    if (p->o.progress)
        core_progress_start(&prog, "sample: rendering", (double)p->n_frames);
    int rc = ok ? 0 : core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start writing", path);
    for (long k = 0; !rc && k < p->n_frames; k++) {
        samples_pose poses[N_SUB_EXPOSURES];
        double t_v = capture_clock_time(&p->clock, (double)k);
        for (int i = 0; i < N_SUB_EXPOSURES; i++) {
            double t = t_v + p->shutter_s * ((i + 0.5) / N_SUB_EXPOSURES - 0.5) - p->t_on_s;
            samples_shape_at(p, t, &sh[i]);
            poses[i] = (samples_pose){sh[i].n, sh[i].x_mm, sh[i].y_mm, nm, sh[i].st.mx,
                                      sh[i].st.my, sh[i].mass_x_mm};
        }
        double *c = centroids + (size_t)k * 2 * nm;
        if (disturbed) {
            samples_extras ex;
            samples_disturb_frame(&p->o, &p->scene, rest_px, nm, t_v, &flicker, &ex);
            samples_scene_render_extras(scene, poses, N_SUB_EXPOSURES, led_lit_fraction(p, k),
                                        &ex, img, c);
            samples_disturb_visible(&p->scene, &ex, c, nm, visible + (size_t)k * nm);
        } else {
            samples_scene_render(scene, poses, N_SUB_EXPOSURES, led_lit_fraction(p, k), img, c);
        }
        rc = capture_writer_write(w, img, (size_t)p->o.width, err);
        if (p->o.progress)
            core_progress_update(&prog, (double)k + 1);
    }
    if (p->o.progress)
        core_progress_finish(&prog);
    if (!rc)
        rc = capture_writer_close(w, err);
    else
        capture_writer_abort(w);
    if (!rc) {
        cJSON *root = truth_header(p, scene);
        cJSON_AddItemToObject(root, "frames", truth_frames(p, centroids, visible, &mid));
        snprintf(path, sizeof path, "%s/truth.json", dir);
        rc = core_json_write(path, root, err);
        cJSON_Delete(root);
    }
    for (int k = 0; k < N_SUB_EXPOSURES; k++)
        samples_shape_free(&sh[k]);
    samples_shape_free(&mid);
    free(img);
    free(centroids);
    free(visible);
    free(rest_px);
    samples_scene_destroy(scene);
    return rc;
}
