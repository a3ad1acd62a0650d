/* campaign.c — OUT/campaign.csv, campaign.md and the campaign figures of a
 * multi-recording `smalab run` (campaign.h). */
#include "app.h"
#include "campaign.h"
#include "core.h"
#include "plot.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *const APP_CAMPAIGN_COLUMNS[CAMPAIGN_COLUMNS] = {
    "folder", "name", "status", "error", "actuator", "length_mm", "width_mm", "thickness_mm",
    "offset_mm", "diameter_mm", "waveform", "peak_current_mA", "max_stroke_tracked_mm",
    "max_stroke_model_mm", "max_tip_angle_tracked_deg", "max_tip_angle_model_deg",
    "config_rmse_mm", "ee_rmse_mm", "strain_rmse", "sync_confidence", "tracked_share", "report",
};

/* The rows of the summary: the old file's, then this run's. */
typedef struct campaign {
    app_campaign_row *rows;
    size_t n, cap;
} campaign;

static app_campaign_row *campaign_find(campaign *c, const char *folder)
{
    for (size_t i = 0; i < c->n; i++)
        if (!strcmp(c->rows[i].cell[CAMPAIGN_FOLDER], folder))
            return &c->rows[i];
    return NULL;
}

static app_campaign_row *campaign_add(campaign *c)
{
    if (c->n == c->cap) {
        size_t cap = c->cap ? 2 * c->cap : 16;
        app_campaign_row *r = realloc(c->rows, cap * sizeof *r);
        if (!r)
            return NULL;
        c->rows = r, c->cap = cap;
    }
    return memset(&c->rows[c->n++], 0, sizeof *c->rows);
}

/* An existing campaign.csv: its rows by column name (columns it lacks stay
 * empty; a file with no folder column is not ours and is replaced). */
typedef struct reader {
    campaign *c;
    int map[64]; /* file column -> ours, -1 */
    size_t n_map;
    int has_folder;
} reader;

static int read_row(void *user, size_t line, size_t n_fields, const char *const *fields,
                    core_error *err)
{
    reader *r = user;
    if (line == 1) {
        r->n_map = n_fields < 64 ? n_fields : 64;
        for (size_t i = 0; i < r->n_map; i++) {
            r->map[i] = -1;
            for (int c = 0; c < CAMPAIGN_COLUMNS; c++)
                if (!strcmp(fields[i], APP_CAMPAIGN_COLUMNS[c]))
                    r->map[i] = c;
            r->has_folder |= r->map[i] == CAMPAIGN_FOLDER;
        }
        return 0;
    }
    if (!r->has_folder)
        return 0;
    app_campaign_row *row = campaign_add(r->c);
    if (!row)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t i = 0; i < r->n_map && i < n_fields; i++)
        if (r->map[i] >= 0)
            snprintf(row->cell[r->map[i]], sizeof row->cell[0], "%s", fields[i]);
    if (!row->cell[CAMPAIGN_FOLDER][0])
        r->c->n--; /* a row without its key cannot be matched: dropped */
    return 0;
}

static int campaign_read(campaign *c, const char *path, core_error *err)
{
    FILE *fp = fopen(path, "r");
    if (!fp)
        return 0; /* the first campaign in this folder */
    fclose(fp);
    reader r;
    memset(&r, 0, sizeof r);
    r.c = c;
    if (core_csv_read(path, read_row, &r, err)) {
        core_error_prefix(err, "%s: ", path);
        return -1;
    }
    return 0;
}

static int campaign_write_csv(const campaign *c, const char *path, core_error *err)
{
    core_csv_writer w;
    if (core_csv_open(&w, path, APP_CAMPAIGN_COLUMNS, CAMPAIGN_COLUMNS, err))
        return -1;
    for (size_t i = 0; i < c->n; i++) {
        for (int k = 0; k < CAMPAIGN_COLUMNS; k++)
            core_csv_text(&w, c->rows[i].cell[k]);
        if (core_csv_end_row(&w, err))
            return core_csv_abort(&w), -1;
    }
    return core_csv_close(&w, err);
}

