/* recording_manifest.c — recording.yaml (interfaces.md §1): video, power log, channels, sync,
 * calibration.
 * Units are converted to SI here (mm → m, GPa/MPa → Pa, μΩ·cm → Ω·m), once. */
#include "manifest_internal.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define COUNT(a) (sizeof(a) / sizeof((a)[0]))

/* ------------------------------------------------------------------------ */
/* Recording                                                                */
/* ------------------------------------------------------------------------ */

typedef struct recording_parse {
    core_recording *r;
    yaml_node_t *video, *actuator, *capture_fps;
} recording_parse;

/* An output number 1-4 or a column name. */
static int get_channel(manifest_doc *d, yaml_node_t *n, const char *key, core_channel_ref *ref)
{
    const char *text = manifest_scalar_text(n);
    char *end = NULL;
    long v = text ? strtol(text, &end, 10) : 0;
    memset(ref, 0, sizeof *ref);
    if (text && end != text && *end == '\0') {
        if (v < 1 || v > 4)
            return manifest_fail(
                d, n, "%s: expected a logger output 1-4 or a column name, found %ld", key, v);
        ref->output = (int)v;
        return 0;
    }
    return manifest_get_text(d, n, key, ref->name, sizeof ref->name);
}

static int voltage_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                        yaml_node_t *v)
{
    core_recording *r = user;
    if (r->n_voltages >= COUNT(r->voltages))
        return manifest_fail(d, k, "channels.voltages: more than %zu voltages", COUNT(r->voltages));
    core_named_channel *c = &r->voltages[r->n_voltages];
    if (strlen(key) >= sizeof c->label)
        return manifest_fail(d, k, "channels.voltages: name '%s' longer than %zu characters", key,
                             sizeof c->label - 1);
    snprintf(c->label, sizeof c->label, "%s", key);
    if (get_channel(d, v, "channels.voltages", &c->ref))
        return -1;
    r->n_voltages++;
    return 0;
}

static int channels_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                         yaml_node_t *v)
{
    core_recording *r = user;
    if (!strcmp(key, "current"))
        return get_channel(d, v, "channels.current", &r->current);
    if (!strcmp(key, "voltages"))
        return manifest_each_pair(d, v, "channels.voltages", voltage_pair, r);
    return manifest_fail(d, k, "unknown key 'channels.%s' (expected one of: current, voltages)",
                         key);
}

static int led_box_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                        yaml_node_t *v)
{
    static const char *const names[] = {"x", "y", "w", "h"};
    int *box = user;
    for (int i = 0; i < 4; i++) {
        if (strcmp(key, names[i]))
            continue;
        long x;
        char full[32];
        snprintf(full, sizeof full, "sync.led.%s", key);
        if (manifest_get_int(d, v, full, i < 2 ? 0 : 1, 1000000, &x))
            return -1;
        box[i] = (int)x;
        box[4] |= 1 << i;
        return 0;
    }
    return manifest_fail(d, k, "unknown key 'sync.led.%s' (expected one of: x, y, w, h)", key);
}

static int sync_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k, yaml_node_t *v)
{
    core_recording *r = user;
    const char *text = manifest_scalar_text(v);
    if (!strcmp(key, "led")) {
        if (text && !strcmp(text, "auto")) {
            r->led_mode = CORE_LED_AUTO;
            return 0;
        }
        if (v->type != YAML_MAPPING_NODE)
            return manifest_fail(d, v, "sync.led: expected auto or a pixel box {x, y, w, h}");
        int box[5] = {0, 0, 0, 0, 0}; /* box[4]: bit mask of the keys seen */
        if (manifest_each_pair(d, v, "sync.led", led_box_pair, box))
            return -1;
        if (box[4] != 15)
            return manifest_fail(d, v, "sync.led: a pixel box needs all of x, y, w, h");
        memcpy(r->led_box, box, sizeof r->led_box);
        r->led_mode = CORE_LED_BOX;
        return 0;
    }
    if (!strcmp(key, "log_zero")) {
        if (text && !strcmp(text, "waveform")) {
            r->log_zero_mode = CORE_LOG_ZERO_WAVEFORM;
            return 0;
        }
        if (text && !strcmp(text, "trigger")) {
            r->log_zero_mode = CORE_LOG_ZERO_TRIGGER;
            return 0;
        }
        if (!text || core_parse_double(text, &r->log_zero_s))
            return manifest_fail(
                d, v,
                "sync.log_zero: expected waveform, trigger or a number of seconds, "
                "found %s%s%s",
                text ? "'" : manifest_node_kind(v), text ? text : "", text ? "'" : "");
        r->log_zero_mode = CORE_LOG_ZERO_SECONDS;
        return 0;
    }
    return manifest_fail(d, k, "unknown key 'sync.%s' (expected one of: led, log_zero)", key);
}

