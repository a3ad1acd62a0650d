/* av_video.c — the FFmpeg side of capture/ (see av.h): demuxing and
 * decoding to 8-bit gray with libavformat/libavcodec, and H.264 writing
 * through libx264 with the caller's CRF and preset. */
#include "av.h"

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>

#ifdef __SSE2__
#include <emmintrin.h>
#endif
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* FFmpeg logs its reasons (e.g. "moov atom not found") instead of returning
 * them; the last error line of this thread is kept for our own message, and
 * nothing is printed. */
static _Thread_local char last_log[256];

static void log_callback(void *avcl, int level, const char *fmt, va_list vl)
{
    if (level > AV_LOG_ERROR)
        return;
    int prefix = 0;
    char line[256];
    av_log_format_line2(avcl, level, fmt, vl, line, sizeof line, &prefix);
    size_t n = strlen(line);
    while (n > 0 && (line[n - 1] == '\n' || line[n - 1] == '\r'))
        line[--n] = '\0';
    if (n > 0)
        snprintf(last_log, sizeof last_log, "%s", line);
}

static void fail(char *msg, size_t size, const char *what, int averr)
{
    char reason[AV_ERROR_MAX_STRING_SIZE] = "";
    if (averr)
        av_strerror(averr, reason, sizeof reason);
    snprintf(msg, size, "%s%s%s%s%s", what, averr ? ": " : "", reason, last_log[0] ? "; " : "",
             last_log);
    last_log[0] = '\0';
}

/* ------------------------------------------------------------------------ */
/* Reading                                                                  */
/* ------------------------------------------------------------------------ */

struct capture_av_video {
    AVFormatContext *fmt;
    AVCodecContext *dec;
    AVFrame *frame;
    AVPacket *pkt;
    struct SwsContext *sws; /* only for formats without a luma plane (RGB...) */
    uint8_t *rgb;           /* width x height x 3, for those */
    int stream, width, height;
    int pending;            /* `frame` holds the first frame, decoded by open */
    int demux_ended;        /* the container has no more packets; decoder drained */
    long container_frames;  /* st->nb_frames, -1 when unknown */
    long packets;           /* video packets demuxed (those the decoder shows) */
    long decoded;           /* frames the decoder returned */
    double time_base_s;
};

static void video_free(capture_av_video *v)
{
    if (!v)
        return;
    avformat_close_input(&v->fmt);
    avcodec_free_context(&v->dec);
    av_frame_free(&v->frame);
    av_packet_free(&v->pkt);
    sws_freeContext(v->sws);
    av_free(v->rgb);
    av_free(v);
}

/* The next decoded frame into v->frame: 1, 0 at the container's end, -1. */
static int decode_next(capture_av_video *v, char *msg, size_t size)
{
    for (;;) {
        int rc = avcodec_receive_frame(v->dec, v->frame);
        if (rc == 0) {
            v->decoded++;
            if (v->frame->decode_error_flags || (v->frame->flags & AV_FRAME_FLAG_CORRUPT)) {
                fail(msg, size, "the decoder found damaged data (concealed) in this frame", 0);
                return -1;
            }
            return 1;
        }
        if (rc == AVERROR_EOF) {
            if (v->container_frames > 0 && v->packets < v->container_frames) {
                char what[160];
                snprintf(what, sizeof what,
                         "the file ends after %ld of the %ld frames its container indexes "
                         "(truncated)",
                         v->packets, v->container_frames);
                fail(msg, size, what, 0);
                return -1;
            }
            if (v->decoded < v->packets) {
                char what[160];
                snprintf(what, sizeof what,
                         "the decoder returned %ld frames for %ld packets (damaged data)",
                         v->decoded, v->packets);
                fail(msg, size, what, 0);
                return -1;
            }
            return 0;
        }
        if (rc != AVERROR(EAGAIN)) {
            fail(msg, size, "decoding failed", rc);
            return -1;
        }
        if (v->demux_ended) { /* cannot happen: a drained decoder returns EOF */
            fail(msg, size, "decoder stalled after the end of the container", 0);
            return -1;
        }
        rc = av_read_frame(v->fmt, v->pkt);
        if (rc == AVERROR_EOF) {
            v->demux_ended = 1;
            avcodec_send_packet(v->dec, NULL);
            continue;
        }
        if (rc < 0) {
            fail(msg, size, "reading the container failed", rc);
            return -1;
        }
        if (v->pkt->stream_index == v->stream) {
            if (!(v->pkt->flags & AV_PKT_FLAG_DISCARD))
                v->packets++;
            rc = avcodec_send_packet(v->dec, v->pkt);
        }
        av_packet_unref(v->pkt);
        if (rc < 0 && rc != AVERROR(EAGAIN)) {
            fail(msg, size, "decoding failed", rc);
            return -1;
        }
    }
}

