/* reader.c — capture_open/capture_read: a decoding thread filling a ring
 * of frames ahead of the caller, so that decoding (one core) overlaps the
 * caller's processing (the other). The ring holds the decoder's own
 * pictures by reference (no copy); a limited-range video's gray is
 * stretched in the decoding thread, or, with gray_on_demand, only where
 * the caller asks (capture_frame_gray_rect). */
#include "capture.h"
#include "av.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define RING 4

enum slot_state { SLOT_FREE, SLOT_FILLED, SLOT_HELD };

typedef struct slot {
    enum slot_state state;
    capture_av_picture pic;
    long index;
    uint8_t *stretched; /* width x height at the reader's stride: the full-range gray of a
                           limited-range picture (NULL until needed) */
} slot;

struct capture_reader {
    char path[4096];
    const capture_av_api *av;
    capture_av_video *video;
    int width, height;
    size_t stride;     /* of the stretched frames */
    long container_frames;
    char fourcc[5];
    int gray_on_demand;
    slot slots[RING];
    int next_fill, next_take, held; /* ring positions; held = -1 when none */
    long decoded, returned;
    int finished;  /* decoder reached the end (or failed) */
    int failed;    /* decoder error; message in `error` */
    int stopping;  /* close requested */
    int allow_truncated;
    char error[512];
    char truncation[5200]; /* "" unless a failure ended the video (allow_truncated) */
    pthread_t thread;
    int thread_started;
    pthread_mutex_t lock;
    pthread_cond_t changed;
};

/* The gray of a limited-range picture, stretched into the slot's buffer. */
static int stretch_slot(capture_reader *r, slot *sl)
{
    if (!sl->stretched && !(sl->stretched = malloc(r->stride * (size_t)r->height)))
        return -1;
    for (int y = 0; y < r->height; y++)
        capture_av_stretch_luma(sl->pic.luma + (size_t)y * sl->pic.luma_stride,
                                sl->stretched + (size_t)y * r->stride, (size_t)r->width);
    return 0;
}

static void *decode_loop(void *arg)
{
    capture_reader *r = arg;
    pthread_mutex_lock(&r->lock);
    for (;;) {
        while (!r->stopping && r->slots[r->next_fill].state != SLOT_FREE)
            pthread_cond_wait(&r->changed, &r->lock);
        if (r->stopping)
            break;
        slot *sl = &r->slots[r->next_fill];
        pthread_mutex_unlock(&r->lock);
        char msg[512] = "";
        int rc = r->av->video_read_picture(r->video, &sl->pic, msg, sizeof msg);
        if (rc == 1 && sl->pic.limited_range && !r->gray_on_demand && stretch_slot(r, sl)) {
            r->av->picture_release(&sl->pic);
            snprintf(msg, sizeof msg, "out of memory");
            rc = -1;
        }
        pthread_mutex_lock(&r->lock);
        if (rc == 1) {
            sl->index = r->decoded++;
            sl->state = SLOT_FILLED;
            r->next_fill = (r->next_fill + 1) % RING;
        } else {
            r->finished = 1;
            if (rc < 0) {
                r->failed = 1;
                snprintf(r->error, sizeof r->error, "%s", msg);
            }
        }
        pthread_cond_broadcast(&r->changed);
        if (r->finished)
            break;
    }
    pthread_mutex_unlock(&r->lock);
    return NULL;
}

void capture_read_options_defaults(capture_read_options *o)
{
    memset(o, 0, sizeof *o);
}

capture_reader *capture_open(const char *path, core_error *err)
{
    return capture_open_with(path, NULL, err);
}

capture_reader *capture_open_with(const char *path, const capture_read_options *opt,
                                  core_error *err)
{
    capture_read_options defaults;
    capture_read_options_defaults(&defaults);
    if (!opt)
        opt = &defaults;
    struct stat st;
    /* A pattern ("%05d") names no single file; only plain paths are checked. */
    if (!strchr(path, '%') && stat(path, &st) != 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: video not found", path);
        return NULL;
    }
    capture_reader *r = calloc(1, sizeof *r);
    if (!r) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        return NULL;
    }
    snprintf(r->path, sizeof r->path, "%s", path);
    r->allow_truncated = opt->allow_truncated;
    r->gray_on_demand = opt->gray_on_demand;
    char msg[512] = "";
    if (!(r->av = capture_av(msg, sizeof msg))) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot read video: %s", path, msg);
        free(r);
        return NULL;
    }
    capture_av_info info;
    memset(&info, 0, sizeof info);
    r->video = r->av->video_open(path, opt->decoder_threads, &info, msg, sizeof msg);
    r->width = info.width;
    r->height = info.height;
    r->container_frames = info.container_frames;
    memcpy(r->fourcc, info.fourcc, sizeof r->fourcc);
    if (!r->video) {
        core_error_set(err, CORE_EXIT_FAILURE,
                       "%s: unreadable video (%s); expected a video FFmpeg decodes or an "
                       "image-sequence pattern such as frames/%%05d.png",
                       path, msg);
        free(r);
        return NULL;
    }
    r->stride = ((size_t)r->width + 63) & ~(size_t)63;
    r->held = -1;
    if (pthread_mutex_init(&r->lock, NULL) != 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: out of memory", path);
        r->av->video_close(r->video);
        free(r);
        return NULL;
    }
    pthread_cond_init(&r->changed, NULL);
    if (pthread_create(&r->thread, NULL, decode_loop, r) != 0) {
        core_error_set(err, CORE_EXIT_FAILURE, "%s: cannot start the decoding thread", path);
        capture_close(r);
        return NULL;
    }
    r->thread_started = 1;
    return r;
}

