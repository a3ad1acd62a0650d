/* cmd_simulate_static.c — `smalab simulate ACTUATOR.yaml --static`: the
 * static (ch. 2) maximum-deformation state of any beam design, the closed
 * form where it holds and the static BVP otherwise (model_static_design_solve). */
#include "app.h"
#include "core.h"
#include "model.h"

#include <cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>


/* The design's label for the first output line. */
static const char *design_kind(const core_actuator *a)
{
    if (a->type == CORE_ACTUATOR_SERIES)
        return "series";
    if (a->n_holders)
        return "unimorph, discrete holders";
    if (a->n_profile)
        return "profiled unimorph";
    return "unimorph";
}

static int write_model_csv(const core_actuator *a, const double *xy, const char *out_dir,
                           core_error *err)
{
    size_t n = a->n_markers;
    char path[4096];
    static const char *const cols[] = {"frame", "time_s", "marker", "x_mm", "y_mm"};
    core_csv_writer w;
    if (app_path(path, sizeof path, out_dir, "model.csv", err) ||
        core_csv_open(&w, path, cols, 5, err))
        return -1;
    for (size_t j = 0; j < n; j++) {
        core_csv_integer(&w, 0);
        core_csv_number(&w, 0.0);
        core_csv_integer(&w, (long long)j);
        core_csv_number(&w, xy[j]);
        core_csv_number(&w, xy[n + j]);
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

/* static.json: the closed form's derived values where it holds (as before
 * the BVP existed), the method and the state for every design. */
static int write_static_json(const core_actuator *a, const model_static_design *d,
                             const char *out_dir, core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    if (d->closed_form) {
        model_static_unimorph st;
        model_static_unimorph_solve(a, 0.0, &st);
        core_json_add_number(root, "EJ_Nm2", st.EJ_Nm2);
        core_json_add_number(root, "force_total_N", st.force_total_N);
        core_json_add_number(root, "stress_MPa", st.stress_Pa * 1e-6);
        core_json_add_number(root, "moment_Nm", st.moment_sma_Nm);
        core_json_add_number(root, "curvature_per_m", st.kappa_per_m);
    } else {
        core_json_add_number(root, "force_total_N", d->tension_N);
        core_json_add_number(root, "stress_MPa", d->stress_Pa * 1e-6);
        core_json_add_number(root, "wire_length_mm", d->wire_length_m * 1e3);
        core_json_add_number(root, "bvp_solves", (double)d->bvp_solves);
    }
    core_json_add_number(root, "tip_x_mm", d->tip_x_m * 1e3);
    core_json_add_number(root, "tip_y_mm", d->tip_y_m * 1e3);
    core_json_add_number(root, "tip_angle_deg", d->tip_theta_rad * 180 / M_PI);
    cJSON_AddStringToObject(root, "method", d->closed_form ? "closed_form" : "bvp");
    char path[4096];
    int rc = app_path(path, sizeof path, out_dir, "static.json", err) ||
             core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc ? -1 : 0;
}

int app_simulate_static(const core_actuator *a, const char *out_dir, core_error *err)
{
    size_t n = a->n_markers;
    double *xy = malloc(2 * (n ? n : 1) * sizeof *xy);
    if (!xy)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    model_static_design_options o;
    model_static_design_options_default(&o);
    model_static_design d;
    if (model_static_design_solve(a, &o, xy, xy + n, &d, err)) {
        free(xy);
        return -1;
    }
    if (d.closed_form) {
        model_static_unimorph st;
        model_static_unimorph_solve(a, 0.0, &st);
        printf("static unimorph (seed ch. 2, closed form (2.24)-(2.25)): EJ %.4e N m^2, F_sma "
               "%.4f N (all %d runs), sigma %.1f MPa, M %.4e N m, kappa %.3f 1/m\n", st.EJ_Nm2,
               st.force_total_N, a->sma.wires, st.stress_Pa * 1e-6, st.moment_sma_Nm,
               st.kappa_per_m);
    } else {
        printf("static %s (seed ch. 2 wire law (2.25), static BVP by KINSOL shooting, %ld "
               "solves): F_sma %.4f N (all %d runs), sigma %.1f MPa, wire %.3f mm\n",
               design_kind(a), d.bvp_solves, d.tension_N, a->sma.wires, d.stress_Pa * 1e-6,
               d.wire_length_m * 1e3);
    }
    printf("tip (%.2f, %.2f) mm, angle %.2f deg\nmarker  s_mm     x_mm     y_mm\n",
           d.tip_x_m * 1e3, d.tip_y_m * 1e3, d.tip_theta_rad * 180 / M_PI);
    for (size_t j = 0; j < n; j++)
        printf("%6zu %6.1f %8.3f %8.3f\n", j, a->markers_mm[j], xy[j], xy[n + j]);
    int rc = write_model_csv(a, xy, out_dir, err) || write_static_json(a, &d, out_dir, err);
    free(xy);
    return rc ? -1 : 0;
}
