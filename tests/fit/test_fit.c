/* test_fit.c — smalab fit (fit/fit.h).
 *   units:    the fitted actuator.yaml (its text kept, keys replaced or
 *             added) read back by the loader; -p parsing and its refusals.
 *   as_built: samples rendered `--as-built` (offset x1.03, convection x0.95,
 *             a -3° fabrication bend), fitted on sine + trapezoid, step held
 *             out; the truth is truth.json's as_built. Then `run --actuator`
 *             with the fitted file scores the step as the fit did.
 *   nominal:  nominal samples fitted: the nominal values lie in the intervals.
 *   linear:   the linear rig as built, fitted to the tracked strain; the
 *             held-out step's strain RMSE against the nominal one. */
#include "check.h"
#include "core.h"
#include "fit.h"

#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char root[256];

/* --- units ---------------------------------------------------------------- */

static void test_units(void)
{
    check_write_file(root, "a.yaml",
                     "# the lab's file\n"
                     "type: unimorph\n"
                     "sma: {diameter_mm: 0.1, prestrain: 0.0425}  # flow map\n"
                     "beam:\n"
                     "  length_mm: 100   # strip\n"
                     "  thickness_mm: 0.102\n"
                     "offset_mm: 0.675\n"
                     "markers_mm: [0, 50, 100]\n");
    char src[512], dst[512];
    snprintf(src, sizeof src, "%s/a.yaml", root);
    snprintf(dst, sizeof dst, "%s/b.yaml", root);
    const char *keys[] = {"offset_mm", "sma.convection_scale", "sma.prestrain", "beam.modulus_GPa",
                          "payload_kg", "sma.k_A0_per_C"};
    double values[] = {0.69525, 0.95, 0.041, 190, 0.002, 0.2};
    core_error err;
    core_error_clear(&err);
    check_true("fitted yaml written",
               fit_write_actuator_yaml_keys(src, dst, keys, values, 6, "fitted by a test", &err) == 0);
    core_actuator a;
    if (check_true("fitted yaml loads", core_actuator_load(&a, dst, &err) == 0)) {
        check_near("offset_mm replaced (m)", a.offset_m, 0.69525e-3, 1e-12);
        check_near("sma.convection_scale added to the flow map", a.sma.convection_scale, 0.95, 1e-12);
        check_near("sma.prestrain replaced", a.sma.prestrain, 0.041, 1e-12);
        check_near("sma.k_A0_per_C added", a.sma.k_A0_per_C, 0.2, 1e-12);
        check_near("beam.modulus_GPa added to the block map (Pa)", a.modulus_Pa, 190e9, 1);
        check_near("payload_kg added at the top", a.payload_kg, 0.002, 1e-12);
        check_near("beam.thickness_mm kept (m)", a.thickness_m, 0.102e-3, 1e-15);
        check_true("markers kept", a.n_markers == 3 && a.markers_mm[2] == 100);
        core_actuator_free(&a);
    }
    check_true("comment first, the lab's comments kept",
               check_file_has(root, "b.yaml", "# fitted by a test\n# the lab's file") &&
                   check_file_has(root, "b.yaml", "# strip") && check_file_has(root, "b.yaml", "# flow map"));

    core_actuator_defaults(&a, CORE_ACTUATOR_UNIMORPH);
    fit_param p[FIT_MAX_PARAMS];
    size_t n = 0;
    check_true("default set parses",
               fit_params_parse(fit_default_params(a.type), &a, 21, p, &n, FIT_MAX_PARAMS, &err) == 0 &&
                   n == 2 && p[0].start == 0.675 && p[1].start == 1);
    struct {
        const char *text, *word;
    } bad[] = {{"offset_mm,no_such", "no_such"},
               {"offset_mm=0:2", "physical range"},
               {"offset_mm=0.7:1.0", "outside its bounds"},
               {"offset_mm=1:0.5", "LO < HI"},
               {"ambient_C=25:30", "outside its bounds"},
               {"offset_mm,offset_mm", "twice"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        core_error_clear(&err);
        char name[160];
        snprintf(name, sizeof name, "-p %s refused (status 2, '%s')", bad[i].text, bad[i].word);
        check_true(name, fit_params_parse(bad[i].text, &a, 21, p, &n, FIT_MAX_PARAMS, &err) != 0 &&
                             err.status == CORE_EXIT_USAGE && strstr(err.message, bad[i].word));
    }
    check_true("the A shift reads 0 on the loaded actuator",
               fit_params_parse("A_shift_C", &a, 21, p, &n, FIT_MAX_PARAMS, &err) == 0 && p[0].start == 0);
    double amb = 21;
    fit_param_set(p[0].def, &a, &amb, 2.5, &err);
    check_near("the A shift moves A_s", a.sma.A_s_C, 70.5, 1e-12);
    check_near("the A shift moves A_f", a.sma.A_f_C, 80.5, 1e-12);
    core_actuator_free(&a);
}

/* --- end to end ----------------------------------------------------------- */

static const char *smalab;

static int sh(const char *fmt, const char *a, const char *b, const char *c)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, fmt, smalab, a, b, c);
    return system(cmd);
}

