/* pipeline_overlay.c — OUT/overlay.mp4: the video with the tracked markers
 * and the model's beam drawn on every frame (`smalab run --overlay`).
 *
 * A second decoding pass after the model (why: pipeline_overlay.h). The
 * drawing itself is plot_overlay's; this file maps the model's beam-frame
 * mm back to image px and streams frames from the reader to the writer.
 */
#include "pipeline_overlay.h"

#include "capture.h"
#include "plot.h"
#include "tracking.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The model's centre line at frame k in image px: the clamp (beam-frame
 * origin), then the model at each marker's arc length, into bx/by (room
 * for `cap` points). Returns the number of points (0 when the frame is not
 * modelled). */
static size_t beam_line_px(const app_modelled *md, const tracking_calibration *cal, size_t k,
                           double *bx, double *by, size_t cap)
{
    if (!md || md->is_linear || !md->x_mm || k >= md->n_frames || md->n_markers + 1 > cap)
        return 0;
    size_t nm = md->n_markers;
    const double *x = md->x_mm + k * nm, *y = md->y_mm + k * nm;
    for (size_t j = 0; j < nm; j++)
        if (!isfinite(x[j]) || !isfinite(y[j]))
            return 0;
    tracking_beam_to_px(cal, 0, 0, &bx[0], &by[0]);
    for (size_t j = 0; j < nm; j++)
        tracking_beam_to_px(cal, x[j], y[j], &bx[j + 1], &by[j + 1]);
    return nm + 1;
}

typedef struct overlay_pass {
    capture_reader *rd;
    capture_writer *wr;
    plot_overlay *ov;
    unsigned char *rgb;
    double *mx, *my, *bx, *by;
} overlay_pass;

static void overlay_pass_free(overlay_pass *p)
{
    capture_writer_abort(p->wr); /* NULL after a successful close */
    capture_close(p->rd);
    plot_overlay_destroy(p->ov);
    free(p->rgb);
    free(p->mx);
    free(p->my);
    free(p->bx);
    free(p->by);
}

/* Opens the reader, the drawing and the buffers; the writer comes last. */
static int overlay_pass_open(overlay_pass *p, const core_recording *rec, const app_measured *m,
                             const char *path, double fps, core_error *err)
{
    p->rd = capture_open(rec->video_path, err);
    if (!p->rd)
        return -1;
    int w = capture_width(p->rd), h = capture_height(p->rd);
    if (w != m->width_px || h != m->height_px)
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "%s: frames are %dx%d px on the second pass, %dx%d on the first",
                              rec->video_path, w, h, m->width_px, m->height_px);
    size_t nm = m->markers->n_markers;
    p->ov = plot_overlay_create(w, h, err);
    if (!p->ov)
        return -1;
    p->rgb = malloc((size_t)w * h * 3);
    p->mx = malloc(nm * sizeof *p->mx);
    p->my = malloc(nm * sizeof *p->my);
    p->bx = malloc((nm + 1) * sizeof *p->bx);
    p->by = malloc((nm + 1) * sizeof *p->by);
    if (!p->rgb || !p->mx || !p->my || !p->bx || !p->by)
        return core_error_set(err, CORE_EXIT_FAILURE, "overlay: out of memory");
    p->wr = capture_writer_open(path, w, h, 3, fps, err);
    return p->wr ? 0 : -1;
}

/* Draws and writes frame f. */
static int overlay_frame(overlay_pass *p, const capture_frame *f, const app_measured *m,
                         const app_modelled *md, const tracking_calibration *cal, app_overlay_stats *st,
                         core_error *err)
{
    const core_marker_table *mt = m->markers;
    size_t k = (size_t)f->index, nm = mt->n_markers, n_marks = 0;
    if (k < mt->n_frames) { /* a frame the first pass did not see has no markers */
        memcpy(p->mx, mt->x_px + k * nm, nm * sizeof *p->mx);
        memcpy(p->my, mt->y_px + k * nm, nm * sizeof *p->my);
        n_marks = nm;
    }
    size_t n_beam = beam_line_px(md, cal, k, p->bx, p->by, nm + 1);
    st->frames_modelled += n_beam > 0;
    if (plot_overlay_draw(p->ov, f->gray, f->stride, n_marks, p->mx, p->my, n_beam, p->bx,
                          p->by, p->rgb, err) ||
        capture_writer_write(p->wr, p->rgb, (size_t)f->width * 3, err))
        return -1;
    st->frames++;
    return 0;
}

/* Every frame of the second pass, drawn and written. */
static int draw_all(overlay_pass *p, const core_recording *rec, const app_measured *m,
                    const app_modelled *md, const tracking_calibration *cal, app_overlay_stats *st,
                    core_error *err)
{
    char label[64];
    snprintf(label, sizeof label, "overlay %.50s", rec->name);
    core_progress prog;
    core_progress_start(&prog, label, (double)m->n_frames);
    capture_frame f;
    int got;
    while ((got = capture_read(p->rd, &f, err)) == 1) {
        if (overlay_frame(p, &f, m, md, cal, st, err))
            return -1;
        core_progress_update(&prog, (double)(f.index + 1));
    }
    core_progress_finish(&prog);
    if (got < 0)
        return -1;
    if ((size_t)st->frames != m->n_frames) /* the decoder disagrees with itself */
        fprintf(stderr,
                "smalab run: warning: %s: %ld frames decoded for the overlay, %zu when "
                "tracking; frames past %zu have no markers\n",
                rec->video_path, st->frames, m->n_frames, m->n_frames);
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int app_overlay_write(const core_recording *rec, const char *out_dir, const app_measured *m,
                      const app_modelled *md, app_overlay_stats *stats, core_error *err)
{
    memset(stats, 0, sizeof *stats);
    double t0 = now_s();
    char path[4200];
    if (app_path(path, sizeof path, out_dir, "overlay.mp4", err))
        return -1;
    double x0, y0;
    if (tracking_beam_to_px(m->calibration, 0, 0, &x0, &y0))
        return core_error_set(err, CORE_EXIT_FAILURE,
                              "overlay: the calibration's homography is singular");
    /* Real-time playback: the capture rate (of the first segment when the
     * camera changed rate during the recording). */
    stats->fps = capture_clock_fps(m->clock, 0);
    overlay_pass p;
    memset(&p, 0, sizeof p);
    int rc = overlay_pass_open(&p, rec, m, path, stats->fps, err);
    if (rc == 0)
        rc = draw_all(&p, rec, m, md, m->calibration, stats, err);
    if (rc == 0) {
        rc = capture_writer_close(p.wr, err);
        p.wr = NULL;
    }
    overlay_pass_free(&p);
    if (rc) {
        core_error_prefix(err, "overlay.mp4: ");
        return rc;
    }
    double seconds = now_s() - t0; /* stderr only: report.md stays byte-identical */
    fprintf(stderr, "%s: overlay.mp4: %ld frames in %.2f s (%.2f ms per frame)\n", rec->name,
            stats->frames, seconds, stats->frames ? 1e3 * seconds / stats->frames : 0.0);
    return 0;
}