static void fourcc_text(unsigned code, char out[5])
{
    for (int i = 0; i < 4; i++) {
        char c = (char)((code >> (8 * i)) & 0xff);
        out[i] = (c >= 32 && c < 127) ? c : '\0';
    }
    out[4] = '\0';
    if (strlen(out) != 4)
        out[0] = '\0';
}

static capture_av_video *video_open(const char *path, int decoder_threads, capture_av_info *info,
                                    char *msg, size_t size)
{
    av_log_set_callback(log_callback);
    last_log[0] = '\0';
    capture_av_video *v = av_mallocz(sizeof *v);
    if (!v) {
        fail(msg, size, "out of memory", 0);
        return NULL;
    }
    const AVCodec *codec = NULL;
    int rc = avformat_open_input(&v->fmt, path, NULL, NULL);
    if (rc < 0) {
        fail(msg, size, "cannot be opened as a video or image sequence", rc);
        av_free(v);
        return NULL;
    }
    if ((rc = avformat_find_stream_info(v->fmt, NULL)) < 0 ||
        (rc = av_find_best_stream(v->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0)) < 0) {
        fail(msg, size, "no decodable video stream", rc);
        video_free(v);
        return NULL;
    }
    v->stream = rc;
    AVStream *st = v->fmt->streams[v->stream];
    v->time_base_s = av_q2d(st->time_base);
    v->container_frames = st->nb_frames > 0 ? (long)st->nb_frames : -1;
    v->dec = avcodec_alloc_context3(codec);
    v->frame = av_frame_alloc();
    v->pkt = av_packet_alloc();
    if (!v->dec || !v->frame || !v->pkt) {
        fail(msg, size, "out of memory", 0);
        video_free(v);
        return NULL;
    }
    avcodec_parameters_to_context(v->dec, st->codecpar);
    v->dec->thread_count = decoder_threads > 0 ? decoder_threads : 0;
    if ((rc = avcodec_open2(v->dec, codec, NULL)) < 0) {
        fail(msg, size, "cannot open the decoder", rc);
        video_free(v);
        return NULL;
    }
    if ((rc = decode_next(v, msg, size)) != 1) {
        if (rc == 0)
            fail(msg, size, "no frame could be decoded", 0);
        video_free(v);
        return NULL;
    }
    v->pending = 1;
    v->width = v->frame->width;
    v->height = v->frame->height;
    info->width = v->width;
    info->height = v->height;
    info->container_frames = v->container_frames;
    fourcc_text(st->codecpar->codec_tag, info->fourcc);
    return v;
}

/* Planar/semi-planar YUV or gray with an 8-bit luma plane of its own. */
static int has_luma_plane(enum AVPixelFormat f)
{
    const AVPixFmtDescriptor *d = av_pix_fmt_desc_get(f);
    return d && !(d->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_BITSTREAM |
                              AV_PIX_FMT_FLAG_HWACCEL)) &&
           d->comp[0].plane == 0 && d->comp[0].step == 1 && d->comp[0].depth == 8 &&
           d->comp[0].shift == 0 && d->comp[0].offset == 0;
}

