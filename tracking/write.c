/* write.c — markers.csv, xypts.csv and calibration.json (interfaces.md §3). */
#include "tracking.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

int tracking_write_markers_csv(const char *path, const core_marker_table *t, core_error *err)
{
    static const char *const columns[] = {"frame", "time_s", "marker", "x_px",
                                          "y_px",  "x_mm",   "y_mm",   "quality"};
    core_csv_writer w;
    if (core_csv_open(&w, path, columns, 8, err))
        return -1;
    for (size_t f = 0; f < t->n_frames; f++)
        for (size_t j = 0; j < t->n_markers; j++) {
            size_t i = f * t->n_markers + j;
            core_csv_integer(&w, (long long)f);
            core_csv_number(&w, t->time_s[f]);
            core_csv_integer(&w, (long long)j);
            core_csv_number(&w, t->x_px[i]);
            core_csv_number(&w, t->y_px[i]);
            core_csv_number(&w, t->x_mm[i]);
            core_csv_number(&w, t->y_mm[i]);
            core_csv_number(&w, t->quality[i]);
            if (core_csv_end_row(&w, err)) {
                core_csv_abort(&w);
                return -1;
            }
        }
    return core_csv_close(&w, err);
}

int tracking_write_xypts_csv(const char *path, const core_marker_table *t, int image_height,
                             core_error *err)
{
    size_t nc = 2 * t->n_markers;
    char (*names)[32] = malloc(nc * sizeof *names);
    const char **columns = malloc(nc * sizeof *columns);
    if (!names || !columns) {
        free(names);
        free(columns);
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    }
    for (size_t j = 0; j < t->n_markers; j++) {
        snprintf(names[2 * j], sizeof names[0], "pt%zu_cam1_X", j + 1);
        snprintf(names[2 * j + 1], sizeof names[0], "pt%zu_cam1_Y", j + 1);
        columns[2 * j] = names[2 * j];
        columns[2 * j + 1] = names[2 * j + 1];
    }
    core_csv_writer w;
    int rc = core_csv_open(&w, path, columns, nc, err);
    free(columns);
    free(names);
    if (rc)
        return -1;
    for (size_t f = 0; f < t->n_frames; f++) {
        for (size_t j = 0; j < t->n_markers; j++) {
            size_t i = f * t->n_markers + j;
            /* DLTdv: MATLAB pixel centres (1-based), y up from the bottom. */
            core_csv_number(&w, t->x_px[i] + 1.0);
            core_csv_number(&w, (double)image_height - t->y_px[i]);
        }
        if (core_csv_end_row(&w, err)) {
            core_csv_abort(&w);
            return -1;
        }
    }
    return core_csv_close(&w, err);
}

static cJSON *point_array(double x, double y)
{
    cJSON *a = cJSON_CreateArray();
    cJSON_AddItemToArray(a, cJSON_CreateNumber(x));
    cJSON_AddItemToArray(a, cJSON_CreateNumber(y));
    return a;
}

int tracking_write_calibration_json(const char *path, const tracking_calibration *cal,
                                    core_error *err)
{
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
    cJSON_AddStringToObject(root, "method", cal->method);
    core_json_add_number(root, "mm_per_px", cal->mm_per_px);
    cJSON_AddItemToObject(root, "origin_px", point_array(cal->origin_px[0], cal->origin_px[1]));
    core_json_add_number(root, "axis_angle_rad", cal->axis_angle_rad);
    cJSON_AddNumberToObject(root, "y_sign", cal->y_sign);
    core_json_add_number(root, "rest_curvature_per_mm", cal->rest_curvature_per_mm);
    cJSON *rest = cJSON_AddObjectToObject(root, "rest");
    cJSON_AddStringToObject(rest, "method", cal->rest_method);
    cJSON *frames = cJSON_AddArrayToObject(rest, "frames");
    cJSON_AddItemToArray(frames, cJSON_CreateNumber((double)cal->rest_first_frame));
    cJSON_AddItemToArray(frames, cJSON_CreateNumber((double)cal->rest_last_frame));
    cJSON_AddNumberToObject(rest, "frames_used", (double)cal->rest_frames_used);
    core_json_add_number(rest, "spread_px", cal->rest_spread_px);
    core_json_add_number(rest, "fit_residual_mm", cal->rest_fit_residual_mm);
    core_json_add_number(rest, "chord_error_mm", cal->rest_chord_error_mm);
    core_json_add_number(rest, "axis_sigma_deg", cal->axis_sigma_rad * 180 / M_PI);
    cJSON_AddNumberToObject(rest, "markers_declared", (double)cal->markers_declared);
    cJSON_AddNumberToObject(rest, "chain_frame", (double)cal->chain_frame);
    cJSON_AddNumberToObject(rest, "chain_candidates", (double)cal->chain_candidates);
    cJSON_AddNumberToObject(rest, "markers_never_seen", (double)cal->markers_never_seen);
    cJSON_AddBoolToObject(rest, "self_check_ok", cal->self_check_ok);
    cJSON_AddBoolToObject(root, "perspective", cal->perspective);
    cJSON *h = cJSON_CreateArray();
    for (int r = 0; r < 3; r++) {
        cJSON *row = cJSON_CreateArray();
        for (int c = 0; c < 3; c++)
            cJSON_AddItemToArray(row, cJSON_CreateNumber(cal->homography[3 * r + c]));
        cJSON_AddItemToArray(h, row);
    }
    cJSON_AddItemToObject(root, "homography_px_to_mm", h);
    if (cal->has_tag) {
        cJSON *tag = cJSON_CreateObject();
        cJSON_AddStringToObject(tag, "family", cal->tag_family);
        cJSON_AddNumberToObject(tag, "id", cal->tag_id);
        core_json_add_number(tag, "size_mm", cal->tag_size_mm);
        cJSON_AddNumberToObject(tag, "frame", (double)cal->tag_frame);
        cJSON *corners = cJSON_CreateArray();
        for (int c = 0; c < 4; c++)
            cJSON_AddItemToArray(corners,
                                 point_array(cal->tag_corners_px[c][0], cal->tag_corners_px[c][1]));
        cJSON_AddItemToObject(tag, "corners_px", corners);
        cJSON_AddItemToObject(root, "tag", tag);
        /* interfaces.md §3 names "the tag corners" at the top level too. */
        cJSON_AddItemToObject(root, "tag_corners_px", cJSON_Duplicate(corners, 1));
    }
    int rc = core_json_write(path, root, err);
    cJSON_Delete(root);
    return rc;
}
