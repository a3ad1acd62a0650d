/* sample.c — samples_generate: the recording folder of one synthetic
 * experiment (samples.h). The timeline, in seconds:
 *   video time  t_v: frame k is exposed over one shutter time centred on the
 *               sidecar's frame clock, capture_clock_time(k) (k/fps per segment);
 *   wave time   t_w = t_v - t_on: the waveform (and the LED) start at t_w = 0;
 *   log time    t_l = t_v + offset_s: the logger started `lead` s before the
 *               waveform, so offset_s = lead - t_on. */
#include "samples_internal.h"
#include "capture.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define N_SUB_EXPOSURES 4
#define LOG_TICK_S 20.48e-6 /* Keysight sample-interval quantum */
#define LEAD_RESISTANCE_OHM 0.35
#define MOTION_DT_S 1e-3

typedef struct sample_def {
    const char *name;
    int linear;
    int wave_kind; /* 0 step, 1 sine, 2 trapezoid */
    const char *description;
} sample_def;

static const sample_def SAMPLES[] = {
    {"unimorph-step", 0, 0, "100 mm steel unimorph, 198 mA step (the default)"},
    {"unimorph-sine", 0, 1, "100 mm steel unimorph, one 38-198 mA sine cycle"},
    {"unimorph-trapezoid", 0, 2, "100 mm steel unimorph, 38-198 mA trapezoid"},
    {"linear-step", 1, 0, "272 mm vertical wire lifting 57 g, 198 mA step"},
    {"linear-sine", 1, 1, "272 mm vertical wire lifting 57 g, one sine cycle"},
    {"linear-trapezoid", 1, 2, "272 mm vertical wire lifting 57 g, trapezoid"},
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

static const sample_def *find_sample(const char *name)
{
    for (size_t i = 0; i < N_SAMPLES; i++)
        if (!strcmp(SAMPLES[i].name, name))
            return &SAMPLES[i];
    return NULL;
}

const char *samples_describe(const char *name)
{
    const sample_def *d = find_sample(name);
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

/* Everything about one generation that the writers share. */
typedef struct plan {
    const sample_def *def;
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
} plan;

/* The Edgertronic sidecar: one `Frame Rate:` (older firmware) or, with a
 * second rate, the Pre-trigger / Post-trigger 1 rates with their durations
 * (newer firmware). Sets p->n_frames. */
static int make_sidecar(plan *p, core_error *err)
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

static int write_sidecar(const plan *p, const char *dir, core_error *err)
{
    char video[4200], path[4300];
    snprintf(video, sizeof video, "%s/%s", dir, p->video_name);
    capture_sidecar_path(video, path, sizeof path);
    return capture_sidecar_write(&p->sidecar, path, err);
}

/* --- The plan: geometry, timeline, waveform ------------------------------ */

static int make_plan(plan *p, const samples_options *o, core_error *err)
{
    memset(p, 0, sizeof *p);
    p->o = *o;
    p->def = find_sample(o->name);
    if (!p->def)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "sample '%s': unknown; expected one of unimorph-step, "
                              "unimorph-sine, unimorph-trapezoid, linear-step, linear-sine, "
                              "linear-trapezoid",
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
    w->peak_A = 0.198;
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
        (o->leave_frame && linear) || (o->probe && o->probe_marker >= p->act.n_markers))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "expected --camera-lead 0..duration - 0.5 s, --glint >= 0 s, "
                              "--probe 0..%zu and --leave-frame for unimorph samples only",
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
        c->geom.mm_per_px = 0.2 / scale;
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
        double theta_max = 80.0 * M_PI / 180;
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

static void free_plan(plan *p)
{
    samples_traj_free(&p->traj);
    capture_sidecar_free(&p->sidecar);
    core_actuator_free(&p->act);
    core_actuator_free(&p->built);
}

/* --- The actuator's shape at wave time t ---------------------------------- */

typedef struct shape {
    samples_traj_state st;
    double *x_mm, *y_mm; /* centre line (strip or wire) */
    size_t n, cap;
    double mass_x_mm;
} shape;

/* Catmull-Rom point between p1 and p2 at u in [0, 1]. */
static double catmull_rom(double p0, double p1, double p2, double p3, double u)
{
    return 0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u +
                  (3 * p1 - p0 - 3 * p2 + p3) * u * u * u);
}

/* The strip's centre line: from inside the clamp along x to marker 0, then
 * a Catmull-Rom curve through the markers (which lie on the beam), the
 * clamp tangent and a straight continuation as the end conditions. */
static void centre_line(const plan *p, shape *sh)
{
    const size_t m = p->act.n_markers;
    const double *mx = sh->st.mx, *my = sh->st.my;
    const double step = 0.5 * p->scene.geom.mm_per_px;
    size_t n = 0;
    sh->x_mm[n] = mx[0] - 0.8, sh->y_mm[n] = my[0], n++;
    for (size_t j = 0; j + 1 < m; j++) {
        double x0 = j > 0 ? mx[j - 1] : mx[0] - (mx[1] - mx[0]), y0 = j > 0 ? my[j - 1] : my[0];
        double x3 = j + 2 < m ? mx[j + 2] : 2 * mx[j + 1] - mx[j];
        double y3 = j + 2 < m ? my[j + 2] : 2 * my[j + 1] - my[j];
        double chord = hypot(mx[j + 1] - mx[j], my[j + 1] - my[j]);
        size_t k_max = (size_t)ceil(chord / step);
        if (k_max < 1)
            k_max = 1;
        for (size_t k = 0; k < k_max && n + 1 < sh->cap; k++) {
            double u = (double)k / (double)k_max;
            sh->x_mm[n] = catmull_rom(x0, mx[j], mx[j + 1], x3, u);
            sh->y_mm[n] = catmull_rom(y0, my[j], my[j + 1], y3, u);
            n++;
        }
    }
    sh->x_mm[n] = mx[m - 1], sh->y_mm[n] = my[m - 1], n++;
    sh->n = n;
}

static void shape_at(const plan *p, double t_w, shape *sh)
{
    samples_traj_at(&p->traj, t_w, &sh->st);
    sh->mass_x_mm = NAN;
    if (p->def->linear) {
        double l = p->built.wire_length_m * 1e3 * (1 + sh->st.strain);
        sh->n = 2;
        sh->x_mm[0] = 0, sh->y_mm[0] = 0, sh->x_mm[1] = l, sh->y_mm[1] = 0;
        sh->mass_x_mm = l + 3.0;
        return;
    }
    centre_line(p, sh);
}

static int shape_alloc(const plan *p, shape *sh)
{
    memset(sh, 0, sizeof *sh);
    double len_mm = p->act.length_m * 1e3 * 1.2 + 10;
    sh->cap = (size_t)(len_mm / (0.5 * p->scene.geom.mm_per_px)) + 4 * p->act.n_markers + 8;
    sh->x_mm = malloc(2 * sh->cap * sizeof(double));
    sh->st.mx = malloc(2 * p->act.n_markers * sizeof(double));
    if (!sh->x_mm || !sh->st.mx)
        return -1;
    sh->y_mm = sh->x_mm + sh->cap;
    sh->st.my = sh->st.mx + p->act.n_markers;
    return 0;
}

static void shape_free(shape *sh)
{
    free(sh->x_mm);
    free(sh->st.mx);
}

/* --- The power log ------------------------------------------------------- */

/* The beam's tangent angle at arc length s_mm from the marker positions:
 * 0 at the clamp, the tip angle at the tip, and between them the chord
 * through each marker's neighbours (parallel to the tangent for an arc). */
static double beam_angle_at(const plan *p, const samples_traj_state *st, double s_mm)
{
    const size_t m = p->act.n_markers;
    const double *s = p->act.markers_mm;
    double prev_s = 0, prev_a = 0;
    for (size_t j = 0; j < m; j++) {
        double a;
        if (j + 1 == m)
            a = st->tip_angle_rad;
        else if (j == 0)
            a = 0;
        else
            a = atan2(st->my[j + 1] - st->my[j - 1], st->mx[j + 1] - st->mx[j - 1]);
        if (s_mm <= s[j])
            return j == 0 ? a : prev_a + (a - prev_a) * (s_mm - prev_s) / (s[j] - prev_s);
        prev_s = s[j], prev_a = a;
    }
    return prev_a;
}

/* Wire resistances at wave time t: all runs plus leads (total) and per tap
 * segment, R = rho_e l / A_cs with rho_e from (3.14)-(3.16) at the wire's
 * (xi, T). Unimorph: the wire runs at offset h beside the beam, so a
 * segment [s_a, s_b] is (s_b - s_a) - h (theta_b - theta_a) long (the
 * offset-curve form of (2.22)); `wires` runs in series. Linear: taps are
 * material points of the wire, stretched by (1 + eps). The diameter
 * thins with the Poisson ratio. */
static void wire_resistance(const plan *p, double t_w, samples_traj_state *st, double *total_ohm,
                            double *seg_ohm)
{
    const core_sma_params *m = &p->built.sma;
    samples_traj_at(&p->traj, t_w, st);
    double rho = samples_resistivity(m, st->xi, st->temperature_C);
    const double h_mm = p->built.offset_m * 1e3;
    double runs, length_mm, strain;
    if (p->def->linear) {
        strain = st->strain;
        runs = 1;
        length_mm = p->built.wire_length_m * 1e3 * (1 + strain);
    } else {
        double L = p->built.length_m * 1e3;
        runs = m->wires;
        length_mm = L - h_mm * st->tip_angle_rad;
        strain = (1 + m->prestrain) * length_mm / L - 1; /* l0 = L / (1 + eps_pre) */
    }
    double d = m->diameter_m * (1.0 - m->nu_P * strain);
    double area = M_PI * d * d / 4;
    *total_ohm = runs * rho * length_mm * 1e-3 / area + LEAD_RESISTANCE_OHM;
    for (size_t k = 0; k + 1 < p->built.n_taps; k++) {
        double sa = p->built.taps_mm[k], sb = p->built.taps_mm[k + 1], l_mm;
        if (p->def->linear)
            l_mm = (sb - sa) * (1 + strain);
        else
            l_mm = (sb - sa) - h_mm * (beam_angle_at(p, st, sb) - beam_angle_at(p, st, sa));
        seg_ohm[k] = rho * l_mm * 1e-3 / area;
    }
}

static int write_power_log(const plan *p, const char *dir, core_error *err)
{
    samples_rng rng;
    samples_rng_seed(&rng, p->o.seed * 31 + 5);
    size_t n_seg = p->act.n_taps > 1 ? p->act.n_taps - 1 : 0;
    if (n_seg > 3)
        n_seg = 3;
    size_t n_cols = 2 + n_seg;
    samples_log_column cols[5] = {{1, 0}, {1, 1}};
    for (size_t k = 0; k < n_seg; k++)
        cols[2 + k] = (samples_log_column){(int)k + 2, 0};
    /* The logger runs from `lead` before the waveform to 1 s past the video. */
    double span = p->lead_s + (p->o.duration_s - p->t_on_s) + 1.0;
    size_t n = (size_t)(span / p->interval_s);
    double *v = malloc(n * n_cols * sizeof *v);
    double *mk = malloc(2 * p->act.n_markers * sizeof *mk);
    samples_traj_state st = {0, 0, 0, 0, 0, mk, mk ? mk + p->act.n_markers : NULL};
    if (!v || !mk) {
        free(v);
        free(mk);
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory for the log");
    }
    for (size_t i = 0; i < n; i++) {
        double t_w = (double)i * p->interval_s - p->lead_s;
        double I = samples_wave_current(&p->wave, t_w);
        double total, seg[3];
        wire_resistance(p, t_w, &st, &total, seg);
        double *row = v + i * n_cols;
        row[0] = I * total + 1e-3 * samples_rng_gauss(&rng);
        row[1] = I + 1.5e-4 * samples_rng_gauss(&rng);
        for (size_t k = 0; k < n_seg; k++)
            row[2 + k] = I * seg[k] + 5e-4 * samples_rng_gauss(&rng);
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", dir, p->log_name);
    int rc = samples_log_write(path, p->o.log, p->interval_s, n, n_cols, cols, v, err);
    free(v);
    free(mk);
    return rc;
}

/* --- Manifests and sidecar ------------------------------------------------ */

static void yaml_list(FILE *fp, const char *key, const double *v, size_t n)
{
    fprintf(fp, "%s: [", key);
    for (size_t i = 0; i < n; i++)
        fprintf(fp, "%s%g", i ? ", " : "", v[i]);
    fprintf(fp, "]\n");
}

static int write_actuator_yaml(const plan *p, const char *dir, core_error *err)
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

static int write_recording_yaml(const plan *p, const char *dir, core_error *err)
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

/* --- Video + truth ------------------------------------------------------- */

static double led_lit_fraction(const plan *p, long k)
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

static cJSON *truth_header(const plan *p, samples_scene *scene)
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
        cJSON_AddBoolToObject(d, "second_object", p->o.second_object);
        cJSON_AddBoolToObject(d, "leave_frame", p->o.leave_frame);
        cJSON_AddNumberToObject(d, "camera_lead_s", p->o.camera_lead_s);
    }
    return root;
}