/* lround((Y - 16) 255 / 219) clamped to 0..255, for every Y exactly (tested
 * against the formula), in 16-bit fixed point: v = 4 (Y - 16)+, then
 * (v 38155 / 2^16 + 1) / 2, so that SSE2 does 16 pixels in ten
 * instructions (0.09 ns per pixel, a quarter of the 32-bit loop the
 * compiler made of it). */
static inline uint8_t stretch_one(uint8_t y)
{
    unsigned v = (unsigned)(y < 16 ? 0 : y - 16) << 2;
    unsigned z = ((v * 38155u) >> 16) + 1;
    return (uint8_t)(z >> 1 > 255 ? 255 : z >> 1);
}

void capture_av_stretch_luma(const uint8_t *restrict src, uint8_t *restrict dst, size_t n)
{
    size_t x = 0;
#ifdef __SSE2__
    const __m128i k16 = _mm_set1_epi8(16), k = _mm_set1_epi16((short)38155);
    const __m128i one = _mm_set1_epi16(1), zero = _mm_setzero_si128();
    for (; x + 16 <= n; x += 16) {
        __m128i y = _mm_subs_epu8(_mm_loadu_si128((const __m128i *)(src + x)), k16);
        __m128i lo = _mm_slli_epi16(_mm_unpacklo_epi8(y, zero), 2);
        __m128i hi = _mm_slli_epi16(_mm_unpackhi_epi8(y, zero), 2);
        lo = _mm_srli_epi16(_mm_add_epi16(_mm_mulhi_epu16(lo, k), one), 1);
        hi = _mm_srli_epi16(_mm_add_epi16(_mm_mulhi_epu16(hi, k), one), 1);
        _mm_storeu_si128((__m128i *)(dst + x), _mm_packus_epi16(lo, hi)); /* > 255: 255 */
    }
#endif
    for (; x < n; x++)
        dst[x] = stretch_one(src[x]);
}

/* 1 when the frame's luma uses the full 0..255 range; limited-range video
 * (Y 16..235, the default for YUV) is stretched to it, as a viewer shows it. */
static int full_range(const AVFrame *f)
{
    return f->color_range == AVCOL_RANGE_JPEG || f->format == AV_PIX_FMT_GRAY8 ||
           f->format == AV_PIX_FMT_YUVJ420P || f->format == AV_PIX_FMT_YUVJ422P ||
           f->format == AV_PIX_FMT_YUVJ444P || f->format == AV_PIX_FMT_YUVJ440P;
}

static void luma_to_gray(const AVFrame *f, uint8_t *dst, size_t stride)
{
    int full = full_range(f);
    for (int y = 0; y < f->height; y++) {
        const uint8_t *src = f->data[0] + (ptrdiff_t)y * f->linesize[0];
        uint8_t *out = dst + (size_t)y * stride;
        if (full)
            memcpy(out, src, (size_t)f->width);
        else
            capture_av_stretch_luma(src, out, (size_t)f->width);
    }
}

/* Any other format: to RGB24, then Rec.601 luma in OpenCV's fixed point
 * (cvtColor's RGB2GRAY: 4899 R + 9617 G + 1868 B, >> 14, rounded). */
