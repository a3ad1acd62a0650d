/* `smalab sample NAME -o DIR`: a synthetic recording in the real formats
 * (samples/samples.h). */
#include "app.h"
#include "capture.h"
#include "core.h"
#include "samples.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void print_help(void)
{
    printf("usage: smalab sample [NAME] -o DIR [--seed N] [--log dlog|n6705-csv|14585a-csv]\n"
           "                    [--fps F] [--duration S] [--size WxH] [--shutter 1/N]\n"
           "                    [--motion model|standin] [--post-fps F2]\n"
           "                    [--crf N] [--preset P] [--as-built KEY=VALUE,...]\n"
           "Writes a synthetic recording folder as a lab has it: an H.264 .mov (container\n"
           "30 fps) with its Edgertronic .txt sidecar, a power log, recording.yaml,\n"
           "actuator.yaml, and truth.json (what the pipeline should recover; it never\n"
           "reads it). Same NAME and --seed give byte-identical files.\n"
           "Motion comes from the project's model (model_unimorph_simulate,\n"
           "model_linear_simulate); --motion standin uses the kinematic stand-in instead.\n"
           "--post-fps F2 films the last 60 %% of the video at a second rate (newer Edgertronic\n"
           "sidecar schema: Pre-trigger / Post-trigger 1 Frame Rate and Duration).\n"
           "--as-built KEY=VALUE,...: the motion and voltages come from the nominal actuator\n"
           "with these keys changed (actuator.yaml keys such as offset_mm, sma.convection_scale,\n"
           "sma.k_A0_per_C, plus fabrication_bend_deg (2.5) and ambient_C (21)); VALUE is a\n"
           "number or xF, F times the nominal (offset_mm=x1.03). actuator.yaml stays nominal;\n"
           "truth.json's as_built holds both values.\n"
           "--crf N and --preset P set x264's quality (CRF 0 lossless .. 51; 12 or lower is\n"
           "high quality) and speed preset (ultrafast .. medium .. placebo); docs/samples.md.\n"
           "--disturb LIST adds a real rig's disturbances (comma-separated): glint=S (a glint\n"
           "flickering beside the clamp marker for the first S s), probe=J (a probe hides\n"
           "marker J for the first 0.5 s; probe=J-K a wider one markers J to K), second-object\n"
           "(a marker-like disc beside the beam),\n"
           "leave-frame (the tip marker leaves the top edge), start-outside (the tip marker\n"
           "lies past the right edge at rest, in view once the beam bends), camera-lead=S (the LED starts\n"
           "S s after the camera); truth.json then says which markers are visible.\n"
           "Defaults: --seed 1 --log dlog --fps 100 --duration 12 --size 640x512 --shutter 1/500\n"
           "          --crf 23 --preset medium\n"
           "Samples:\n");
    for (const char *const *n = samples_names(); *n; n++)
        printf("  %-20s %s\n", *n, samples_describe(*n));
}

/* probe=J-K: a wider probe over markers J to K. */
static int probe_range(const char *text, samples_options *o)
{
    unsigned a, b;
    char extra;
    if (sscanf(text, "%u-%u%c", &a, &b, &extra) != 2 || b < a)
        return 0;
    o->probe_marker = a;
    o->probe_last_marker = b;
    return 1;
}

/* --disturb LIST: comma-separated glint=S, probe=J, second-object,
 * leave-frame, camera-lead=S (samples/disturb.c). */
static int parse_disturb(const char *text, samples_options *o)
{
    char buf[256];
    snprintf(buf, sizeof buf, "%s", text);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *eq = strchr(tok, '=');
        char *end = NULL;
        double v = eq ? strtod(eq + 1, &end) : 0;
        int has_number = eq && end != eq + 1 && !*end && v >= 0;
        if (eq)
            *eq = '\0';
        if (!strcmp(tok, "glint") && has_number)
            o->glint_s = v;
        else if (!strcmp(tok, "probe") && has_number && v == floor(v))
            o->probe = 1, o->probe_marker = (size_t)v;
        else if (!strcmp(tok, "probe") && eq && probe_range(eq + 1, o))
            o->probe = 1;
        else if (!strcmp(tok, "camera-lead") && has_number)
            o->camera_lead_s = v;
        else if (!strcmp(tok, "second-object") && !eq)
            o->second_object = 1;
        else if (!strcmp(tok, "leave-frame") && !eq)
            o->leave_frame = 1;
        else if (!strcmp(tok, "start-outside") && !eq)
            o->start_outside = 1;
        else
            return app_usage_error("sample",
                                   "--disturb: expected glint=S, probe=MARKER or probe=FIRST-LAST, second-object, "
                                   "leave-frame, start-outside or camera-lead=S (comma-separated), found '%s'",
                                   text);
    }
    return 0;
}

static int parse_number(const char *flag, const char *text, double *out)
{
    char *end;
    double v = strtod(text, &end);
    if (end == text || *end)
        return app_usage_error("sample", "%s: expected a number, found '%s'", flag, text);
    *out = v;
    return 0;
}

