// cv_shim.cpp — the OpenCV side of capture/ (see cv_shim.h). The only C++
// file of smalab: it wraps cv::VideoCapture / cv::VideoWriter behind a C
// interface and converts frames to 8-bit gray.
#include "cv_shim.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>

struct cv_shim_video {
    cv::VideoCapture cap;
    cv::Mat frame;
    bool pending = false; // `frame` holds a decoded frame not yet handed out
    int width = 0, height = 0;
};

struct cv_shim_writer {
    cv::VideoWriter writer;
    cv::Mat bgr;
    int width = 0, height = 0, channels = 1;
};

static void set_msg(char *msg, size_t size, const char *text)
{
    if (msg && size)
        std::snprintf(msg, size, "%s", text);
}

static void fourcc_text(double value, char out[5])
{
    unsigned code = static_cast<unsigned>(value);
    for (int i = 0; i < 4; i++) {
        char c = static_cast<char>((code >> (8 * i)) & 0xff);
        out[i] = (c >= 32 && c < 127) ? c : '\0';
    }
    out[4] = '\0';
    if (std::strlen(out) != 4)
        out[0] = '\0';
}

extern "C" cv_shim_video *cv_shim_video_open(const char *path, int *width, int *height,
                                             long *container_frames, char fourcc[5],
                                             char *msg, size_t msg_size)
{
    try {
        cv_shim_video *v = new cv_shim_video();
        // FFmpeg first (videos, and image sequences through its image2
        // demuxer); OpenCV's own image-sequence reader as the fallback.
        bool pattern = std::strchr(path, '%') != nullptr;
        if (!v->cap.open(path, cv::CAP_FFMPEG) && !(pattern && v->cap.open(path, cv::CAP_IMAGES))) {
            delete v;
            set_msg(msg, msg_size, "cannot be opened as a video or image sequence");
            return nullptr;
        }
        if (!v->cap.read(v->frame) || v->frame.empty()) {
            delete v;
            set_msg(msg, msg_size, "no frame could be decoded");
            return nullptr;
        }
        v->pending = true;
        v->width = v->frame.cols;
        v->height = v->frame.rows;
        *width = v->width;
        *height = v->height;
        double n = v->cap.get(cv::CAP_PROP_FRAME_COUNT);
        *container_frames = n > 0 ? static_cast<long>(n) : -1;
        fourcc_text(v->cap.get(cv::CAP_PROP_FOURCC), fourcc);
        return v;
    } catch (const std::exception &e) {
        set_msg(msg, msg_size, e.what());
        return nullptr;
    }
}

static int to_gray(const cv::Mat &src, uint8_t *dst, size_t stride, int width, int height)
{
    cv::Mat out(height, width, CV_8UC1, dst, stride);
    cv::Mat src8 = src;
    if (src.depth() != CV_8U)
        src.convertTo(src8, CV_8U, src.depth() == CV_16U ? 1.0 / 256.0 : 1.0);
    switch (src8.channels()) {
    case 1: src8.copyTo(out); break;
    case 3: cv::cvtColor(src8, out, cv::COLOR_BGR2GRAY); break;
    case 4: cv::cvtColor(src8, out, cv::COLOR_BGRA2GRAY); break;
    default: return -1;
    }
    return 0;
}

extern "C" int cv_shim_video_read_gray(cv_shim_video *v, uint8_t *dst, size_t stride, char *msg,
                                       size_t msg_size)
{
    try {
        // The first frame was decoded by open (to learn the size); hand it out first.
        if (!v->pending && (!v->cap.read(v->frame) || v->frame.empty()))
            return 0;
        v->pending = false;
        if (v->frame.cols != v->width || v->frame.rows != v->height) {
            set_msg(msg, msg_size, "frame size changed within the video");
            return -1;
        }
        if (to_gray(v->frame, dst, stride, v->width, v->height)) {
            set_msg(msg, msg_size, "unsupported pixel format");
            return -1;
        }
        return 1;
    } catch (const std::exception &e) {
        set_msg(msg, msg_size, e.what());
        return -1;
    }
}

extern "C" void cv_shim_video_close(cv_shim_video *v)
{
    try {
        delete v;
    } catch (...) {
    }
}

extern "C" cv_shim_writer *cv_shim_writer_open(const char *path, const char *fourcc, double fps,
                                               int width, int height, int channels, char *msg,
                                               size_t msg_size)
{
    try {
        cv_shim_writer *w = new cv_shim_writer();
        w->width = width;
        w->height = height;
        w->channels = channels;
        int code = cv::VideoWriter::fourcc(fourcc[0], fourcc[1], fourcc[2], fourcc[3]);
        bool ok = w->writer.open(path, cv::CAP_FFMPEG, code, fps, cv::Size(width, height),
                                 channels == 3);
        // Honoured by backends that support it; OpenCV 4.6's FFmpeg writer
        // ignores it and fixes x264 at CRF 23 (see writer.c).
        if (ok)
            w->writer.set(cv::VIDEOWRITER_PROP_QUALITY, 100.0);
        if (!ok || !w->writer.isOpened()) {
            delete w;
            set_msg(msg, msg_size, "OpenCV's FFmpeg writer cannot encode this FourCC here");
            return nullptr;
        }
        return w;
    } catch (const std::exception &e) {
        set_msg(msg, msg_size, e.what());
        return nullptr;
    }
}

extern "C" int cv_shim_writer_write(cv_shim_writer *w, const uint8_t *pixels, size_t stride,
                                    char *msg, size_t msg_size)
{
    try {
        int type = w->channels == 3 ? CV_8UC3 : CV_8UC1;
        cv::Mat in(w->height, w->width, type, const_cast<uint8_t *>(pixels), stride);
        if (w->channels == 3) {
            cv::cvtColor(in, w->bgr, cv::COLOR_RGB2BGR);
            w->writer.write(w->bgr);
        } else {
            w->writer.write(in);
        }
        return 0;
    } catch (const std::exception &e) {
        set_msg(msg, msg_size, e.what());
        return -1;
    }
}

extern "C" void cv_shim_writer_close(cv_shim_writer *w)
{
    try {
        if (w)
            w->writer.release();
        delete w;
    } catch (...) {
    }
}