static int rgb_to_gray(capture_av_video *v, uint8_t *dst, size_t stride)
{
    const AVFrame *f = v->frame;
    v->sws = sws_getCachedContext(v->sws, f->width, f->height, f->format, f->width, f->height,
                                  AV_PIX_FMT_RGB24, SWS_POINT, NULL, NULL, NULL);
    if (!v->sws)
        return -1;
    if (!v->rgb && !(v->rgb = av_malloc((size_t)f->width * f->height * 3 + 64)))
        return -1;
    uint8_t *planes[4] = {v->rgb, NULL, NULL, NULL};
    int lines[4] = {f->width * 3, 0, 0, 0};
    sws_scale(v->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, planes, lines);
    for (int y = 0; y < f->height; y++) {
        const uint8_t *p = v->rgb + (size_t)y * f->width * 3;
        uint8_t *out = dst + (size_t)y * stride;
        for (int x = 0; x < f->width; x++, p += 3)
            out[x] = (uint8_t)((4899 * p[0] + 9617 * p[1] + 1868 * p[2] + 8192) >> 14);
    }
    return 0;
}

/* Runs until the next decoded frame is in v->frame and checked: 1, 0, -1. */
static int next_frame(capture_av_video *v, char *msg, size_t size)
{
    if (!v->pending) {
        int rc = decode_next(v, msg, size);
        if (rc != 1)
            return rc;
    }
    v->pending = 0;
    const AVFrame *f = v->frame;
    if (f->width != v->width || f->height != v->height) {
        snprintf(msg, size, "frame size changed within the video (%dx%d, then %dx%d)", v->width,
                 v->height, f->width, f->height);
        av_frame_unref(v->frame);
        return -1;
    }
    return 1;
}

static int video_read_gray(capture_av_video *v, uint8_t *dst, size_t stride,
                           capture_av_frame_info *fi, char *msg, size_t size)
{
    int rc = next_frame(v, msg, size);
    if (rc != 1)
        return rc;
    AVFrame *f = v->frame;
    if (has_luma_plane(f->format))
        luma_to_gray(f, dst, stride);
    else if (rgb_to_gray(v, dst, stride)) {
        snprintf(msg, size, "unsupported pixel format %s",
                 av_get_pix_fmt_name(f->format) ? av_get_pix_fmt_name(f->format) : "?");
        av_frame_unref(f);
        return -1;
    }
    int64_t pts = f->best_effort_timestamp;
    fi->container_time_s = pts == AV_NOPTS_VALUE ? NAN : (double)pts * v->time_base_s;
    av_frame_unref(f);
    return 1;
}

static int video_read_picture(capture_av_video *v, capture_av_picture *p, char *msg, size_t size)
{
    memset(p, 0, sizeof *p);
    int rc = next_frame(v, msg, size);
    if (rc != 1)
        return rc;
    AVFrame *f = v->frame, *held = av_frame_alloc();
    if (!held) {
        av_frame_unref(f);
        snprintf(msg, size, "out of memory");
        return -1;
    }
    int64_t pts = f->best_effort_timestamp;
    p->container_time_s = pts == AV_NOPTS_VALUE ? NAN : (double)pts * v->time_base_s;
    if (has_luma_plane(f->format)) {
        p->limited_range = !full_range(f);
        av_frame_move_ref(held, f); /* the decoder's buffer itself */
    } else {
        held->format = AV_PIX_FMT_GRAY8;
        held->width = f->width;
        held->height = f->height;
        int bad = av_frame_get_buffer(held, 0) < 0 ||
                  rgb_to_gray(v, held->data[0], (size_t)held->linesize[0]);
        if (bad)
            snprintf(msg, size, "unsupported pixel format %s",
                     av_get_pix_fmt_name(f->format) ? av_get_pix_fmt_name(f->format) : "?");
        av_frame_unref(f);
        if (bad) {
            av_frame_free(&held);
            return -1;
        }
    }
    p->luma = held->data[0];
    p->luma_stride = (size_t)held->linesize[0];
    p->frame = held;
    return 1;
}

static void picture_release(capture_av_picture *p)
{
    AVFrame *f = p->frame;
    av_frame_free(&f);
    p->frame = NULL;
    p->luma = NULL;
}

static void video_close(capture_av_video *v)
{
    video_free(v);
}

/* ------------------------------------------------------------------------ */
/* Writing                                                                  */
/* ------------------------------------------------------------------------ */

