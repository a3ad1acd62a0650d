/* capture.h — video in and out, the Edgertronic sidecar, and the frame clock.
 *
 * Reading: `capture_open` opens any video FFmpeg decodes (Edgertronic H.264
 * .mov, .mp4, .avi...) or an image-sequence pattern ("frames/%05d.png"), and
 * `capture_read` streams it as 8-bit gray frames (colour is converted), one
 * at a time. A second thread decodes ahead into a ring of four frames, so
 * decoding overlaps the caller's processing; memory is constant in the
 * length of the video. The ring holds the decoder's own pictures (no copy):
 * full-range video is handed over as decoded; limited-range video (most
 * cameras' H.264) is stretched to full range, whole frames in the decoding
 * thread, or, with `gray_on_demand`, only the parts the caller asks for.
 *
 * Time: a video's container frame rate and timestamps are playback values
 * (an Edgertronic file plays at 30 fps whatever it was filmed at) and are
 * never used. Capture time comes from a `capture_clock`: built from the
 * camera's sidecar `<video basename>.txt` (`capture_clock_for_video`), or
 * from the manifest's `capture_fps` when there is no sidecar. Frame k is
 * exposed over one shutter time centred on `capture_clock_time(clk, k)`.
 *
 * Writing: `capture_writer_*` writes H.264 (libx264, CRF and preset of the
 * caller's choice) in a .mov (or any container FFmpeg knows from the
 * extension) from gray or RGB frames, atomically (temporary name, renamed
 * on close).
 *
 * Both go through FFmpeg's own libraries (libavformat, libavcodec,
 * libswscale). `capture_sidecar_write`
 * writes a sidecar in the Edgertronic layout.
 *
 * Errors are returned through core_error (core/core.h) and name the file
 * and, when reading, the frame.
 */
#ifndef SMALAB_CAPTURE_H
#define SMALAB_CAPTURE_H

#include "core.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------ */
/* Reading video                                                            */
/* ------------------------------------------------------------------------ */

typedef struct capture_reader capture_reader;

/* One decoded frame. Its pixels belong to the reader's ring and stay valid
 * until the next capture_read or capture_close on the same reader. */
typedef struct capture_frame {
    const uint8_t *gray; /* width x height 8-bit full-range luminance, rows `stride` bytes
                          * apart; NULL for a limited-range video read with
                          * gray_on_demand (then capture_frame_gray_rect) */
    int width, height;   /* px */
    size_t stride;       /* bytes between rows of `gray` (>= width) */
    const uint8_t *luma; /* the decoder's own luma plane (never NULL), rows luma_stride
                          * bytes apart: `gray` itself for full-range video */
    size_t luma_stride;
    int luma_limited;    /* 1: `luma` is limited range (Y 16..235), gray = its stretch */
    long index;          /* 0-based frame index in presentation order */
    double container_time_s; /* the container's presentation time, s (a playback
                              * value, informative only); NaN when it has none */
} capture_frame;

/* How to decode. */
typedef struct capture_read_options {
    int decoder_threads; /* FFmpeg decoder threads; 0 lets FFmpeg choose (one per
                          * core + 1). A caller that runs several readers at
                          * once shares the cores out (app: -j). */
    int allow_truncated; /* 1: a decoding failure at frame N ends the video there
                          * (capture_read returns 0, capture_truncation says
                          * why); 0: it is an error (-1) */
    int gray_on_demand;  /* 1: a limited-range video's frames are not stretched whole
                          * (capture_frame.gray NULL): the caller takes the gray of the
                          * parts it reads with capture_frame_gray_rect. 0: every
                          * frame's `gray` is whole. */
} capture_read_options;

/* Defaults: decoder_threads 0, allow_truncated 0, gray_on_demand 0. */
void capture_read_options_defaults(capture_read_options *o);

/* Opens `path` (a video file or an image-sequence pattern with a printf
 * "%0Nd") and starts decoding ahead. NULL with `err` set (naming the file)
 * when it does not exist or cannot be decoded. Close with capture_close. */
capture_reader *capture_open(const char *path, core_error *err);
/* The same with options (`opt` NULL: the defaults). */
capture_reader *capture_open_with(const char *path, const capture_read_options *opt,
                                  core_error *err);

/* The next frame: 1 and `*f` filled; 0 when the container ended after
 * every frame it indexes; -1 with `err` naming the file and the frame when
 * decoding failed at that frame (damaged data, or a file that ends before
 * the frames its container lists: truncated). After -1 no more frames
 * come; capture_frames_read says how many were good. */
int capture_read(capture_reader *r, capture_frame *f, core_error *err);

/* The full-range gray of the rectangle x .. x+w-1, y .. y+h-1 of frame `f`
 * (inside it) into `dst` (h rows of w bytes, `dst_stride` apart): the
 * values `gray` holds there when read without gray_on_demand. */
void capture_frame_gray_rect(const capture_frame *f, int x, int y, int w, int h, uint8_t *dst,
                             size_t dst_stride);
/* The same with the frame passed as `void *` (const capture_frame *): the
 * shape of a pixels-on-demand callback (tracking_feed_pixels). */
