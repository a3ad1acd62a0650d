/* writer.c — H.264 output through FFmpeg's libx264 encoder, atomically,
 * and the synthetic test video used by the benchmarks. */
#include "capture.h"
#include "av.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct capture_writer {
    const capture_av_api *av;
    capture_av_writer *enc;
    uint8_t *frame;      /* the caller's frame copied here: rows 32-byte aligned, zero slack */
    size_t frame_stride;
    char path[4096];
    char tmp_path[4200];
    int temp_slot; /* core_temp_register: removed on SIGINT/SIGTERM */
    int width, height, channels;
    long frames;
};

/* "<dir>/.<name>.tmp.<pid>.<ext>": same folder (rename stays atomic), same
 * extension (FFmpeg picks the container from it). */
static void temporary_name(const char *path, char *out, size_t size)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    const char *ext = dot ? dot : "";
    int dir_len = (int)(base - path);
    int stem_len = (int)(dot ? dot - base : (long)strlen(base));
    snprintf(out, size, "%.*s.%.*s.tmp.%ld%s", dir_len, path, stem_len, base, (long)getpid(), ext);
}

void capture_write_options_defaults(capture_write_options *o)
{
    memset(o, 0, sizeof *o);
    o->crf = CAPTURE_DEFAULT_CRF;
    o->preset = CAPTURE_DEFAULT_PRESET;
}

/* x264's preset names (x264.h, x264_preset_names). */
static int known_preset(const char *p)
{
    static const char *const names[] = {"ultrafast", "superfast", "veryfast", "faster",
                                        "fast",      "medium",    "slow",     "slower",
                                        "veryslow",  "placebo"};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (!strcmp(p, names[i]))
            return 1;
    return 0;
}

int capture_write_options_check(const capture_write_options *o, core_error *err)
{
    if (o->crf < 0 || o->crf > 51)
        return core_error_set(err, CORE_EXIT_USAGE,
                              "CRF %d out of range (expected 0 = lossless .. 51)", o->crf);
    if (!o->preset || !known_preset(o->preset))
        return core_error_set(err, CORE_EXIT_USAGE,
                              "unknown x264 preset '%s' (expected ultrafast, superfast, "
                              "veryfast, faster, fast, medium, slow, slower, veryslow or placebo)",
                              o->preset ? o->preset : "");
    return 0;
}

capture_writer *capture_writer_open(const char *path, int width, int height, int channels,
                                    double container_fps, core_error *err)
{
    return capture_writer_open_with(path, width, height, channels, container_fps, NULL, err);
}

capture_writer *capture_writer_open_with(const char *path, int width, int height, int channels,
                                         double container_fps, const capture_write_options *opt,
                                         core_error *err)
{
    capture_write_options defaults;
    capture_write_options_defaults(&defaults);
    if (!opt)
        opt = &defaults;
    if (capture_write_options_check(opt, err)) {
        core_error_prefix(err, "%s: ", path);
        return NULL;
    }
    if (width <= 0 || height <= 0 || (channels != 1 && channels != 3) || !(container_fps > 0)) {
        core_error_set(err, CORE_EXIT_FAILURE,
                       "%s: bad video size %dx%d, channels %d or rate %g (expected positive "
                       "size, 1 or 3 channels, rate > 0)",
                       path, width, height, channels, container_fps);
        return NULL;
    }
    capture_writer *w = calloc(1, sizeof *w);
    if (!w) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        return NULL;
    }
    snprintf(w->path, sizeof w->path, "%s", path);
    temporary_name(path, w->tmp_path, sizeof w->tmp_path);
    w->temp_slot = core_temp_register(w->tmp_path);
    w->width = width;
    w->height = height;
    w->channels = channels;
    /* FFmpeg's SIMD colour conversion reads up to 32 bytes past the rows it
     * is given (trac.ffmpeg.org #6763). Reading the caller's neighbouring
     * heap bytes would make the encoded file depend on them, so every frame
     * goes through this zero-padded copy. */
    w->frame_stride = ((size_t)width * channels + 31) & ~(size_t)31;
    w->frame = calloc(w->frame_stride * (size_t)height + 64, 1);
    if (!w->frame) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        core_temp_unregister(w->temp_slot);
        free(w);
        return NULL;
    }
    char msg[512] = "";
    capture_av_encode enc = {opt->crf, opt->preset};
    if ((w->av = capture_av(msg, sizeof msg)))
        w->enc = w->av->writer_open(w->tmp_path, container_fps, width, height, channels, &enc, msg,
                                    sizeof msg);
    if (!w->enc) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot write H.264 video: %s", path, msg);
        remove(w->tmp_path);
        core_temp_unregister(w->temp_slot);
        free(w->frame);
        free(w);
        return NULL;
    }
    return w;
}