struct capture_av_writer {
    AVFormatContext *fmt;
    AVCodecContext *enc;
    AVStream *st;
    AVFrame *frame;
    AVPacket *pkt;
    struct SwsContext *sws; /* RGB input only */
    int channels;
    int64_t next_pts;
};

static void writer_free(capture_av_writer *w)
{
    if (!w)
        return;
    if (w->fmt && w->fmt->pb)
        avio_closep(&w->fmt->pb);
    avformat_free_context(w->fmt);
    avcodec_free_context(&w->enc);
    av_frame_free(&w->frame);
    av_packet_free(&w->pkt);
    sws_freeContext(w->sws);
    av_free(w);
}

static int open_encoder(capture_av_writer *w, double fps, int width, int height,
                        const capture_av_encode *e, char *msg, size_t size)
{
    const AVCodec *codec = avcodec_find_encoder_by_name("libx264");
    if (!codec) {
        fail(msg, size, "FFmpeg has no libx264 encoder here", 0);
        return -1;
    }
    if (!(w->enc = avcodec_alloc_context3(codec))) {
        fail(msg, size, "out of memory", 0);
        return -1;
    }
    AVRational rate = av_d2q(fps, 1000000);
    w->enc->width = width;
    w->enc->height = height;
    w->enc->time_base = av_inv_q(rate);
    w->enc->framerate = rate;
    w->enc->pix_fmt = AV_PIX_FMT_YUV420P;
    /* Gray frames are stored as full-range luma (all 256 levels kept); RGB
     * as ordinary limited-range Rec.601 video. */
    w->enc->color_range = w->channels == 1 ? AVCOL_RANGE_JPEG : AVCOL_RANGE_MPEG;
    /* One thread: the same frames give the same bytes on every run. */
    w->enc->thread_count = 1;
    w->enc->flags |= AV_CODEC_FLAG_BITEXACT;
    if (w->fmt->oformat->flags & AVFMT_GLOBALHEADER)
        w->enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    char crf[16];
    snprintf(crf, sizeof crf, "%d", e->crf);
    AVDictionary *opts = NULL;
    av_dict_set(&opts, "crf", crf, 0);
    av_dict_set(&opts, "preset", e->preset, 0);
    int rc = avcodec_open2(w->enc, codec, &opts);
    av_dict_free(&opts);
    if (rc < 0) {
        fail(msg, size, "cannot open libx264 with these settings", rc);
        return -1;
    }
    return 0;
}

static capture_av_writer *writer_open(const char *path, double fps, int width, int height,
                                      int channels, const capture_av_encode *e, char *msg,
                                      size_t size)
{
    av_log_set_callback(log_callback);
    last_log[0] = '\0';
    capture_av_writer *w = av_mallocz(sizeof *w);
    if (!w) {
        fail(msg, size, "out of memory", 0);
        return NULL;
    }
    w->channels = channels;
    int rc = avformat_alloc_output_context2(&w->fmt, NULL, NULL, path);
    if (rc < 0 || !w->fmt) {
        fail(msg, size, "no container format for this file extension", rc);
        writer_free(w);
        return NULL;
    }
    w->fmt->flags |= AVFMT_FLAG_BITEXACT; /* no library version strings in the file */
    if (open_encoder(w, fps, width, height, e, msg, size)) {
        writer_free(w);
        return NULL;
    }
    w->frame = av_frame_alloc();
    w->pkt = av_packet_alloc();
    w->st = avformat_new_stream(w->fmt, NULL);
    if (!w->frame || !w->pkt || !w->st) {
        fail(msg, size, "out of memory", 0);
        writer_free(w);
        return NULL;
    }
    w->frame->format = AV_PIX_FMT_YUV420P;
    w->frame->width = width;
    w->frame->height = height;
    w->frame->color_range = w->enc->color_range;
    avcodec_parameters_from_context(w->st->codecpar, w->enc);
    w->st->time_base = w->enc->time_base;
    if ((rc = av_frame_get_buffer(w->frame, 0)) < 0 ||
        (rc = avio_open(&w->fmt->pb, path, AVIO_FLAG_WRITE)) < 0 ||
        (rc = avformat_write_header(w->fmt, NULL)) < 0) {
        fail(msg, size, "cannot start the file", rc);
        writer_free(w);
        return NULL;
    }
    if (channels == 3 &&
        !(w->sws = sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height,
                                  AV_PIX_FMT_YUV420P, SWS_BICUBIC, NULL, NULL, NULL))) {
        fail(msg, size, "no RGB to YUV conversion", 0);
        writer_free(w);
        return NULL;
    }
    return w;
}