static double cell_number(const app_campaign_row *r, int c)
{
    double v;
    return core_parse_double(r->cell[c], &v) ? NAN : v;
}

/* A cell for the markdown table: '|' and newlines would break the row. */
static void md_cell(FILE *fp, const char *text)
{
    fputs("| ", fp);
    for (const char *p = text; *p; p++)
        fputs(*p == '|' ? "\\|" : *p == '\n' ? " " : (char[2]){*p, 0}, fp);
    fputc(' ', fp);
}

static void md_number(FILE *fp, const app_campaign_row *r, int c, const char *fmt)
{
    double v = cell_number(r, c);
    if (isfinite(v))
        fprintf(fp, "| "), fprintf(fp, fmt, v), fputc(' ', fp);
    else
        fputs("| — ", fp);
}

/* "tracked / model", — for a missing half, one — when both are. */
static void md_pair(FILE *fp, const app_campaign_row *r, int a, int b, const char *fmt)
{
    double v[2] = {cell_number(r, a), cell_number(r, b)};
    if (!isfinite(v[0]) && !isfinite(v[1]))
        return (void)fputs("| — ", fp);
    fputs("| ", fp);
    for (int i = 0; i < 2; i++) {
        if (isfinite(v[i]))
            fprintf(fp, fmt, v[i]);
        else
            fputs("—", fp);
        fputs(i ? " " : " / ", fp);
    }
}

static int campaign_write_md(const campaign *c, const char *path, int figures, core_error *err)
{
    core_atomic_file f;
    if (core_atomic_open(&f, path, "w", err))
        return -1;
    FILE *fp = f.fp;
    size_t done = 0;
    for (size_t i = 0; i < c->n; i++)
        done += !strcmp(c->rows[i].cell[CAMPAIGN_STATUS], "done");
    fprintf(fp, "# Campaign\n\n%zu recordings, %zu done, %zu failed. Every column is in "
            "campaign.csv (docs/outputs.md); — is a value that does not apply or could not be "
            "read.\n\n", c->n, done, c->n - done);
    fprintf(fp, "| # | recording | status | actuator | L (mm) | waveform | peak I (mA) | "
            "stroke tracked / model (mm) | tip angle tracked / model (deg) | config RMSE (mm) | "
            "EE RMSE (mm) | strain RMSE | sync conf. | tracked | report |\n");
    fprintf(fp, "|---:|---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (size_t i = 0; i < c->n; i++) {
        const app_campaign_row *r = &c->rows[i];
        fprintf(fp, "| %zu ", i + 1);
        md_cell(fp, r->cell[CAMPAIGN_NAME]);
        md_cell(fp, r->cell[CAMPAIGN_STATUS]);
        md_cell(fp, r->cell[CAMPAIGN_ACTUATOR]);
        md_number(fp, r, CAMPAIGN_LENGTH_MM, "%.4g");
        md_cell(fp, r->cell[CAMPAIGN_WAVEFORM]);
        md_number(fp, r, CAMPAIGN_PEAK_CURRENT_MA, "%.1f");
        md_pair(fp, r, CAMPAIGN_STROKE_TRACKED_MM, CAMPAIGN_STROKE_MODEL_MM, "%.2f");
        md_pair(fp, r, CAMPAIGN_ANGLE_TRACKED_DEG, CAMPAIGN_ANGLE_MODEL_DEG, "%.1f");
        md_number(fp, r, CAMPAIGN_CONFIG_RMSE_MM, "%.3g");
        md_number(fp, r, CAMPAIGN_EE_RMSE_MM, "%.3g");
        md_number(fp, r, CAMPAIGN_STRAIN_RMSE, "%.3g");
        md_number(fp, r, CAMPAIGN_SYNC_CONFIDENCE, "%.2f");
        double share = cell_number(r, CAMPAIGN_TRACKED_SHARE);
        if (isfinite(share))
            fprintf(fp, "| %.1f %% ", share * 100);
        else
            fputs("| — ", fp);
        if (r->cell[CAMPAIGN_REPORT][0])
            fprintf(fp, "| [report](%s) |\n", r->cell[CAMPAIGN_REPORT]);
        else
            fputs("| — |\n", fp);
    }
    int any_error = 0;
    for (size_t i = 0; i < c->n; i++)
        if (c->rows[i].cell[CAMPAIGN_ERROR][0]) {
            if (!any_error++)
                fprintf(fp, "\n## Errors\n\n");
            fprintf(fp, "- #%zu %s: %s\n", i + 1, c->rows[i].cell[CAMPAIGN_NAME],
                    c->rows[i].cell[CAMPAIGN_ERROR]);
        }
    if (figures)
        fprintf(fp, "\n## Figures\n\n![campaign_errors](plots/campaign_errors.png)\n\n"
                "*plots/campaign_errors.png*: per recording (x = its # above), campaign.csv "
                "`config_rmse_mm` and `ee_rmse_mm` (beams) and `strain_rmse` × 1000 (linear), "
                "as stems.\n\n![campaign_peaks](plots/campaign_peaks.png)\n\n"
                "*plots/campaign_peaks.png*: peak response against campaign.csv "
                "`peak_current_mA`, one colour per actuator (`actuator` and its dimensions), "
                "tracked as circles and model as crosses: left the beams' "
                "`max_tip_angle_tracked_deg` / `max_tip_angle_model_deg`, right the linear "
                "actuators' `max_stroke_tracked_mm` / `max_stroke_model_mm`.\n");
    return core_atomic_commit(&f, err);
}