int capture_writer_write(capture_writer *w, const uint8_t *pixels, size_t stride,
                         core_error *err)
{
    size_t row = (size_t)w->width * w->channels;
    for (int y = 0; y < w->height; y++)
        memcpy(w->frame + (size_t)y * w->frame_stride, pixels + (size_t)y * stride, row);
    char msg[512] = "";
    if (w->av->writer_write(w->enc, w->frame, w->frame_stride, msg, sizeof msg) != 0)
        return core_error_set(err, CORE_EXIT_FAILURE, "%s: frame %ld: cannot encode: %s",
                              w->path, w->frames, msg);
    w->frames++;
    return 0;
}

int capture_writer_close(capture_writer *w, core_error *err)
{
    char msg[512] = "";
    int rc = 0;
    if (w->av->writer_close(w->enc, 1, msg, sizeof msg) != 0) {
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot finish the video: %s", w->path,
                            msg);
        remove(w->tmp_path);
    } else if (rename(w->tmp_path, w->path) != 0) {
        rc = core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot rename into place: %s",
                            w->path, strerror(errno));
        remove(w->tmp_path);
    }
    core_temp_unregister(w->temp_slot);
    free(w->frame);
    free(w);
    return rc;
}

void capture_writer_abort(capture_writer *w)
{
    if (!w)
        return;
    char msg[512];
    w->av->writer_close(w->enc, 0, msg, sizeof msg);
    remove(w->tmp_path);
    core_temp_unregister(w->temp_slot);
    free(w->frame);
    free(w);
}

void capture_test_spot_position(int width, int height, int n_spots, int j, long k,
                                double *x_px, double *y_px)
{
    double cx = width * (j + 1.0) / (n_spots + 1.0);
    double radius = 0.25 * height;
    double phase = 2.0 * M_PI * (0.003 * (double)k + (double)j / (n_spots > 0 ? n_spots : 1));
    *x_px = cx + 0.3 * radius * cos(phase);
    *y_px = 0.5 * height + radius * sin(phase);
}

/* A spot of radius 5 px with a smooth (anti-aliased) edge over a dim,
 * left-to-right lit background. */
static void draw_spot(uint8_t *img, int width, int height, double x0, double y0)
{
    const double r = 5.0;
    int xa = (int)floor(x0 - r - 2), xb = (int)ceil(x0 + r + 2);
    int ya = (int)floor(y0 - r - 2), yb = (int)ceil(y0 + r + 2);
    for (int y = ya < 0 ? 0 : ya; y <= yb && y < height; y++)
        for (int x = xa < 0 ? 0 : xa; x <= xb && x < width; x++) {
            double d = hypot(x - x0, y - y0);
            double cover = d < r - 0.5 ? 1.0 : d > r + 0.5 ? 0.0 : r + 0.5 - d;
            double v = img[(size_t)y * width + x] + cover * 200.0;
            img[(size_t)y * width + x] = (uint8_t)(v > 255 ? 255 : v);
        }
}

int capture_write_test_video(const char *path, int width, int height, long n_frames,
                             int n_spots, core_error *err)
{
    uint8_t *background = malloc((size_t)width * height);
    uint8_t *img = malloc((size_t)width * height);
    capture_writer *w = NULL;
    int rc = -1;
    if (!background || !img) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        goto done;
    }
    for (int y = 0; y < height; y++)
        for (int x = 0; x < width; x++)
            background[(size_t)y * width + x] =
                (uint8_t)(12.0 + 18.0 * x / width + 6.0 * sin(0.01 * y) + ((x * 7 + y * 13) % 5));
    w = capture_writer_open(path, width, height, 1, 30.0, err);
    if (!w)
        goto done;
    for (long k = 0; k < n_frames; k++) {
        memcpy(img, background, (size_t)width * height);
        for (int j = 0; j < n_spots; j++) {
            double x, y;
            capture_test_spot_position(width, height, n_spots, j, k, &x, &y);
            draw_spot(img, width, height, x, y);
        }
        if (capture_writer_write(w, img, (size_t)width, err))
            goto done;
    }
    rc = capture_writer_close(w, err);
    w = NULL;
done:
    capture_writer_abort(w);
    free(background);
    free(img);
    return rc;
}