/* The per-frame part of truth.json. Everything but the rendered centroids
 * is recomputed here from the frame index, so the render loop keeps no
 * allocations alive between frames. */
static cJSON *truth_frames(const plan *p, const double *centroids, const int *visible,
                           shape *mid)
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

static int write_video_and_truth(const plan *p, const char *dir, core_error *err)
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
    shape sh[N_SUB_EXPOSURES], mid;
    memset(sh, 0, sizeof sh);
    memset(&mid, 0, sizeof mid);
    const int disturbed = samples_disturb_any(&p->o);
    int *visible = disturbed ? malloc((size_t)p->n_frames * nm * sizeof(int)) : NULL;
    double *rest_px = malloc(2 * nm * sizeof(double));
    samples_rng flicker;
    samples_rng_seed(&flicker, p->o.seed * 31 + 5);
    int ok = w && img && centroids && rest_px && (!disturbed || visible) &&
             shape_alloc(p, &mid) == 0;
    if (ok) { /* the markers at rest: the pose of the first frame */
        samples_traj_at(&p->traj, capture_clock_time(&p->clock, 0) - p->t_on_s, &mid.st);
        for (size_t j = 0; j < nm; j++)
            samples_beam_to_px(&p->scene.geom, mid.st.mx[j], mid.st.my[j], &rest_px[2 * j],
                               &rest_px[2 * j + 1]);
    }
    for (int k = 0; ok && k < N_SUB_EXPOSURES; k++)
        ok = shape_alloc(p, &sh[k]) == 0;
    core_progress prog;
    if (p->o.progress)
        core_progress_start(&prog, "sample: rendering", (double)p->n_frames);
    int rc = ok ? 0 : core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start writing", path);
    for (long k = 0; !rc && k < p->n_frames; k++) {
        samples_pose poses[N_SUB_EXPOSURES];
        double t_v = capture_clock_time(&p->clock, (double)k);
        for (int i = 0; i < N_SUB_EXPOSURES; i++) {
            double t = t_v + p->shutter_s * ((i + 0.5) / N_SUB_EXPOSURES - 0.5) - p->t_on_s;
            shape_at(p, t, &sh[i]);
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
        shape_free(&sh[k]);
    shape_free(&mid);
    free(img);
    free(centroids);
    free(visible);
    free(rest_px);
    samples_scene_destroy(scene);
    return rc;
}

/* --leave-frame: the view moved down the beam's bending side so that the
 * tip marker's highest point in the video lies three radii past the top
 * edge (the clamp, the tag and the LED stay in view). */
static int place_for_leave_frame(plan *p, core_error *err)
{
    shape sh;
    if (shape_alloc(p, &sh))
        return core_error_set(err, CORE_EXIT_FAILURE, "sample: out of memory");
    const size_t tip = p->act.n_markers - 1;
    double top = INFINITY;
    for (long k = 0; k < p->n_frames; k++) {
        samples_traj_at(&p->traj, capture_clock_time(&p->clock, (double)k) - p->t_on_s, &sh.st);
        double x, y;
        samples_beam_to_px(&p->scene.geom, sh.st.mx[tip], sh.st.my[tip], &x, &y);
        top = fmin(top, y);
    }
    shape_free(&sh);
    double shift = top + 3 * p->scene.marker_radius_px;
    p->scene.geom.origin_y_px -= fmin(fmax(shift, 0), p->scene.geom.origin_y_px - 60);
    return 0;
}

int samples_generate(const samples_options *o, const char *dir, core_error *err)
{
    plan p;
    int rc = make_plan(&p, o, err);
    if (!rc && o->leave_frame)
        rc = place_for_leave_frame(&p, err);
    if (!rc)
        rc = core_mkdir_p(dir, err);
    if (!rc)
        rc = write_actuator_yaml(&p, dir, err);
    if (!rc)
        rc = write_recording_yaml(&p, dir, err);
    if (!rc)
        rc = write_sidecar(&p, dir, err);
    if (!rc)
        rc = write_power_log(&p, dir, err);
    if (!rc)
        rc = write_video_and_truth(&p, dir, err);
    free_plan(&p);
    return rc;
}