/* A small sample: 12 s at 50 fps, 320 x 256. (At 25 fps and 8 s the
 * offset comes out 0.26 % low and its interval, 0.17 % wide, misses the
 * truth: a bias of the coarser drive and shorter record that neither the
 * block sandwich nor the calibration term covers; docs/fit.md.) */
static int render(const char *name, const char *dir, const char *as_built)
{
    char path[512], extra[512] = "";
    snprintf(path, sizeof path, "%s/%s", root, dir);
    if (as_built)
        snprintf(extra, sizeof extra, "--as-built %s", as_built);
    return sh("'%s' sample %s -o '%s' --size 320x256 --fps 50 %s 2>/dev/null", name,
              path, extra);
}

static cJSON *read_json(const char *dir, const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s/%s", root, dir, name);
    core_error err;
    core_error_clear(&err);
    return core_json_read(path, &err);
}

static const cJSON *param(const cJSON *fit, const char *name)
{
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(fit, "parameters"))
        if (!strcmp(cJSON_GetObjectItemCaseSensitive(p, "name")->valuestring, name))
            return p;
    return NULL;
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static const cJSON *score_of(const cJSON *fit, const char *role)
{
    const cJSON *s;
    cJSON_ArrayForEach(s, cJSON_GetObjectItemCaseSensitive(fit, "scores"))
        if (!strcmp(cJSON_GetObjectItemCaseSensitive(s, "role")->valuestring, role))
            return s;
    return NULL;
}