static int apriltag_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                         yaml_node_t *v)
{
    core_recording *r = user;
    if (!strcmp(key, "family"))
        return manifest_get_text(d, v, "calibration.apriltag.family", r->tag_family,
                                 sizeof r->tag_family);
    if (!strcmp(key, "id")) {
        long id;
        if (manifest_get_int(d, v, "calibration.apriltag.id", 0, 100000, &id))
            return -1;
        r->tag_id = (int)id;
        return 0;
    }
    if (!strcmp(key, "size_mm"))
        return manifest_get_number(d, v, "calibration.apriltag.size_mm", POSITIVE, &r->tag_size_mm);
    return manifest_fail(
        d, k, "unknown key 'calibration.apriltag.%s' (expected one of: family, id, size_mm)", key);
}

/* calibration.rest_frames: [FIRST, LAST], the frames known to be at rest. */
static int rest_frames(manifest_doc *d, yaml_node_t *v, core_recording *r)
{
    double *f = NULL;
    size_t n = 0;
    if (manifest_get_number_list(d, v, "calibration.rest_frames", NONNEG, 0, &f, &n))
        return -1;
    int ok = n == 2 && f[0] == floor(f[0]) && f[1] == floor(f[1]) && f[0] <= f[1];
    if (ok) {
        r->has_rest_frames = 1;
        r->rest_frames[0] = (long)f[0];
        r->rest_frames[1] = (long)f[1];
    }
    free(f);
    return ok ? 0
              : manifest_fail(d, v,
                              "calibration.rest_frames: expected [FIRST, LAST], two frame "
                              "indices with FIRST <= LAST");
}

static int calibration_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                            yaml_node_t *v)
{
    core_recording *r = user;
    if (!strcmp(key, "mm_per_px"))
        return manifest_get_number(d, v, "calibration.mm_per_px", POSITIVE, &r->mm_per_px);
    if (!strcmp(key, "apriltag")) {
        snprintf(r->tag_family, sizeof r->tag_family, "tag36h11");
        r->tag_size_mm = 0;
        if (manifest_each_pair(d, v, "calibration.apriltag", apriltag_pair, r))
            return -1;
        if (!(r->tag_size_mm > 0))
            return manifest_fail(d, v,
                                 "calibration.apriltag: missing required key 'size_mm' (the tag's "
                                 "black square edge, mm)");
        return 0;
    }
    if (!strcmp(key, "rest_frames"))
        return rest_frames(d, v, r);
    return manifest_fail(
        d, k, "unknown key 'calibration.%s' (expected one of: apriltag, mm_per_px, rest_frames)",
        key);
}

static int recording_pair(manifest_doc *d, void *user, const char *key, yaml_node_t *k,
                          yaml_node_t *v)
{
    recording_parse *p = user;
    core_recording *r = p->r;
    if (!strcmp(key, "name"))
        return manifest_get_text(d, v, "name", r->name, sizeof r->name);
    if (!strcmp(key, "video"))
        return p->video = v,
               manifest_get_path(d, v, "video", r->dir, r->video_path, sizeof r->video_path);
    if (!strcmp(key, "capture_fps"))
        return p->capture_fps = v,
               manifest_get_number(d, v, "capture_fps", POSITIVE, &r->capture_fps);
    if (!strcmp(key, "power_log"))
        return manifest_get_path(d, v, "power_log", r->dir, r->power_log_path,
                                 sizeof r->power_log_path);
    if (!strcmp(key, "sensing_model"))
        return manifest_get_path(d, v, "sensing_model", r->dir, r->sensing_model_path,
                                 sizeof r->sensing_model_path);
    if (!strcmp(key, "ambient_C")) {
        if (manifest_get_number(d, v, "ambient_C", ANY, &r->ambient_C))
            return -1;
        /* The convection laws and the material tables hold for air near a lab's room. */
        if (!(r->ambient_C >= -60 && r->ambient_C <= 150))
            return manifest_fail(d, v, "ambient_C: %g °C is not plausible: expected -60 to 150 "
                                 "°C (the room around the actuator; docs/manifest.md)",
                                 r->ambient_C);
        return 0;
    }
    if (!strcmp(key, "group"))
        return manifest_get_text(d, v, "group", r->group, sizeof r->group);
    if (!strcmp(key, "channels"))
        return manifest_each_pair(d, v, "channels", channels_pair, r);
    if (!strcmp(key, "sync"))
        return manifest_each_pair(d, v, "sync", sync_pair, r);
    if (!strcmp(key, "calibration"))
        return manifest_each_pair(d, v, "calibration", calibration_pair, r);
    if (!strcmp(key, "actuator"))
        return p->actuator = v, 0; /* loaded once the whole manifest is read */
    return manifest_fail(d, k,
                         "unknown key '%s' (expected one of: name, video, capture_fps, power_log, "
                         "channels, sync, calibration, ambient_C, actuator, sensing_model, group)",
                         key);
}