void capture_frame_pixels(void *frame, int x, int y, int w, int h, uint8_t *dst,
                          size_t dst_stride);

/* With allow_truncated, after capture_read returned 0: "" when the
 * container ended after all its frames, else why the video was cut
 * ("VIDEO: frame N: cannot decode: ..."; frames 0..N-1 were returned). */
const char *capture_truncation(const capture_reader *r);

/* Frame size, px (known from capture_open on). */
int capture_width(const capture_reader *r);
int capture_height(const capture_reader *r);

/* Frames returned by capture_read so far; after it returned 0, the
 * decoded frame count of the whole video. */
long capture_frames_read(const capture_reader *r);

/* The container's own frame count estimate (-1 when unknown). Informative
 * only: the decoded count is the truth. */
long capture_container_frame_count(const capture_reader *r);

/* The codec FourCC the decoder reports ("avc1", "h264", "mp4v"...), as a
 * NUL-terminated 4-character string ("" when unknown). */
const char *capture_codec_fourcc(const capture_reader *r);

/* Stops the decoding thread and frees everything. NULL is a no-op. */
void capture_close(capture_reader *r);

/* ------------------------------------------------------------------------ */
/* Writing video                                                            */
/* ------------------------------------------------------------------------ */

typedef struct capture_writer capture_writer;

#define CAPTURE_DEFAULT_CRF 23        /* x264's own default (and OpenCV 4.6's fixed value) */
#define CAPTURE_DEFAULT_PRESET "medium"

/* x264 quality. Encoding is single-threaded, so that the same frames give
 * a byte-identical file. */
typedef struct capture_write_options {
    int crf;            /* constant rate factor: 0 lossless .. 51; lower = better */
    const char *preset; /* x264 preset (speed vs size at the same quality):
                         * ultrafast .. medium .. placebo; not owned */
} capture_write_options;

/* Defaults: CAPTURE_DEFAULT_CRF, CAPTURE_DEFAULT_PRESET. */
void capture_write_options_defaults(capture_write_options *o);
/* 0, or status 2 with a message when the CRF or the preset is not valid. */
int capture_write_options_check(const capture_write_options *o, core_error *err);

/* Opens `path` for H.264 (FourCC avc1) at the container rate `container_fps`
 * (a playback value; samples use 30), frames `width` x `height` px (even)
 * with `channels` 1 (gray, stored as full-range luma) or 3 (RGB, byte order
 * R, G, B, stored as limited-range Rec.601 4:2:0), with the default
 * quality. The video is written under a temporary name in the same folder
 * and appears under `path` only on capture_writer_close. NULL with `err`
 * set when the encoder is missing. */
capture_writer *capture_writer_open(const char *path, int width, int height, int channels,
                                    double container_fps, core_error *err);
/* The same with x264 options (`opt` NULL: the defaults). */
capture_writer *capture_writer_open_with(const char *path, int width, int height, int channels,
                                         double container_fps, const capture_write_options *opt,
                                         core_error *err);

/* Appends one frame: `height` rows of `width * channels` bytes, rows
 * `stride` bytes apart. */
int capture_writer_write(capture_writer *w, const uint8_t *pixels, size_t stride,
                         core_error *err);

/* Finishes the file and renames it into place; frees `w` in every case. */
int capture_writer_close(capture_writer *w, core_error *err);

/* Discards the partly written file and frees `w`. NULL is a no-op. */
void capture_writer_abort(capture_writer *w);

/* Writes a synthetic H.264 test video of `n_frames` gray frames of
 * `width` x `height` px to `path`: a dark, unevenly lit background with
 * `n_spots` bright round spots moving on circles (deterministic, no RNG).
 * Used by the benchmarks (bench/capture, bench/tracking) and tests. Spot j
 * at frame k is centred at capture_test_spot_position(). */
int capture_write_test_video(const char *path, int width, int height, long n_frames,
                             int n_spots, core_error *err);
/* The true centre (px) of spot `j` at frame `k` of capture_write_test_video. */
void capture_test_spot_position(int width, int height, int n_spots, int j, long k,
                                double *x_px, double *y_px);

/* ------------------------------------------------------------------------ */
/* The Edgertronic sidecar: a generic label -> (value, unit) map            */
/* ------------------------------------------------------------------------ */

/* One `Label:<TAB>value<TAB>unit` line. */
typedef struct capture_sidecar_entry {
    char label[96];  /* without the trailing ':' ("Frame Rate") */
    char value[96];  /* as written ("1/500", "100", "2020-09-01 16:19:49") */
    char unit[32];   /* as written ("fps", "s", ""), "" when absent */
    double number;   /* value as a number: "1/500" -> 0.002; NaN when not numeric */
    int group;       /* 0-based group; blank lines separate groups */
    size_t line;     /* 1-based line in the file (0 when built in code) */
} capture_sidecar_entry;

typedef struct capture_sidecar {
    size_t n, capacity;
    capture_sidecar_entry *entries; /* owned; in file order */
    char path[4096];                /* the file it was read from ("" otherwise) */
} capture_sidecar;

