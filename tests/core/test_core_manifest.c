/* Manifest loading: every error kind with its line, defaults, overrides and
 * unit conversion, inline vs file actuator, relative paths. The references
 * are the spec tables (model-equations.md) and the line numbers of the YAML
 * written here. */
#include "check.h"
#include "core.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char dir[] = "/tmp/smalab-manifest-XXXXXX";

static void write_file(const char *name, const char *text)
{
    check_write_file(dir, name, text);
}

/* Loads an actuator from `text`; returns the status and keeps the message. */
static int load_actuator(const char *text, core_actuator *a, core_error *err)
{
    write_file("a.yaml", text);
    char path[512];
    snprintf(path, sizeof path, "%s/a.yaml", dir);
    core_error_clear(err);
    if (core_actuator_load(a, path, err))
        return err->status;
    return 0;
}

static int load_recording(const char *text, core_recording *r, core_error *err)
{
    write_file("recording.yaml", text);
    core_error_clear(err);
    if (core_recording_load(r, dir, err))
        return err->status;
    return 0;
}

/* The message is status 2 and says "a.yaml:LINE:" and contains `word`. */
static void check_error(const char *name, const char *file, const char *text, size_t line,
                        const char *word)
{
    core_error err;
    int status;
    if (!strcmp(file, "a.yaml")) {
        core_actuator a;
        status = load_actuator(text, &a, &err);
        if (!status)
            core_actuator_free(&a);
    } else {
        core_recording r;
        status = load_recording(text, &r, &err);
        if (!status)
            core_recording_free(&r);
    }
    char want[64];
    snprintf(want, sizeof want, "%s:%zu:", file, line);
    char label[1400];
    snprintf(label, sizeof label, "%s: status 2", name);
    check_true(label, status == CORE_EXIT_USAGE);
    snprintf(label, sizeof label, "%s: '%s' names %s and '%s'", name, err.message, want, word);
    check_true(label, strstr(err.message, want) && strstr(err.message, word));
}

static void test_actuator_defaults(void)
{
    core_actuator a;
    core_error err;
    check_true("minimal unimorph loads", load_actuator("type: unimorph\n", &a, &err) == 0);
    check_near("E_A default (Table 3.1)", a.sma.E_A_Pa, 80.9e9, 1);
    check_near("C_As follows C_A", a.sma.C_As_Pa_per_C, 6.6e6, 1e-6);
    check_near("beam length default", a.length_m, 0.100, 1e-12);
    check_near("offset default", a.offset_m, 0.675e-3, 1e-15);
    check_near("11 markers by default", (double)a.n_markers, 11, 0);
    check_near("last marker at the tip", a.markers_mm[10], 100, 1e-12);
    check_true("source path kept", strstr(a.source_path, "a.yaml") != NULL);
    core_actuator_free(&a);

    check_true("linear loads", load_actuator("type: linear\nwire_length_mm: 300\n", &a, &err) == 0);
    check_near("linear wire length", a.wire_length_m, 0.300, 1e-12);
    check_near("linear end marker follows the wire", a.markers_mm[1], 300, 1e-12);
    check_near("linear bias mass default", a.bias_mass_kg, 0.057, 1e-12);
    core_actuator_free(&a);

    check_true("short beam loads", load_actuator("type: unimorph\nbeam: {length_mm: 45}\n", &a,
                                                 &err) == 0);
    check_near("markers every 10 mm up to 45 mm", (double)a.n_markers, 5, 0);
    core_actuator_free(&a);
}

