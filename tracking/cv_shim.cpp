// cv_shim.cpp — the OpenCV side of tracking/ (see cv_shim.h): threshold,
// connected components and their moments, histograms. Only core and
// imgproc; every OpenCV call stays inside this file.
#include "cv_shim.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <exception>
#include <mutex>
#include <vector>

struct trk_cv {
    cv::Mat binary, labels, stats, centroids, mask, masked;
    std::vector<std::pair<long, int>> order; // (first pixel's raster index, label)
};

extern "C" trk_cv *trk_cv_create(void)
{
    static std::once_flag once;
    try {
        std::call_once(once, [] { cv::setNumThreads(1); });
        return new trk_cv();
    } catch (const std::exception &) {
        return nullptr;
    }
}

extern "C" void trk_cv_destroy(trk_cv *cv)
{
    delete cv;
}

static cv::Mat gray_view(const uint8_t *pix, int width, int height, size_t stride)
{
    return cv::Mat(height, width, CV_8UC1, const_cast<uint8_t *>(pix), stride);
}

// Labels in the raster order of their first pixel, whatever order the
// labelling algorithm (and its thread count) produced them in.
static void raster_order(trk_cv *c, int n)
{
    c->order.clear();
    for (int i = 1; i < n; i++) {
        const int *st = c->stats.ptr<int>(i);
        int y = st[cv::CC_STAT_TOP], x = st[cv::CC_STAT_LEFT];
        const int *row = c->labels.ptr<int>(y);
        while (row[x] != i)
            x++;
        c->order.emplace_back(static_cast<long>(y) * c->labels.cols + x, i);
    }
    std::sort(c->order.begin(), c->order.end());
}

// Moments of label `i` inside its bounding box `box` (window coordinates),
// whose corner is at (ox, oy) in the image.
static bool describe(trk_cv *c, const cv::Mat &roi, int threshold, int i, const cv::Rect &box,
                     int ox, int oy, trk_cv_component *out)
{
    cv::compare(c->labels(box), i, c->mask, cv::CMP_EQ);
    c->masked.create(box.size(), CV_8UC1);
    c->masked.setTo(0);
    cv::subtract(roi(box), cv::Scalar(threshold), c->masked, c->mask); // value - threshold
    cv::Moments w = cv::moments(c->masked, false);
    if (!(w.m00 > 0))
        return false;
    cv::Moments b = cv::moments(c->mask, true);
    double peak = 0;
    cv::minMaxLoc(roi(box), nullptr, &peak, nullptr, nullptr, c->mask);
    // Integer sums are exact in double: shift them to image coordinates
    // before dividing, so the centroid does not depend on the window.
    out->wx = (w.m10 + ox * w.m00) / w.m00;
    out->wy = (w.m01 + oy * w.m00) / w.m00;
    out->weight = w.m00;
    out->mu20 = b.mu20 / b.m00;
    out->mu02 = b.mu02 / b.m00;
    out->mu11 = b.mu11 / b.m00;
    out->peak = static_cast<int>(peak);
    return true;
}

extern "C" int trk_cv_components(trk_cv *c, const uint8_t *pix, int width, int height,
                                 size_t stride, int x0, int y0, int x1, int y1, int threshold,
                                 double min_area, double max_area, trk_cv_component *out,
                                 int max_out)
{
    try {
        cv::Mat roi = gray_view(pix, width, height, stride)(cv::Rect(x0, y0, x1 - x0 + 1,
                                                                     y1 - y0 + 1));
        cv::threshold(roi, c->binary, threshold, 255, cv::THRESH_BINARY);
        int n = cv::connectedComponentsWithStats(c->binary, c->labels, c->stats, c->centroids,
                                                 8, CV_32S);
        raster_order(c, n);
        int n_out = 0;
        for (const auto &entry : c->order) {
            if (n_out >= max_out)
                break;
            int i = entry.second;
            const int *st = c->stats.ptr<int>(i);
            int area = st[cv::CC_STAT_AREA];
            if (area < min_area || area > max_area)
                continue;
            cv::Rect box(st[cv::CC_STAT_LEFT], st[cv::CC_STAT_TOP], st[cv::CC_STAT_WIDTH],
                         st[cv::CC_STAT_HEIGHT]);
            trk_cv_component *o = out + n_out;
            if (!describe(c, roi, threshold, i, box, x0 + box.x, y0 + box.y, o))
                continue;
            o->x0 = x0 + box.x;
            o->y0 = y0 + box.y;
            o->x1 = o->x0 + box.width - 1;
            o->y1 = o->y0 + box.height - 1;
            o->area = area;
            o->cx = x0 + c->centroids.at<double>(i, 0);
            o->cy = y0 + c->centroids.at<double>(i, 1);
            n_out++;
        }
        return n_out;
    } catch (const std::exception &) {
        return -1;
    }
}

extern "C" int trk_cv_label_centroids(trk_cv *c, const uint8_t *pix, int width, int height,
                                      size_t stride, int threshold, double *cx, double *cy,
                                      int max_out)
{
    try {
        cv::threshold(gray_view(pix, width, height, stride), c->binary, threshold, 255,
                      cv::THRESH_BINARY);
        int n = cv::connectedComponentsWithStats(c->binary, c->labels, c->stats, c->centroids,
                                                 8, CV_32S);
        for (int i = 1; i < n && i <= max_out; i++) {
            cx[i - 1] = c->centroids.at<double>(i, 0);
            cy[i - 1] = c->centroids.at<double>(i, 1);
        }
        return n - 1;
    } catch (const std::exception &) {
        return -1;
    }
}

extern "C" int trk_cv_histograms(const uint8_t *pix, int width, int height, size_t stride,
                                 double values[256], double neighbour_diffs[256])
{
    try {
        cv::Mat image = gray_view(pix, width, height, stride), diff, hist;
        const int channel = 0, bins = 256;
        const float range[] = {0, 256};
        const float *ranges[] = {range};
        cv::calcHist(&image, 1, &channel, cv::Mat(), hist, 1, &bins, ranges);
        for (int v = 0; v < 256; v++)
            values[v] = hist.at<float>(v);
        std::fill(neighbour_diffs, neighbour_diffs + 256, 0.0);
        if (width < 2)
            return 0;
        cv::absdiff(image.colRange(1, width), image.colRange(0, width - 1), diff);
        cv::calcHist(&diff, 1, &channel, cv::Mat(), hist, 1, &bins, ranges);
        for (int d = 0; d < 256; d++)
            neighbour_diffs[d] = hist.at<float>(d);
        return 0;
    } catch (const std::exception &) {
        return -1;
    }
}