int capture_read(capture_reader *r, capture_frame *f, core_error *err)
{
    if (r->held >= 0) /* the caller is done with the previous frame */
        r->av->picture_release(&r->slots[r->held].pic);
    pthread_mutex_lock(&r->lock);
    if (r->held >= 0) {
        r->slots[r->held].state = SLOT_FREE;
        r->held = -1;
        pthread_cond_broadcast(&r->changed);
    }
    while (r->slots[r->next_take].state != SLOT_FILLED && !r->finished)
        pthread_cond_wait(&r->changed, &r->lock);
    int rc;
    if (r->slots[r->next_take].state == SLOT_FILLED) {
        slot *sl = &r->slots[r->next_take];
        sl->state = SLOT_HELD;
        r->held = r->next_take;
        r->next_take = (r->next_take + 1) % RING;
        memset(f, 0, sizeof *f);
        f->luma = sl->pic.luma;
        f->luma_stride = sl->pic.luma_stride;
        f->luma_limited = sl->pic.limited_range;
        if (!f->luma_limited) {
            f->gray = f->luma;
            f->stride = f->luma_stride;
        } else if (!r->gray_on_demand) {
            f->gray = sl->stretched;
            f->stride = r->stride;
        }
        f->width = r->width;
        f->height = r->height;
        f->index = sl->index;
        f->container_time_s = sl->pic.container_time_s;
        r->returned++;
        rc = 1;
    } else if (r->failed && r->allow_truncated) {
        snprintf(r->truncation, sizeof r->truncation, "%s: frame %ld: cannot decode: %s",
                 r->path, r->decoded, r->error);
        rc = 0;
    } else if (r->failed) {
        core_error_set(err, CORE_EXIT_FAILURE,
                       "%s: frame %ld: cannot decode: %s (frames 0-%ld were read)",
                       r->path, r->decoded, r->error, r->decoded - 1);
        rc = -1;
    } else {
        rc = 0;
    }
    pthread_mutex_unlock(&r->lock);
    return rc;
}

const char *capture_truncation(const capture_reader *r) { return r->truncation; }
int capture_width(const capture_reader *r) { return r->width; }
int capture_height(const capture_reader *r) { return r->height; }
long capture_frames_read(const capture_reader *r) { return r->returned; }
long capture_container_frame_count(const capture_reader *r) { return r->container_frames; }
const char *capture_codec_fourcc(const capture_reader *r) { return r->fourcc; }

void capture_close(capture_reader *r)
{
    if (!r)
        return;
    if (r->thread_started) {
        pthread_mutex_lock(&r->lock);
        r->stopping = 1;
        pthread_cond_broadcast(&r->changed);
        pthread_mutex_unlock(&r->lock);
        pthread_join(r->thread, NULL);
    }
    for (int i = 0; i < RING; i++) {
        r->av->picture_release(&r->slots[i].pic);
        free(r->slots[i].stretched);
    }
    r->av->video_close(r->video);
    pthread_cond_destroy(&r->changed);
    pthread_mutex_destroy(&r->lock);
    free(r);
}

void capture_frame_gray_rect(const capture_frame *f, int x, int y, int w, int h, uint8_t *dst,
                             size_t dst_stride)
{
    /* A small rectangle of a frame another core decoded: its rows are
     * fetched all at once (one memory latency, not one per row). */
    for (int row = 0; row < h; row++) {
        const uint8_t *src = f->luma + (size_t)(y + row) * f->luma_stride + (size_t)x;
        __builtin_prefetch(src);
        __builtin_prefetch(src + w - 1);
    }
    for (int row = 0; row < h; row++) {
        const uint8_t *src = f->luma + (size_t)(y + row) * f->luma_stride + (size_t)x;
        uint8_t *out = dst + (size_t)row * dst_stride;
        if (f->luma_limited)
            capture_av_stretch_luma(src, out, (size_t)w);
        else
            memcpy(out, src, (size_t)w);
    }
}

void capture_frame_pixels(void *frame, int x, int y, int w, int h, uint8_t *dst,
                          size_t dst_stride)
{
    capture_frame_gray_rect(frame, x, y, w, h, dst, dst_stride);
}