/* The actuator group a row belongs to: its type and dimensions. */
static void group_name(const app_campaign_row *r, char *out, size_t cap)
{
    snprintf(out, cap, "%.32s %.4g mm", r->cell[CAMPAIGN_ACTUATOR],
             cell_number(r, CAMPAIGN_LENGTH_MM));
    double t = cell_number(r, CAMPAIGN_THICKNESS_MM), h = cell_number(r, CAMPAIGN_OFFSET_MM);
    size_t len = strlen(out);
    if (isfinite(t) && len < cap)
        snprintf(out + len, cap - len, ", t %.4g", t);
    len = strlen(out);
    if (isfinite(h) && len < cap)
        snprintf(out + len, cap - len, ", h %.4g", h);
}

enum { MAX_GROUPS = 8 };

/* One panel of the peaks figure: the rows whose columns `tracked_col`,
 * `model_col` hold a number, grouped by actuator (beyond MAX_GROUPS the rest
 * share the last group). `buf` holds 3 n doubles per group. */
typedef struct peak_panel {
    char names[MAX_GROUPS][256];
    plot_campaign_group g[MAX_GROUPS];
    size_t ng;
} peak_panel;

static void fill_peaks(const campaign *c, int tracked_col, int model_col, peak_panel *pp,
                       double *buf)
{
    memset(pp, 0, sizeof *pp);
    for (size_t i = 0; i < c->n; i++) {
        const app_campaign_row *r = &c->rows[i];
        double t = cell_number(r, tracked_col), m = cell_number(r, model_col);
        if (!isfinite(t) && !isfinite(m))
            continue;
        char name[256];
        group_name(r, name, sizeof name);
        size_t k = 0;
        while (k < pp->ng && strcmp(pp->names[k], name))
            k++;
        if (k == pp->ng) {
            if (pp->ng == MAX_GROUPS)
                k = MAX_GROUPS - 1;
            else
                snprintf(pp->names[pp->ng++], sizeof pp->names[0], "%s", name);
        }
        plot_campaign_group *g = &pp->g[k];
        double *base = buf + 3 * c->n * k;
        g->name = pp->names[k];
        g->peak_current_A = base;
        g->tracked = base + c->n;
        g->model = base + 2 * c->n;
        base[g->n] = cell_number(r, CAMPAIGN_PEAK_CURRENT_MA) * 1e-3;
        base[c->n + g->n] = t;
        base[2 * c->n + g->n] = m;
        g->n++;
    }
}