/* The actuator: a file name (relative to the manifest) or an inline mapping. */
static int recording_actuator(manifest_doc *d, recording_parse *p)
{
    core_recording *r = p->r;
    if (p->actuator->type == YAML_MAPPING_NODE) {
        if (manifest_actuator_parse_map(d, p->actuator, &r->actuator))
            return -1;
        snprintf(r->actuator.source_path, sizeof r->actuator.source_path, "%s", r->manifest_path);
        return 0;
    }
    char path[4096];
    if (p->actuator->type != YAML_SCALAR_NODE)
        return manifest_fail(d, p->actuator, "actuator: expected a file name or an inline mapping");
    if (manifest_get_path(d, p->actuator, "actuator", r->dir, path, sizeof path))
        return -1;
    struct stat st;
    if (stat(path, &st) != 0)
        return manifest_fail(d, p->actuator, "actuator: file '%s' not found", path);
    return core_actuator_load(&r->actuator, path, d->err);
}

/* Splits `path` into the manifest file and its folder. */
static int recording_locate(core_recording *r, const char *path, core_error *err)
{
    struct stat st;
    int is_dir = stat(path, &st) == 0 && S_ISDIR(st.st_mode);
    size_t len = strlen(path);
    while (len > 1 && path[len - 1] == '/')
        len--;
    int n = is_dir ? snprintf(r->manifest_path, sizeof r->manifest_path, "%.*s/recording.yaml",
                              (int)len, path)
                   : snprintf(r->manifest_path, sizeof r->manifest_path, "%s", path);
    if (n < 0 || (size_t)n >= sizeof r->manifest_path)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: path too long", path);
    if (!is_dir && stat(path, &st) != 0)
        return core_error_set(err, CORE_EXIT_USAGE, "%s: no such recording folder or manifest",
                              path);
    snprintf(r->dir, sizeof r->dir, "%s", r->manifest_path);
    char *slash = strrchr(r->dir, '/');
    if (!slash)
        snprintf(r->dir, sizeof r->dir, ".");
    else if (slash == r->dir)
        r->dir[1] = '\0';
    else
        *slash = '\0';
    return 0;
}

/* The folder's own name, the default recording name ("." resolved). */
static void default_name(core_recording *r)
{
    char abs[4096];
    const char *dir = realpath(r->dir, abs) ? abs : r->dir;
    const char *base = strrchr(dir, '/');
    base = base && base[1] ? base + 1 : dir;
    snprintf(r->name, sizeof r->name, "%.*s", (int)sizeof r->name - 1, base);
}

void manifest_recording_defaults(core_recording *r)
{
    memset(r, 0, sizeof *r);
    r->ambient_C = 21.0;
    r->led_mode = CORE_LED_AUTO;
    r->log_zero_mode = CORE_LOG_ZERO_WAVEFORM;
    r->current.output = 1; /* the logger's first output, as on the seed's bench */
}

int manifest_recording_parse(manifest_doc *d, core_recording *r)
{
    yaml_node_t *root = yaml_document_get_root_node(&d->yaml);
    recording_parse p = {r, NULL, NULL, NULL};
    int rc = manifest_each_pair(d, root, "recording", recording_pair, &p);
    if (rc == 0 && !p.video)
        rc = manifest_fail(d, root,
                           "missing required key 'video' (the video file or an image-sequence "
                           "pattern such as frames/%%05d.tif)");
    if (rc == 0 && strchr(r->video_path, '%') && !p.capture_fps)
        rc = manifest_fail(d, p.video,
                           "video: an image sequence has no sidecar; capture_fps is required");
    if (rc == 0 && !p.actuator)
        rc = manifest_fail(d, root,
                           "missing required key 'actuator' (a file such as actuator.yaml, or an "
                           "inline mapping)");
    if (rc == 0)
        rc = recording_actuator(d, &p);
    yaml_document_delete(&d->yaml);
    return rc;
}

int core_recording_load(core_recording *r, const char *path, core_error *err)
{
    manifest_recording_defaults(r);
    if (recording_locate(r, path, err))
        return -1;
    default_name(r);
    manifest_doc d;
    if (manifest_doc_open(&d, r->manifest_path, err))
        return -1;
    return manifest_recording_parse(&d, r);
}

void core_recording_free(core_recording *r)
{
    core_actuator_free(&r->actuator);
}