static void test_actuator_overrides(void)
{
    const char *text = "type: unimorph\n"
                       "sma:\n"
                       "  diameter_mm: 0.15\n"
                       "  wires: 3\n"
                       "  E_A_GPa: 75\n"
                       "  C_A_MPa_per_C: 7\n"
                       "  rho_eA0_uOhm_cm: 80\n"
                       "  alpha_eM_uOhm_cm_per_C: 0.2\n"
                       "  poisson: 0.3\n"
                       "  A_s_C: 60\n"
                       "beam: {length_mm: 80, width_mm: 10, thickness_mm: 0.2, modulus_GPa: 190,\n"
                       "       shear_modulus_GPa: 75, density_kg_m3: 7900, damping_bend: 2e-5,\n"
                       "       profile_mm: [[0, 10, 0.2], [80, 5, 0.1]]}\n"
                       "offset_mm: 1.0\n"
                       "markers_mm: [0, 40, 80]\n"
                       "taps_mm: [0, 80]\n"
                       "payload_kg: 0.002\n"
                       "gravity: true\n";
    core_actuator a;
    core_error err;
    int rc = load_actuator(text, &a, &err);
    check_true("override file loads", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    check_near("diameter mm -> m", a.sma.diameter_m, 0.15e-3, 1e-15);
    check_near("wires", a.sma.wires, 3, 0);
    check_near("E_A GPa -> Pa", a.sma.E_A_Pa, 75e9, 1);
    check_near("C_A MPa/C -> Pa/C", a.sma.C_A_Pa_per_C, 7e6, 1e-6);
    check_near("C_As follows an overridden C_A", a.sma.C_As_Pa_per_C, 7e6, 1e-6);
    check_near("rho_eA0 uOhm cm -> Ohm m", a.sma.rho_eA0_Ohm_m, 80e-8, 1e-18);
    check_near("alpha_eM uOhm cm/C -> Ohm m/C", a.sma.alpha_eM_Ohm_m_per_C, 0.2e-8, 1e-20);
    check_near("poisson", a.sma.nu_P, 0.3, 0);
    check_near("A_s", a.sma.A_s_C, 60, 0);
    check_near("E_M untouched", a.sma.E_M_Pa, 44.6e9, 1);
    check_near("beam length", a.length_m, 0.080, 1e-12);
    check_near("beam width", a.width_m, 0.010, 1e-12);
    check_near("beam thickness", a.thickness_m, 0.2e-3, 1e-15);
    check_near("beam modulus", a.modulus_Pa, 190e9, 1);
    check_near("beam shear modulus", a.shear_modulus_Pa, 75e9, 1);
    check_near("beam density", a.density_kg_m3, 7900, 0);
    check_near("beam damping", a.damping_bend_Nm2s, 2e-5, 1e-18);
    check_near("profile rows", (double)a.n_profile, 2, 0);
    check_near("profile s (m)", a.profile[1].s_m, 0.080, 1e-12);
    check_near("profile width (m)", a.profile[1].width_m, 0.005, 1e-12);
    check_near("offset", a.offset_m, 1e-3, 1e-15);
    check_near("markers", (double)a.n_markers, 3, 0);
    check_near("taps", a.taps_mm[1], 80, 0);
    check_near("payload", a.payload_kg, 0.002, 1e-15);
    check_true("gravity", a.gravity == 1);
    core_actuator_free(&a);

    rc = load_actuator("type: series\noffset_mm: 0.8\n"
                       "segments: [{length_mm: 50, offset_mm: 1.0, side: +1}, {length_mm: 30, side: -1}]\n",
                       &a, &err);
    check_true("series loads", rc == 0);
    if (rc)
        return;
    check_near("series length is the sum", a.length_m, 0.080, 1e-12);
    check_near("segment 1 offset", a.segments[0].offset_m, 1e-3, 1e-15);
    check_near("segment 2 offset defaults to offset_mm", a.segments[1].offset_m, 0.8e-3, 1e-15);
    check_near("segment 2 side", a.segments[1].side, -1, 0);
    check_near("series markers every 10 mm", (double)a.n_markers, 9, 0);
    core_actuator_free(&a);
}

static void test_actuator_errors(void)
{
    check_error("unknown key", "a.yaml", "type: unimorph\n\nofset_mm: 1\n", 3, "ofset_mm");
    check_error("unknown sma key", "a.yaml", "type: unimorph\nsma:\n  E_X_GPa: 1\n", 3, "sma.E_X_GPa");
    check_error("string for number", "a.yaml", "type: unimorph\nbeam:\n  length_mm: long\n", 3,
                "positive number");
    check_error("negative length", "a.yaml", "type: unimorph\nbeam: {width_mm: -2}\n", 2,
                "beam.width_mm");
    check_error("list for number", "a.yaml", "type: linear\nbias_mass_kg: [1]\n", 2, "bias_mass_kg");
    check_error("missing type", "a.yaml", "offset_mm: 1\n", 1, "type");
    check_error("bad type", "a.yaml", "# comment\ntype: bimorph\n", 2, "bimorph");
    check_error("bad bool", "a.yaml", "type: unimorph\ngravity: maybe\n", 2, "true or false");
    check_error("bad wires", "a.yaml", "type: unimorph\nsma: {wires: 1.5}\n", 2, "sma.wires");
    check_error("markers decreasing", "a.yaml", "type: unimorph\nmarkers_mm:\n  - 0\n  - 20\n  - 10\n",
                5, "found 10 after 20");
    check_error("marker past the tip", "a.yaml", "type: unimorph\nmarkers_mm: [0, 120]\n", 2,
                "beyond");
    check_error("duplicate key", "a.yaml", "type: unimorph\noffset_mm: 1\noffset_mm: 2\n", 3, "twice");
    check_error("series without segments", "a.yaml", "type: series\n", 1, "segments");
    check_error("segment side", "a.yaml", "type: series\nsegments:\n  - {length_mm: 5, side: 2}\n", 3,
                "side");
    check_error("profile row", "a.yaml", "type: unimorph\nbeam:\n  profile_mm:\n    - [0, 1, 1]\n    - [5, 1]\n",
                5, "profile_mm");
    check_error("yaml syntax", "a.yaml", "type: unimorph\nbeam: {length_mm: 1\n", 3, "syntax");
    check_error("prestrain fraction", "a.yaml", "type: unimorph\nsma: {prestrain: 4.25}\n", 2,
                "prestrain");
    /* Implausible values are refused where they are written (issue 19 #10). */
    check_error("diameter 1e-9 mm", "a.yaml", "type: unimorph\nsma: {diameter_mm: 1e-9}\n", 2,
                "sma.diameter_mm: 1e-09 is not plausible: expected 0.01 to 5");
    check_error("payload 1e6 kg", "a.yaml", "type: unimorph\n\npayload_kg: 1e6\n", 3,
                "payload_kg: 1e+06 is not plausible");
    check_error("beam 100 m thick", "a.yaml", "type: unimorph\nbeam:\n  thickness_mm: 1e5\n", 3,
                "beam.thickness_mm");
    char holders[512] = "type: unimorph\nbeam: {length_mm: 100}\nholders_mm: [1";
    for (int i = 2; i <= 65; i++)
        snprintf(holders + strlen(holders), sizeof holders - strlen(holders), ", %d", i);
    strcat(holders, "]\n");
    check_error("65 holders", "a.yaml", holders, 3, "65 holders; the models hold at most 64");
    /* 5 kg on one 0.1 mm wire: 5 * 9.81 / (pi/4 * (1e-4 m)^2) = 6245.4 MPa. */
    check_error("wire stress", "a.yaml", "type: linear\nsma: {wires: 1}\nbias_mass_kg: 5\n", 3,
                "to 6245 MPa");
    core_actuator ok;
    core_error err;
    /* 1.2 kg: 1499 MPa, just under the 1500 MPa limit. */
    int status = load_actuator("type: linear\nsma: {wires: 1}\nbias_mass_kg: 1.2\n", &ok, &err);
    check_true("1.2 kg on one 0.1 mm wire is accepted", status == 0);
    if (status == 0)
        core_actuator_free(&ok);
}

static void test_recording(void)
{
    write_file("act.yaml", "type: unimorph\noffset_mm: 0.5\n");
    const char *text = "name: step-01\n"
                       "video: slomo.mov\n"
                       "power_log: logs/default.dlog\n"
                       "channels:\n"
                       "  current: 1\n"
                       "  voltages: {tap1: 2, tap2: \"Volt avg 3\"}\n"
                       "sync:\n"
                       "  led: {x: 12, y: 30, w: 10, h: 8}\n"
                       "  log_zero: 1.5\n"
                       "calibration:\n"
                       "  apriltag: {family: tag36h11, id: 3, size_mm: 20.0}\n"
                       "  mm_per_px: 0.0852\n"
                       "  rest_frames: [4, 40]\n"
                       "ambient_C: 23\n"
                       "sensing_model: /abs/model.json\n"
                       "group: pulse-train\n"
                       "actuator: act.yaml\n";
    core_recording r;
    core_error err;
    int rc = load_recording(text, &r, &err);
    check_true("recording loads", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    char want[512];
    check_true("name", !strcmp(r.name, "step-01"));
    snprintf(want, sizeof want, "%s/slomo.mov", dir);
    check_true("video relative to the manifest", !strcmp(r.video_path, want));
    snprintf(want, sizeof want, "%s/logs/default.dlog", dir);
    check_true("power log relative to the manifest", !strcmp(r.power_log_path, want));
    check_true("absolute path kept", !strcmp(r.sensing_model_path, "/abs/model.json"));
    check_true("group as declared", !strcmp(r.group, "pulse-train"));
    check_true("dir", !strcmp(r.dir, dir));
    check_near("current output", r.current.output, 1, 0);
    check_near("2 voltages", (double)r.n_voltages, 2, 0);
    check_true("tap1 is output 2", !strcmp(r.voltages[0].label, "tap1") && r.voltages[0].ref.output == 2);
    check_true("tap2 is a column", !strcmp(r.voltages[1].ref.name, "Volt avg 3") &&
                                       r.voltages[1].ref.output == 0);
    check_true("led box", r.led_mode == CORE_LED_BOX && r.led_box[0] == 12 && r.led_box[1] == 30 &&
                              r.led_box[2] == 10 && r.led_box[3] == 8);
    check_true("log zero seconds", r.log_zero_mode == CORE_LOG_ZERO_SECONDS);
    check_near("log zero", r.log_zero_s, 1.5, 0);
    check_true("tag", !strcmp(r.tag_family, "tag36h11") && r.tag_id == 3);
    check_near("tag size", r.tag_size_mm, 20, 0);
    check_near("mm/px", r.mm_per_px, 0.0852, 0);
    check_true("rest frames", r.has_rest_frames && r.rest_frames[0] == 4 && r.rest_frames[1] == 40);
    check_near("ambient", r.ambient_C, 23, 0);
    check_near("actuator from file", r.actuator.offset_m, 0.5e-3, 1e-15);
    snprintf(want, sizeof want, "%s/act.yaml", dir);
    check_true("actuator source", !strcmp(r.actuator.source_path, want));
    core_recording_free(&r);

    rc = load_recording("video: frames/%05d.tif\ncapture_fps: 500\nsync: {led: auto, log_zero: trigger}\n"
                        "actuator:\n  type: linear\n  bias_mass_kg: 0.1\n",
                        &r, &err);
    check_true("inline actuator loads", rc == 0);
    if (rc) {
        printf("  %s\n", err.message);
        return;
    }
    check_near("inline bias mass", r.actuator.bias_mass_kg, 0.1, 1e-15);
    check_true("inline actuator type", r.actuator.type == CORE_ACTUATOR_LINEAR);
    check_near("capture fps", r.capture_fps, 500, 0);
    check_true("led auto, trigger", r.led_mode == CORE_LED_AUTO && r.log_zero_mode == CORE_LOG_ZERO_TRIGGER);
    check_near("ambient default", r.ambient_C, 21, 0);
    check_true("current defaults to output 1", r.current.output == 1 && !r.current.name[0]);
    check_true("name defaults to the folder", !strcmp(r.name, strrchr(dir, '/') + 1));
    core_recording_free(&r);

    char cwd[4096];
    core_error_clear(&err);
    rc = getcwd(cwd, sizeof cwd) && chdir(dir) == 0 ? core_recording_load(&r, ".", &err) : -1;
    check_true("'.' loads, names the folder, keeps paths relative",
               rc == 0 && !strcmp(r.name, strrchr(dir, '/') + 1) &&
                   !strcmp(r.video_path, "./frames/%05d.tif"));
    if (rc == 0)
        core_recording_free(&r);
    if (chdir(cwd) != 0)
        return;
}

static void test_recording_errors(void)
{
    check_error("missing video", "recording.yaml", "name: x\nactuator: act.yaml\n", 1, "'video'");
    check_error("missing actuator", "recording.yaml", "video: v.mov\n", 1, "'actuator'");
    check_error("ambient 1e300", "recording.yaml", "video: v.mov\nactuator: act.yaml\nambient_C: 1e300\n",
                3, "ambient_C: 1e+300 °C is not plausible: expected -60 to 150");
    check_error("image sequence needs fps", "recording.yaml", "actuator: act.yaml\nvideo: f/%04d.png\n",
                2, "capture_fps");
    check_error("unknown key", "recording.yaml", "video: v.mov\nactuator: act.yaml\nfps: 3\n", 3, "'fps'");
    check_error("bad fps", "recording.yaml", "video: v.mov\ncapture_fps: fast\nactuator: act.yaml\n", 2,
                "capture_fps");
    check_error("bad output", "recording.yaml", "video: v.mov\nchannels:\n  current: 7\nactuator: act.yaml\n",
                3, "1-4");
    check_error("bad led", "recording.yaml", "video: v.mov\nsync:\n  led: left\nactuator: act.yaml\n", 3,
                "sync.led");
    check_error("led box incomplete", "recording.yaml",
                "video: v.mov\nsync:\n  led: {x: 1, y: 2, w: 3}\nactuator: act.yaml\n", 3, "x, y, w, h");
    check_error("bad log zero", "recording.yaml", "video: v.mov\nsync: {log_zero: soon}\nactuator: act.yaml\n",
                2, "log_zero");
    check_error("tag without size", "recording.yaml",
                "video: v.mov\ncalibration:\n  apriltag: {id: 1}\nactuator: act.yaml\n", 3, "size_mm");
    check_error("rest frames reversed", "recording.yaml",
                "video: v.mov\ncalibration:\n  rest_frames: [9, 2]\nactuator: act.yaml\n", 3,
                "FIRST <= LAST");
    check_error("rest frames not whole", "recording.yaml",
                "video: v.mov\ncalibration: {rest_frames: [1.5, 3]}\nactuator: act.yaml\n", 2,
                "rest_frames");
    check_error("actuator file missing", "recording.yaml", "video: v.mov\n\nactuator: none.yaml\n", 3,
                "not found");
    check_error("error inside inline actuator", "recording.yaml",
                "video: v.mov\nactuator:\n  type: unimorph\n  beam: {length_mm: -1}\n", 4, "length_mm");
    write_file("bad_act.yaml", "type: unimorph\nmarkers_mm: 5\n");
    check_error("error inside actuator file", "bad_act.yaml", "video: v.mov\nactuator: bad_act.yaml\n", 2,
                "markers_mm");
    check_error("not a mapping", "recording.yaml", "- a\n- b\n", 1, "mapping");

    core_recording r;
    core_error err;
    core_error_clear(&err);
    check_true("missing folder is status 2",
               core_recording_load(&r, "/nonexistent/smalab", &err) != 0 && err.status == 2);
}

/* Resource bounds before libyaml builds a document (issue 19 item 9): a
 * 100k-level nesting, a file over 1 MiB and /dev/zero are refused with the limit. */
static void test_bounds(void)
{
    size_t depth = 100000;
    char *deep = malloc(2 * depth + 32);
    strcpy(deep, "type: unimorph\nx: ");
    size_t n = strlen(deep);
    memset(deep + n, '[', depth);
    memset(deep + n + depth, ']', depth);
    strcpy(deep + n + 2 * depth, "\n");
    check_error("100k nested lists", "a.yaml", deep, 2, "at most 64");
    /* 64 levels (the root mapping and 63 lists) still parse: the next error is the key */
    n = strlen("type: unimorph\nx: ");
    memset(deep + n, '[', 63);
    memset(deep + n + 63, ']', 63);
    strcpy(deep + n + 126, "\n");
    check_error("64 levels parse", "a.yaml", deep, 2, "unknown key 'x'");
    free(deep);

    size_t big = (1 << 20) + 1;
    char *text = malloc(big + 1);
    memset(text, '#', big);
    memcpy(text, "type: unimorph\n", 15);
    text[big] = '\0';
    core_actuator a;
    core_error err;
    int status = load_actuator(text, &a, &err);
    check_true("1 MiB + 1 byte manifest refused, status 2", status == CORE_EXIT_USAGE);
    check_true("size message names the file and 1 MiB",
               strstr(err.message, "a.yaml") && strstr(err.message, "1048576 bytes (1 MiB)"));
    printf("  (message: %s)\n", err.message);
    free(text);
    core_error_clear(&err);
    check_true("/dev/zero refused, status 2",
               core_actuator_load(&a, "/dev/zero", &err) != 0 && err.status == CORE_EXIT_USAGE &&
                   strstr(err.message, "/dev/zero: not a regular file"));
}

int main(void)
{
    if (!mkdtemp(dir))
        return 1;
    test_actuator_defaults();
    test_actuator_overrides();
    test_actuator_errors();
    test_recording();
    test_recording_errors();
    test_bounds();
    const char *names[] = {"a.yaml", "act.yaml", "bad_act.yaml", "recording.yaml"};
    for (size_t i = 0; i < 4; i++) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        unlink(path);
    }
    rmdir(dir);
    return check_exit_status();
}