static void test_as_built(void)
{
    const char *ab = "offset_mm=x1.03,sma.convection_scale=x0.95,fabrication_bend_deg=-3";
    if (!check_true("as-built samples render", render("unimorph-sine", "sine", ab) == 0 &&
                                                   render("unimorph-trapezoid", "trap", ab) == 0 &&
                                                   render("unimorph-step", "step", ab) == 0))
        return;
    char out[512];
    snprintf(out, sizeof out, "%s/fit", root);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine trap --holdout step -o '%s' > '%s/fit.txt' 2>&1",
             root, smalab, out, root);
    check_true("smalab fit exits 0", system(cmd) == 0);
    cJSON *fit = read_json("fit", "fit.json"), *truth = read_json("sine", "truth.json");
    const cJSON *t_ab = cJSON_GetObjectItemCaseSensitive(truth, "as_built");
    double off_true = num(cJSON_GetObjectItemCaseSensitive(t_ab, "offset_mm"), "as_built");
    double conv_true = num(cJSON_GetObjectItemCaseSensitive(t_ab, "sma.convection_scale"), "as_built");
    const cJSON *off = param(fit, "offset_mm"), *conv = param(fit, "convection_scale");
    check_true("fit.json: converged", cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(fit, "converged")));
    check_near("offset within 1 % of the as-built truth (relative)", num(off, "value") / off_true - 1, 0, 0.01);
    check_near("convection scale within 3 %", num(conv, "value") / conv_true - 1, 0, 0.03);
    check_true("the as-built offset lies in its 95 % interval",
               num(off, "ci95_low") <= off_true && off_true <= num(off, "ci95_high"));
    check_true("the as-built convection lies in its 95 % interval",
               num(conv, "ci95_low") <= conv_true && conv_true <= num(conv, "ci95_high"));
    const cJSON *step = score_of(fit, "holdout");
    const cJSON *nom = cJSON_GetObjectItemCaseSensitive(step, "nominal");
    const cJSON *fitted = cJSON_GetObjectItemCaseSensitive(step, "fitted");
    printf("  held-out step: nominal config %.3f EE %.3f mm, fitted config %.3f EE %.3f mm\n",
           num(nom, "config_rmse_mm"), num(nom, "ee_rmse_mm"), num(fitted, "config_rmse_mm"),
           num(fitted, "ee_rmse_mm"));
    check_below("held-out step config RMSE (mm)", num(fitted, "config_rmse_mm"), 0.3);
    check_below("held-out step EE RMSE (mm)", num(fitted, "ee_rmse_mm"), 0.8);
    check_true("the nominal actuator is worse on the held-out step",
               num(nom, "config_rmse_mm") > 3 * num(fitted, "config_rmse_mm"));

    /* run --actuator: the fitted file, the same numbers as the fit's scoring. */
    char act[600];
    snprintf(act, sizeof act, "%s/actuator.yaml", out);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' run step --actuator '%s' -o '%s/run' > /dev/null 2>&1",
             root, smalab, act, root);
    check_true("run --actuator FITTED exits 0", system(cmd) == 0);
    cJSON *scores = read_json("run", "scores.json");
    check_near("run --actuator: config RMSE as the fit scored it (mm)",
               num(scores, "config_rmse_mm_mean"), num(fitted, "config_rmse_mm"), 1e-6);
    check_near("run --actuator: EE RMSE as the fit scored it (mm)",
               num(scores, "end_effector_rmse_mm"), num(fitted, "ee_rmse_mm"), 1e-6);
    char csv[600];
    snprintf(csv, sizeof csv, "%s/fit_cv.csv", out);
    check_true("fit_cv.csv and the figures exist",
               access(csv, R_OK) == 0 && check_file_has(out, "plots/fit_tip.png", "PNG") &&
                   check_file_has(out, "plots/fit_correlation.png", "PNG"));
    cJSON_Delete(scores);
    cJSON_Delete(fit);
    cJSON_Delete(truth);

    /* Bad input: exit 2 naming the parameter; no convergence: exit 1, fit.json says so. */
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine -p offset_mm,bogus -o '%s/bad' 2>/dev/null",
             root, smalab, root);
    check_true("unknown parameter: exit 2", WEXITSTATUS(system(cmd)) == 2);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine -p offset_mm=0.7:0.9 -o '%s/bad' 2>/dev/null",
             root, smalab, root);
    check_true("start outside its bounds: exit 2", WEXITSTATUS(system(cmd)) == 2);
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine --max-iter 1 -o '%s/one' > /dev/null 2>&1",
             root, smalab, root);
    check_true("iteration limit: exit 1", WEXITSTATUS(system(cmd)) == 1);
    cJSON *one = read_json("one", "fit.json");
    check_true("iteration limit: fit.json says converged: false",
               cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(one, "converged")));
    snprintf(act, sizeof act, "%s/one/actuator.yaml", root);
    check_true("iteration limit: no actuator.yaml", access(act, F_OK) != 0);
    cJSON_Delete(one);
}

