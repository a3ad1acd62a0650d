/* pipeline_overlay.h — `smalab run --overlay` (app/pipeline_overlay.c) and
 * the pipeline entry that takes run options. Internal to app/.
 *
 * The overlay is a SECOND decoding pass over the video, run after the
 * model: the model's beam at a frame needs the sync result (the LED onset
 * found over the whole first pass, and the log offset), so it is not known
 * while the first pass decodes. Drawing in the first pass would mean
 * keeping every decoded frame until the sync is known — the whole
 * recording in memory (a 640 x 512, 100 fps, 25 s video is 820 MB of gray
 * frames) — which the pipeline never does.
 */
#ifndef SMALAB_APP_PIPELINE_OVERLAY_H
#define SMALAB_APP_PIPELINE_OVERLAY_H

#include "app.h"
#include "core.h"

/* What `smalab run` was asked for beyond the defaults. */
typedef struct app_run_options {
    int overlay; /* 1: also write OUT/overlay.mp4 (--overlay) */
    app_video_options video; /* decoder threads, --allow-truncated */
} app_run_options;

/* app_pipeline_run with options (`opt` NULL = defaults). */
int app_pipeline_run_with(const core_recording *rec, const char *out_dir,
                          const app_run_options *opt, app_run_summary *sum);

/* What the overlay pass did. */
typedef struct app_overlay_stats {
    long frames;          /* frames written (= frames decoded) */
    long frames_modelled; /* of them, frames with the model's beam drawn */
    double fps;           /* container rate of overlay.mp4: the capture rate at frame 0 */
} app_overlay_stats;

/* Writes OUT/overlay.mp4 (H.264, RGB): every frame of rec's video decoded
 * again, with the tracked markers of `m` (sky-blue rings) and, for a beam
 * actuator, the model's centre line of `md` (vermillion: the clamp, then
 * the model at each marker's arc length, in image px through the inverse
 * of the tracking calibration). `md` may be NULL (model not run); frames
 * the model does not cover (outside the power log) show the markers only;
 * a linear actuator shows its markers only. Atomic: nothing is left at
 * OUT/overlay.mp4 on failure. Progress on stderr. */
int app_overlay_write(const core_recording *rec, const char *out_dir, const app_measured *m,
                      const app_modelled *md, app_overlay_stats *stats, core_error *err);

#endif
