/* bench_fit — `smalab fit` on two as-built recordings of 40 s (a sine and a
 * trapezoid, offset x1.03, convection x0.95, a -3° fabrication bend; 320 x
 * 256 at 50 fps), three parameters (offset_mm, convection_scale,
 * k_A0_per_C). Prints the fit's wall time with 2 threads (goal <= 60 s) and
 * with 1 (the baseline, same run), their ratio, and the values found. */
#include "core.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char root[256];

static int run(const char *cmd)
{
    int rc = system(cmd);
    if (rc)
        fprintf(stderr, "bench_fit: failed: %s\n", cmd);
    return rc;
}

static cJSON *fit_json(const char *out)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s/fit.json", root, out);
    core_error err;
    core_error_clear(&err);
    return core_json_read(path, &err);
}

static double number(const cJSON *o, const char *k)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static void print_fit(const char *label, const cJSON *f)
{
    printf("%s: %.2f s wall, %d iterations, %d simulations, converged %s\n", label,
           number(f, "wall_s"), (int)number(f, "iterations"), (int)number(f, "evaluations"),
           cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(f, "converged")) ? "yes" : "NO");
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(f, "parameters"))
        printf("  %-17s %.6g  [%.6g, %.6g]%s\n",
               cJSON_GetObjectItemCaseSensitive(p, "name")->valuestring, number(p, "value"),
               number(p, "ci95_low"), number(p, "ci95_high"),
               cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(p, "determined")) ? "" : "  (not determined)");
}

int main(void)
{
    snprintf(root, sizeof root, "/tmp/smalab_bench_fit.%ld", (long)getpid());
    char cmd[2048];
    const char *ab = "offset_mm=x1.03,sma.convection_scale=x0.95,fabrication_bend_deg=-3";
    const char *names[] = {"sine", "trapezoid"};
    for (int i = 0; i < 2; i++) {
        snprintf(cmd, sizeof cmd, "'%s' sample unimorph-%s -o '%s/%s' --duration 40 --fps 50 "
                 "--size 320x256 --as-built %s 2>/dev/null", SMALAB_BIN, names[i], root, names[i], ab);
        if (run(cmd))
            return 1;
    }
    const char *p = "offset_mm,convection_scale,k_A0_per_C";
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine trapezoid -p %s --threads 2 -o f2 > /dev/null 2>&1",
             root, SMALAB_BIN, p);
    if (run(cmd)) /* the first call also tracks and syncs (not in wall_s) */
        return 1;
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' fit sine trapezoid -p %s --threads 1 -o f1 > /dev/null 2>&1",
             root, SMALAB_BIN, p);
    if (run(cmd))
        return 1;
    cJSON *f2 = fit_json("f2"), *f1 = fit_json("f1");
    print_fit("2 threads", f2);
    print_fit("1 thread (baseline)", f1);
    double w2 = number(f2, "wall_s"), w1 = number(f1, "wall_s");
    printf("speed-up 2 threads vs 1: %.2fx; goal 3 parameters on 2 x 40 s <= 60 s: %s (%.1f s)\n",
           w1 / w2, w2 <= 60 ? "met" : "NOT met", w2);
    printf("truth: offset_mm 0.69525, convection_scale 0.95, k_A0_per_C 0.15 (nominal)\n");
    cJSON_Delete(f1);
    cJSON_Delete(f2);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
    return run(cmd) ? 1 : 0;
}
