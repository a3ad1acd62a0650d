/* campaign.h — the campaign summary of a multi-recording `smalab run`
 * (app/campaign.c, app/campaign_row.c). Internal to app/.
 *
 * With two or more recordings and -o OUT, `run` writes OUT/campaign.csv (one
 * row per recording, keyed by its folder), OUT/campaign.md (the table with a
 * link to every report.md, and the figures) and OUT/plots/campaign_errors.png,
 * campaign_peaks.png. The rows are read back from each recording's outputs
 * (scores.json, sync.json, signals.csv, markers.csv, model.csv) and its
 * manifest; a recording that failed is a row with its status and error. Rows
 * of an existing OUT/campaign.csv whose folder is not in this run are kept
 * (in their order, before the new folders), so re-running with more folders
 * grows the summary; a folder run again replaces its row.
 */
#ifndef SMALAB_APP_CAMPAIGN_H
#define SMALAB_APP_CAMPAIGN_H

#include "core.h"

#include <stddef.h>

/* One recording of this run, as `run` saw it. */
typedef struct app_campaign_entry {
    const char *recording; /* the folder (or manifest) as given on the command line */
    char out_dir[4200];    /* where its outputs went */
    int status;            /* its exit status (0 done, 2 bad manifest, else failed) */
    char error[1200];      /* the first failure's message ("" when none) */
} app_campaign_entry;

/* The columns of campaign.csv, in order (docs/outputs.md). */
enum {
    CAMPAIGN_FOLDER = 0, CAMPAIGN_NAME, CAMPAIGN_STATUS, CAMPAIGN_ERROR, CAMPAIGN_ACTUATOR,
    CAMPAIGN_LENGTH_MM, CAMPAIGN_WIDTH_MM, CAMPAIGN_THICKNESS_MM, CAMPAIGN_OFFSET_MM,
    CAMPAIGN_DIAMETER_MM, CAMPAIGN_WAVEFORM, CAMPAIGN_PEAK_CURRENT_MA,
    CAMPAIGN_STROKE_TRACKED_MM, CAMPAIGN_STROKE_MODEL_MM, CAMPAIGN_ANGLE_TRACKED_DEG,
    CAMPAIGN_ANGLE_MODEL_DEG, CAMPAIGN_CONFIG_RMSE_MM, CAMPAIGN_EE_RMSE_MM, CAMPAIGN_STRAIN_RMSE,
    CAMPAIGN_SYNC_CONFIDENCE, CAMPAIGN_TRACKED_SHARE, CAMPAIGN_REPORT, CAMPAIGN_COLUMNS
};

/* A row as text cells, as campaign.csv holds them. */
typedef struct app_campaign_row {
    char cell[CAMPAIGN_COLUMNS][1280];
} app_campaign_row;

extern const char *const APP_CAMPAIGN_COLUMNS[CAMPAIGN_COLUMNS];

/* The row of entry `e` from its outputs; `campaign_dir` is OUT (the report
 * link is relative to it). Never fails: what cannot be read is NaN / "". */
void app_campaign_row_fill(const app_campaign_entry *e, const char *campaign_dir,
                           app_campaign_row *row);

/* The waveform kind of a current series (A): "step", "trapezoid", "sine",
 * "none" (no swing of 5 mA) or "other"; the rule is in app/campaign_row.c. */
const char *app_campaign_waveform(size_t n, const double *current_A);

/* Writes OUT/campaign.csv, campaign.md and the two figures for the n
 * entries of this run merged with the rows already in OUT/campaign.csv. */
int app_campaign_write(const char *out_dir, const app_campaign_entry *e, size_t n,
                       core_error *err);

#endif