static void test_nominal(void)
{
    if (!check_true("nominal samples render", render("unimorph-sine", "sine", NULL) == 0 &&
                                                  render("unimorph-trapezoid", "trap", NULL) == 0))
        return;
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine trap -o '%s/fit' > /dev/null 2>&1", root,
             smalab, root);
    check_true("smalab fit exits 0", system(cmd) == 0);
    cJSON *fit = read_json("fit", "fit.json");
    const cJSON *off = param(fit, "offset_mm"), *conv = param(fit, "convection_scale");
    printf("  offset %.6g [%.6g, %.6g], convection %.6g [%.6g, %.6g]\n", num(off, "value"),
           num(off, "ci95_low"), num(off, "ci95_high"), num(conv, "value"), num(conv, "ci95_low"),
           num(conv, "ci95_high"));
    check_true("nominal offset 0.675 mm in its 95 % interval",
               num(off, "ci95_low") <= 0.675 && 0.675 <= num(off, "ci95_high"));
    check_true("nominal convection scale 1 in its 95 % interval",
               num(conv, "ci95_low") <= 1 && 1 <= num(conv, "ci95_high"));
    check_near("nominal offset recovered (relative)", num(off, "value") / 0.675 - 1, 0, 0.01);
    cJSON_Delete(fit);
}

/* The linear rig as built: a 5 % shorter transformation strain, 30 % faster
 * heating kinetics, 5 % less convection; fitted to the tracked strain. */
static void test_linear(void)
{
    const char *ab = "sma.eps_tr=x0.95,sma.k_A0_per_C=x1.3,sma.convection_scale=x0.95";
    if (!check_true("as-built linear samples render",
                    render("linear-sine", "sine", ab) == 0 && render("linear-trapezoid", "trap", ab) == 0 &&
                        render("linear-step", "step", ab) == 0))
        return;
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine trap --holdout step -o '%s/fit' > /dev/null 2>&1",
             root, smalab, root);
    check_true("smalab fit exits 0", system(cmd) == 0);
    cJSON *fit = read_json("fit", "fit.json"), *truth = read_json("sine", "truth.json");
    const cJSON *t_ab = cJSON_GetObjectItemCaseSensitive(truth, "as_built");
    static const char *const names[][2] = {{"eps_tr", "sma.eps_tr"},
                                           {"k_A0_per_C", "sma.k_A0_per_C"},
                                           {"convection_scale", "sma.convection_scale"}};
    for (int i = 0; i < 3; i++) {
        double want = num(cJSON_GetObjectItemCaseSensitive(t_ab, names[i][1]), "as_built");
        const cJSON *p = param(fit, names[i][0]);
        char name[160];
        printf("  %s: %.6g [%.6g, %.6g], truth %.6g\n", names[i][0], num(p, "value"),
               num(p, "ci95_low"), num(p, "ci95_high"), want);
        /* The interval holds the fit's noise only; the tag's scale through
         * H.264 at this 0.7 mm/px view is 0.12 % off (lossless: 0.03 %), a
         * strain gain the fit passes on: the interval widened by 0.3 % of
         * the value. */
        double slack = 0.003 * fabs(num(p, "value"));
        snprintf(name, sizeof name, "%s: the as-built value in its 95 %% interval (+- 0.3 %%)",
                 names[i][0]);
        check_true(name, num(p, "ci95_low") - slack <= want && want <= num(p, "ci95_high") + slack);
    }
    const cJSON *step = score_of(fit, "holdout");
    double nominal = num(cJSON_GetObjectItemCaseSensitive(step, "nominal"), "strain_rmse");
    double fitted = num(cJSON_GetObjectItemCaseSensitive(step, "fitted"), "strain_rmse");
    printf("  held-out step strain RMSE: nominal %.4g, fitted %.4g\n", nominal, fitted);
    check_below("held-out step strain RMSE / nominal", fitted / nominal, 0.25);
    cJSON_Delete(fit);
    cJSON_Delete(truth);
}

int main(int argc, char **argv)
{
    const char *part = argc > 1 ? argv[1] : "units";
    smalab = argc > 2 ? argv[2] : "smalab";
    snprintf(root, sizeof root, "/tmp/smalab_test_fit.%s.%ld", part, (long)getpid());
    mkdir(root, 0777);
    if (!strcmp(part, "units"))
        test_units();
    else if (!strcmp(part, "as_built"))
        test_as_built();
    else if (!strcmp(part, "nominal"))
        test_nominal();
    else if (!strcmp(part, "linear"))
        test_linear();
    else
        check_true("known part", 0);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
    if (system(cmd) != 0)
        printf("could not remove %s\n", root);
    return check_exit_status();
}