/* Sends `frame` (NULL: flush) and writes every packet the encoder returns. */
static int encode(capture_av_writer *w, AVFrame *frame, char *msg, size_t size)
{
    int rc = avcodec_send_frame(w->enc, frame);
    if (rc < 0) {
        fail(msg, size, "encoding failed", rc);
        return -1;
    }
    for (;;) {
        rc = avcodec_receive_packet(w->enc, w->pkt);
        if (rc == AVERROR(EAGAIN) || rc == AVERROR_EOF)
            return 0;
        if (rc < 0) {
            fail(msg, size, "encoding failed", rc);
            return -1;
        }
        /* One frame interval each: without it the muxer gives the last
         * frame no duration and its edit list leaves that frame out. */
        if (w->pkt->duration <= 0)
            w->pkt->duration = 1;
        av_packet_rescale_ts(w->pkt, w->enc->time_base, w->st->time_base);
        w->pkt->stream_index = w->st->index;
        rc = av_interleaved_write_frame(w->fmt, w->pkt);
        if (rc < 0) {
            fail(msg, size, "writing the file failed", rc);
            return -1;
        }
    }
}

static int writer_write(capture_av_writer *w, const uint8_t *pixels, size_t stride, char *msg,
                        size_t size)
{
    AVFrame *f = w->frame;
    int rc = av_frame_make_writable(f);
    if (rc < 0) {
        fail(msg, size, "out of memory", rc);
        return -1;
    }
    if (w->channels == 3) {
        const uint8_t *src[4] = {pixels, NULL, NULL, NULL};
        int lines[4] = {(int)stride, 0, 0, 0};
        sws_scale(w->sws, src, lines, 0, f->height, f->data, f->linesize);
    } else {
        av_image_copy_plane(f->data[0], f->linesize[0], pixels, (int)stride, f->width, f->height);
        int cw = (f->width + 1) / 2, ch = (f->height + 1) / 2;
        for (int y = 0; y < ch; y++) {
            memset(f->data[1] + (ptrdiff_t)y * f->linesize[1], 128, (size_t)cw);
            memset(f->data[2] + (ptrdiff_t)y * f->linesize[2], 128, (size_t)cw);
        }
    }
    f->pts = w->next_pts++;
    return encode(w, f, msg, size);
}

static int writer_close(capture_av_writer *w, int finish, char *msg, size_t size)
{
    int rc = 0;
    if (finish) {
        rc = encode(w, NULL, msg, size);
        int t = av_write_trailer(w->fmt);
        if (rc == 0 && t < 0) {
            fail(msg, size, "finishing the file failed", t);
            rc = -1;
        }
        if (rc == 0 && avio_closep(&w->fmt->pb) < 0) {
            fail(msg, size, "closing the file failed", 0);
            rc = -1;
        }
    }
    writer_free(w);
    return rc;
}

static const capture_av_api API = {
    video_open,  video_read_gray, video_read_picture, picture_release,
    video_close, writer_open,     writer_write,       writer_close,
};

const capture_av_api *capture_av(char *msg, size_t msg_size)
{
    (void)msg;
    (void)msg_size;
    return &API;
}