/* Empty map (no allocation until the first add). */
void capture_sidecar_init(capture_sidecar *sc);
void capture_sidecar_free(capture_sidecar *sc);

/* Parses sidecar text of `len` bytes (LF or CRLF). Lines that are not
 * `Label: value [unit]` (tab or space separated) are errors naming
 * `name`:line; unknown labels are kept. `sc` is initialised by the call. */
int capture_sidecar_parse(const char *text, size_t len, const char *name, capture_sidecar *sc,
                          core_error *err);

/* Reads and parses the file at `path`. */
int capture_sidecar_read(const char *path, capture_sidecar *sc, core_error *err);

/* The first entry whose label equals `label` ignoring case and a trailing
 * ':'; NULL when absent. */
const capture_sidecar_entry *capture_sidecar_find(const capture_sidecar *sc, const char *label);

/* Appends an entry; `group` as in capture_sidecar_entry. */
int capture_sidecar_add(capture_sidecar *sc, int group, const char *label, const char *value,
                        const char *unit, core_error *err);

/* Writes `sc` as an Edgertronic sidecar (`Label:\tvalue\tunit`, blank line
 * between groups, LF) to `path` atomically. */
int capture_sidecar_write(const capture_sidecar *sc, const char *path, core_error *err);

/* The sidecar path of a video: same folder, extension replaced by ".txt". */
void capture_sidecar_path(const char *video_path, char *out, size_t out_size);

/* ------------------------------------------------------------------------ */
/* The frame clock                                                          */
/* ------------------------------------------------------------------------ */

#define CAPTURE_MAX_SEGMENTS 4

/* A run of frames filmed at one capture rate. */
typedef struct capture_rate_segment {
    long first_frame;    /* index of its first frame */
    long n_frames;       /* frames in it; the last segment is open-ended (LONG_MAX) */
    double fps;          /* capture rate, frames per second */
    double start_time_s; /* capture time of its first frame's exposure centre */
} capture_rate_segment;

typedef struct capture_clock {
    size_t n_segments;
    capture_rate_segment segments[CAPTURE_MAX_SEGMENTS];
    double shutter_s;  /* exposure time, s; 0 when unknown (then 1/fps is assumed by users) */
    long frame_count;  /* the sidecar's `Frame count:`; -1 when not given */
    int width, height; /* the sidecar's Horizontal/Vertical, px; 0 when not given */
    char source[4200]; /* where the rate came from ("x.txt" or "capture_fps") */
} capture_clock;

/* Builds the clock from a parsed sidecar: `Frame Rate:` (one rate) or the
 * `Pre-trigger / Post-trigger 1 / Post-trigger 2 Frame Rate:` entries with
 * their `... Duration:` (s), in that order; segments with zero duration are
 * dropped. Error (status 1) naming file:line, the value and the limit when
 * no rate is found; a rate is outside 0.1 ... 1e7 fps; a Duration is beyond
 * 0 ... 86400 s or has no Frame Rate; the multi-rate lines lack the
 * Post-trigger 1 Frame Rate; a single `Frame Rate:` beside them disagrees
 * with a segment; the Shutter is longer than the shortest frame interval;
 * `Frame count`, `Horizontal` or `Vertical` is not a whole number within
 * 1e12 frames / 65536 px. */
int capture_clock_from_sidecar(const capture_sidecar *sc, capture_clock *clk, core_error *err);

/* A single-rate clock (no sidecar: the manifest's capture_fps); status 2
 * when `fps` is outside 0.1 ... 1e7. */
int capture_clock_constant(double fps, capture_clock *clk, core_error *err);

/* The clock of `video_path`: its sidecar when present, else `manifest_fps`
 * when > 0, else an error (status 2) saying that the sidecar is missing and
 * capture_fps is required. */
int capture_clock_for_video(const char *video_path, double manifest_fps, capture_clock *clk,
                            core_error *err);

/* Capture time (s, from frame 0's exposure centre) of fractional frame
 * index `frame`; per segment for multi-rate clocks. */
double capture_clock_time(const capture_clock *clk, double frame);
/* The inverse: the fractional frame index at capture time `time_s`. */
double capture_clock_frame(const capture_clock *clk, double time_s);
/* The capture rate in effect at frame `frame`, fps. */
double capture_clock_fps(const capture_clock *clk, double frame);

/* Compares the sidecar's `Frame count:` with the decoded count. Returns 0
 * when they agree or the sidecar gave none; returns 1 and writes a warning
 * naming both numbers to `warning` when they differ. Call it at the end of
 * reading. */
int capture_clock_check_count(const capture_clock *clk, long decoded, const char *video_path,
                              char *warning, size_t warning_size);
/* Compares the sidecar's `Horizontal` x `Vertical` with the decoded frame
 * size (px): 0 when they agree or the sidecar gave none; 1 and a warning
 * naming both sizes when they differ (a sidecar of another video, or a
 * video cropped or scaled after capture). */
int capture_clock_check_size(const capture_clock *clk, int width, int height,
                             const char *video_path, char *warning, size_t warning_size);

#ifdef __cplusplus
}
#endif
#endif /* SMALAB_CAPTURE_H */