int app_cmd_sample(int argc, char **argv)
{
    if (app_wants_help(argc, argv)) {
        print_help();
        return CORE_EXIT_OK;
    }
    static const char *const own[] = {"--seed", "--log", "--fps", "--duration", "--size",
                                      "--shutter", "--motion", "--post-fps", "--crf",
                                      "--preset", "--as-built",
                                      "--disturb", NULL};
    app_args args;
    int rc = app_parse_args("sample", argc, argv, own, 1, &args);
    if (rc)
        return rc;
    if (args.n_positional > 1)
        return app_usage_error("sample", "expected at most one sample NAME, found %d",
                               args.n_positional);
    if (!args.out)
        return app_usage_error("sample", "-o DIR is required");
    const char *name = args.n_positional ? args.positional[0] : "unimorph-step";
    if (!samples_describe(name))
        return app_usage_error("sample", "unknown sample '%s' (smalab sample --help lists them)",
                               name);
    samples_options o;
    samples_options_default(&o, name);
    o.progress = 1;
    int shutter_given = 0;
    for (int i = 1; i + 1 < argc; i++) {
        const char *flag = argv[i], *value = argv[i + 1];
        if (!strcmp(flag, "--seed")) {
            char *end;
            unsigned long long s = strtoull(value, &end, 10);
            if (end == value || *end || value[0] == '-')
                return app_usage_error("sample", "--seed: expected a non-negative integer, found '%s'",
                                       value);
            o.seed = s;
        } else if (!strcmp(flag, "--log")) {
            if (samples_log_format_parse(value, &o.log))
                return app_usage_error("sample", "--log: expected dlog, n6705-csv or 14585a-csv, found '%s'",
                                       value);
        } else if (!strcmp(flag, "--fps")) {
            if ((rc = parse_number(flag, value, &o.fps)))
                return rc;
        } else if (!strcmp(flag, "--post-fps")) {
            if ((rc = parse_number(flag, value, &o.post_fps)))
                return rc;
        } else if (!strcmp(flag, "--as-built")) {
            if (strlen(value) >= sizeof o.as_built)
                return app_usage_error("sample", "--as-built: longer than %zu characters",
                                       sizeof o.as_built - 1);
            snprintf(o.as_built, sizeof o.as_built, "%s", value);
        } else if (!strcmp(flag, "--duration")) {
            if ((rc = parse_number(flag, value, &o.duration_s)))
                return rc;
        } else if (!strcmp(flag, "--size")) {
            if (sscanf(value, "%dx%d", &o.width, &o.height) != 2)
                return app_usage_error("sample", "--size: expected WxH such as 640x512, found '%s'",
                                       value);
        } else if (!strcmp(flag, "--crf")) {
            char *end;
            long crf = strtol(value, &end, 10);
            if (end == value || *end || crf < 0 || crf > 51)
                return app_usage_error("sample", "--crf: expected an integer from 0 to 51, found '%s'",
                                       value);
            o.crf = (int)crf;
        } else if (!strcmp(flag, "--preset")) {
            snprintf(o.preset, sizeof o.preset, "%.15s", value);
            capture_write_options wo = {o.crf, o.preset};
            core_error perr;
            core_error_clear(&perr);
            if (strlen(value) >= sizeof o.preset || capture_write_options_check(&wo, &perr))
                return app_usage_error("sample", "--preset: %s", strlen(value) >= sizeof o.preset
                                                                    ? "name too long"
                                                                    : perr.message);
        } else if (!strcmp(flag, "--motion")) {
            if (strcmp(value, "model") && strcmp(value, "standin"))
                return app_usage_error("sample", "--motion: expected model or standin, found '%s'",
                                       value);
            o.standin_motion = !strcmp(value, "standin");
        } else if (!strcmp(flag, "--disturb")) {
            if ((rc = parse_disturb(value, &o)))
                return rc;
        } else if (!strcmp(flag, "--shutter")) {
            double den = 0;
            if (strncmp(value, "1/", 2) || parse_number(flag, value + 2, &den) || !(den > 0))
                return app_usage_error("sample", "--shutter: expected 1/N such as 1/500, found '%s'",
                                       value);
            o.shutter_s = 1.0 / den;
            shutter_given = 1;
        } else {
            continue;
        }
        i++;
    }
    double max_fps = o.fps > o.post_fps ? o.fps : o.post_fps;
    if (!shutter_given && max_fps > 250) /* keep the default exposure within a frame */
        o.shutter_s = 1.0 / (double)lround(2.0 * max_fps);
    core_error err;
    core_error_clear(&err);
    if (samples_generate(&o, args.out, &err))
        return app_fail("sample", &err);
    fprintf(stderr, "smalab sample: wrote %s (%s, seed %llu)\n", args.out, name,
            (unsigned long long)o.seed);
    return CORE_EXIT_OK;
}
