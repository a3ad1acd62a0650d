/* av.h — capture/'s internal interface to FFmpeg's libraries (av_video.c).
 * Not included outside capture/.
 *
 * The FFmpeg side is reached only through this table of functions, so that
 * it can live in a module of its own that is loaded on first use (the
 * libav* libraries and their dependencies are not needed by the subcommands
 * that never touch video). Every function reports failure through its
 * return value and `msg` (NUL-terminated, at most `msg_size` bytes). */
#ifndef SMALAB_CAPTURE_AV_H
#define SMALAB_CAPTURE_AV_H

#include <stddef.h>
#include <stdint.h>

typedef struct capture_av_video capture_av_video;
typedef struct capture_av_writer capture_av_writer;

/* What the container says about a video when it is opened. */
typedef struct capture_av_info {
    int width, height;      /* px, of the first decoded frame */
    long container_frames;  /* frames in the container's index; -1 when it has none */
    char fourcc[5];         /* the stream's codec tag ("avc1"), "" when none */
} capture_av_info;

/* One decode step's result besides the pixels. */
typedef struct capture_av_frame_info {
    double container_time_s; /* presentation time in the container, s; NaN when unknown */
} capture_av_frame_info;

/* A decoded picture, held by reference to the decoder's own buffer (no
 * copy): its luma plane, valid until picture_release. */
typedef struct capture_av_picture {
    const uint8_t *luma;    /* width x height 8-bit luma, rows luma_stride apart */
    size_t luma_stride;     /* bytes */
    int limited_range;      /* 1: Y 16..235 (capture_av_stretch_luma gives the gray);
                               0: full range, luma is the gray */
    double container_time_s; /* presentation time in the container, s; NaN when unknown */
    void *frame;            /* the AVFrame holding the buffer (owned) */
} capture_av_picture;

/* Encoder settings (H.264 through libx264). */
typedef struct capture_av_encode {
    int crf;            /* x264 constant rate factor, 0 (lossless) .. 51 */
    const char *preset; /* x264 preset name ("medium") */
} capture_av_encode;

typedef struct capture_av_api {
    /* Opens a video or image-sequence pattern and decodes its first frame.
     * `decoder_threads` 0 lets FFmpeg choose. */
    capture_av_video *(*video_open)(const char *path, int decoder_threads, capture_av_info *info,
                                    char *msg, size_t msg_size);
    /* Decodes the next frame into `dst` (height rows of width bytes, `stride`
     * apart) as 8-bit gray. 1 frame, 0 the container ended after all the
     * frames it indexes, -1 decoding failed (message says why). */
    int (*video_read_gray)(capture_av_video *v, uint8_t *dst, size_t stride,
                           capture_av_frame_info *fi, char *msg, size_t msg_size);
    /* Decodes the next frame and hands it over by reference (*p filled;
     * release it with picture_release, from any thread). Formats without a
     * luma plane of their own (RGB...) come converted to full-range gray.
     * Returns as video_read_gray. */
    int (*video_read_picture)(capture_av_video *v, capture_av_picture *p, char *msg,
                              size_t msg_size);
    void (*picture_release)(capture_av_picture *p); /* NULL frame: no-op */
    void (*video_close)(capture_av_video *v);

    /* Opens an H.264 writer; the container comes from `path`'s extension. */
    capture_av_writer *(*writer_open)(const char *path, double fps, int width, int height,
                                      int channels, const capture_av_encode *enc, char *msg,
                                      size_t msg_size);
    /* Encodes a gray (channels 1) or RGB (channels 3) frame. 0 ok, -1 error. */
    int (*writer_write)(capture_av_writer *w, const uint8_t *pixels, size_t stride, char *msg,
                        size_t msg_size);
    /* Flushes the encoder, finishes the file (when `finish`) and frees `w`.
     * 0 ok, -1 error. */
    int (*writer_close)(capture_av_writer *w, int finish, char *msg, size_t msg_size);
} capture_av_api;

/* The table; NULL with `msg` set when the FFmpeg side cannot be loaded. */
const capture_av_api *capture_av(char *msg, size_t msg_size);

/* Limited-range luma (Y 16..235) stretched to full range 0..255:
 * dst[x] = lround((src[x] - 16) 255 / 219) clamped, for n pixels. */
void capture_av_stretch_luma(const uint8_t *src, uint8_t *dst, size_t n);

#endif
