/* cv_shim.h — capture/'s internal C interface to OpenCV (cv_shim.cpp, the
 * project's only C++ file). Not included outside capture/.
 *
 * Every function catches OpenCV exceptions and reports failure through its
 * return value and `msg` (a NUL-terminated message of at most `msg_size`
 * bytes); no C++ exception crosses this interface. */
#ifndef SMALAB_CAPTURE_CV_SHIM_H
#define SMALAB_CAPTURE_CV_SHIM_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cv_shim_video cv_shim_video;

/* Opens a video or image-sequence pattern; on success fills the frame size,
 * the container's frame count (-1 unknown) and codec FourCC (5 bytes). */
cv_shim_video *cv_shim_video_open(const char *path, int *width, int *height,
                                  long *container_frames, char fourcc[5], char *msg,
                                  size_t msg_size);
/* Decodes the next frame into `dst` (height rows of width bytes, `stride`
 * apart) as 8-bit gray. 1 frame, 0 end, -1 error (frame size changed or
 * decoder failure). */
int cv_shim_video_read_gray(cv_shim_video *v, uint8_t *dst, size_t stride, char *msg,
                            size_t msg_size);
void cv_shim_video_close(cv_shim_video *v);

typedef struct cv_shim_writer cv_shim_writer;

/* Opens an FFmpeg writer for `path` with the FourCC `fourcc` ("avc1"). */
cv_shim_writer *cv_shim_writer_open(const char *path, const char *fourcc, double fps,
                                    int width, int height, int channels, char *msg,
                                    size_t msg_size);
/* Writes a gray (channels 1) or RGB (channels 3) frame. 0 ok, -1 error. */
int cv_shim_writer_write(cv_shim_writer *w, const uint8_t *pixels, size_t stride, char *msg,
                         size_t msg_size);
/* Finishes the file and frees `w`. */
void cv_shim_writer_close(cv_shim_writer *w);

#ifdef __cplusplus
}
#endif
#endif