static int plot_peaks(const campaign *c, const char *path, core_error *err)
{
    size_t per = 3 * (c->n ? c->n : 1) * MAX_GROUPS;
    double *buf = malloc(2 * per * sizeof *buf);
    peak_panel *pp = calloc(2, sizeof *pp); /* the beams', then the linear actuators' */
    if (!buf || !pp) {
        free(buf), free(pp);
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    }
    peak_panel *beams = &pp[0], *linear = &pp[1];
    fill_peaks(c, CAMPAIGN_ANGLE_TRACKED_DEG, CAMPAIGN_ANGLE_MODEL_DEG, beams, buf);
    fill_peaks(c, CAMPAIGN_STROKE_TRACKED_MM, CAMPAIGN_STROKE_MODEL_MM, linear, buf + per);
    plot_campaign_panel panels[2];
    size_t np = 0;
    if (beams->ng)
        panels[np++] = (plot_campaign_panel){"Beams", "max. tip angle (deg)", beams->g, beams->ng};
    if (linear->ng)
        panels[np++] = (plot_campaign_panel){"Linear actuators", "max. stroke (mm)", linear->g,
                                             linear->ng};
    int rc = np ? plot_fig_campaign_peaks(path, "Peak response against peak current", panels,
                                          np, err)
                : 0;
    free(pp);
    free(buf);
    return rc;
}

static int campaign_figures(const campaign *c, const char *out_dir, core_error *err)
{
    char dir[4400], path[4500];
    snprintf(dir, sizeof dir, "%s/plots", out_dir);
    if (core_mkdir_p(dir, err))
        return -1;
    size_t n = c->n;
    double *v = malloc(3 * (n ? n : 1) * sizeof *v);
    if (!v)
        return core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
    for (size_t i = 0; i < n; i++) {
        v[i] = cell_number(&c->rows[i], CAMPAIGN_CONFIG_RMSE_MM);
        v[n + i] = cell_number(&c->rows[i], CAMPAIGN_EE_RMSE_MM);
        v[2 * n + i] = cell_number(&c->rows[i], CAMPAIGN_STRAIN_RMSE) * 1000;
    }
    const double *values[3] = {v, v + n, v + 2 * n};
    static const char *const labels[3] = {"configuration RMSE (mm)", "end-effector RMSE (mm)",
                                          "strain RMSE (x 1000)"};
    snprintf(path, sizeof path, "%s/campaign_errors.png", dir);
    int rc = plot_fig_campaign_errors(path, "Model error per recording", n, values, labels, 3,
                                      "error (mm; strain x 1000)", err);
    free(v);
    snprintf(path, sizeof path, "%s/campaign_peaks.png", dir);
    return rc || plot_peaks(c, path, err) ? -1 : 0;
}

int app_campaign_write(const char *out_dir, const app_campaign_entry *e, size_t n,
                       core_error *err)
{
    char path[4400];
    campaign c = {0};
    int rc = -1;
    snprintf(path, sizeof path, "%s/campaign.csv", out_dir);
    if (campaign_read(&c, path, err))
        goto done;
    for (size_t i = 0; i < n; i++) {
        app_campaign_row row;
        app_campaign_row_fill(&e[i], out_dir, &row);
        app_campaign_row *slot = campaign_find(&c, row.cell[CAMPAIGN_FOLDER]);
        if (!slot && !(slot = campaign_add(&c))) {
            core_error_set(err, CORE_EXIT_FAILURE, "out of memory");
            goto done;
        }
        *slot = row;
    }
    if (campaign_write_csv(&c, path, err) || campaign_figures(&c, out_dir, err))
        goto done;
    snprintf(path, sizeof path, "%s/campaign.md", out_dir);
    rc = campaign_write_md(&c, path, 1, err);
done:
    free(c.rows);
    return rc;
}
