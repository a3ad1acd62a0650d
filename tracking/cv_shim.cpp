// cv_shim.cpp — the OpenCV side of tracking/ (see cv_shim.h): threshold,
// connected components and their moments, histograms. Only core and
// imgproc; every OpenCV call stays inside this file.
#include "cv_shim.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <vector>

struct trk_cv {
    cv::Mat tozero, labels, mask, masked, active;
    cv::Mat binary, stats, centroids; // trk_cv_label_centroids only
    std::vector<std::pair<long, trk_cv_component>> found; // (first pixel's raster index, it)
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

// Records region `o` (its bounding box the whole of `box`, corner at
// (ox, oy) in the image), keyed by its first pixel in raster order: the
// first non-zero one of the box's top row.
static void record(trk_cv *c, trk_cv_component &o, const cv::Mat &box, int ox, int oy)
{
    o.x0 = ox;
    o.y0 = oy;
    o.x1 = ox + box.cols - 1;
    o.y1 = oy + box.rows - 1;
    const uint8_t *top = box.ptr<uint8_t>(0);
    int first = 0;
    while (!top[first])
        first++;
    c->found.emplace_back(static_cast<long>(o.y0) * (1L << 32) + ox + first, o);
}

// The weighted centroid and weight of a region from the moments `v` of its
// thresholded-to-zero values and its pixels' count n and coordinate sums
// bx, by (box coordinates, corner at (ox, oy)). Sums of integers are exact
// in double, so the weighted centroid is exactly that of the pixel loop it
// replaces. 0 when the region holds no weight.
static int weigh(trk_cv_component &o, const cv::Moments &v, long long n, long long bx,
                 long long by, int ox, int oy, int threshold)
{
    double area = static_cast<double>(n);
    double weight = v.m00 - threshold * area; // sum of (value - threshold)
    if (!(weight > 0))
        return 0;
    o.wx = (v.m10 - threshold * static_cast<double>(bx) + ox * weight) / weight;
    o.wy = (v.m01 - threshold * static_cast<double>(by) + oy * weight) / weight;
    o.weight = weight;
    o.area = static_cast<int>(n);
    o.cx = ox + static_cast<double>(bx) / area;
    o.cy = oy + static_cast<double>(by) / area;
    return 1;
}

// Describes the region whose pixels are the non-zero ones of `mask` (0/255,
// the size of `w`, which holds their thresholded-to-zero values and zeros
// elsewhere), with its shape (second moments) and peak. The central
// moments come from integer sums in image coordinates: the same values
// whatever box the region was labelled in.
static void describe(trk_cv *c, const cv::Mat &w, const cv::Mat &mask, int ox, int oy,
                     int threshold)
{
    cv::Moments b = cv::moments(mask, false); // 255 x the region's pixel moments
    long long n = static_cast<long long>(b.m00 / 255);
    long long bx = static_cast<long long>(b.m10 / 255), by = static_cast<long long>(b.m01 / 255);
    trk_cv_component o;
    if (!weigh(o, cv::moments(w, false), n, bx, by, ox, oy, threshold))
        return;
    // n^2 mu = n sum(x^2) - sum(x)^2, exactly in integers, which a shift of
    // the box does not change.
    long long sxx = static_cast<long long>(b.m20 / 255), syy = static_cast<long long>(b.m02 / 255);
    long long sxy = static_cast<long long>(b.m11 / 255);
    double n2 = static_cast<double>(n) * static_cast<double>(n);
    o.mu20 = static_cast<double>(n * sxx - bx * bx) / n2;
    o.mu02 = static_cast<double>(n * syy - by * by) / n2;
    o.mu11 = static_cast<double>(n * sxy - bx * by) / n2;
    double peak = 0;
    cv::minMaxLoc(w, nullptr, &peak);
    o.peak = static_cast<int>(peak);
    record(c, o, mask, ox, oy);
}

// Describes the only region of the box `w` (its thresholded-to-zero
// values), without its shape: the count and coordinate sums of its pixels
// come from the labelling's statistics (`centroid` x `area`, rounded: the
// sums are integers), so no mask is made and no moments of one taken.
static void describe_plain(trk_cv *c, const cv::Mat &w, int area, const double *centroid,
                           int bx0, int by0, int ox, int oy, int threshold)
{
    long long n = area;
    long long bx = std::llround(centroid[0] * area) - static_cast<long long>(bx0) * n;
    long long by = std::llround(centroid[1] * area) - static_cast<long long>(by0) * n;
    trk_cv_component o;
    if (!weigh(o, cv::moments(w, false), n, bx, by, ox, oy, threshold))
        return;
    o.mu20 = o.mu02 = o.mu11 = NAN;
    o.peak = -1;
    record(c, o, w, ox, oy);
}

// Labels the box `tz` (thresholded to zero; its corner at (ox, oy)) with
// cv::connectedComponentsWithStats and describes each region of an
// accepted area on its own bounding box; with its shape when its area is
// at least shape_min_area (or other regions share its box).
static void label_box(trk_cv *c, const cv::Mat &tz, int ox, int oy, int threshold,
                      double min_area, double max_area, double shape_min_area)
{
    // 16-bit labels where they cannot run out: 8-connected regions are at
    // least one pixel apart.
    long most = static_cast<long>((tz.cols + 1) / 2) * ((tz.rows + 1) / 2);
    int n = cv::connectedComponentsWithStats(tz, c->labels, c->stats, c->centroids, 8,
                                             most < 65535 ? CV_16U : CV_32S);
    for (int i = 1; i < n; i++) {
        const int *st = c->stats.ptr<int>(i);
        if (st[cv::CC_STAT_AREA] < min_area || st[cv::CC_STAT_AREA] > max_area)
            continue;
        cv::Rect r(st[cv::CC_STAT_LEFT], st[cv::CC_STAT_TOP], st[cv::CC_STAT_WIDTH],
                   st[cv::CC_STAT_HEIGHT]);
        cv::Mat box = tz(r);
        if (n == 2) { // one region: the box's non-zero pixels
            if (st[cv::CC_STAT_AREA] < shape_min_area) {
                describe_plain(c, box, st[cv::CC_STAT_AREA], c->centroids.ptr<double>(i), r.x,
                               r.y, ox + r.x, oy + r.y, threshold);
                continue;
            }
            cv::threshold(box, c->mask, 0, 255, cv::THRESH_BINARY);
            describe(c, box, c->mask, ox + r.x, oy + r.y, threshold);
            continue;
        }
        cv::compare(c->labels(r), i, c->mask, cv::CMP_EQ);
        if (cv::countNonZero(box) != st[cv::CC_STAT_AREA]) { // others reach into its box
            cv::bitwise_and(box, c->mask, c->masked);
            box = c->masked;
        }
        describe(c, box, c->mask, ox + r.x, oy + r.y, threshold);
    }
}

// The bounding box of the non-zero pixels of `tz`, or a little more.
// OpenCV 4.6's boundingRect of a mask can put the right edge up to 2 px
// short (opencv#24217, fixed in 4.10: a row whose non-zero pixels all lie
// before its first 4-byte boundary); left, top and bottom are exact.
static cv::Rect bright_box(const cv::Mat &tz)
{
    cv::Rect r = cv::boundingRect(tz);
    if (!r.empty())
        r.width = std::min(r.width + 3, tz.cols - r.x);
    return r;
}

// Runs of non-zero entries of a 1-row or 1-column 8-bit vector.
static std::vector<std::pair<int, int>> runs_of(const cv::Mat &v)
{
    std::vector<std::pair<int, int>> runs;
    int n = static_cast<int>(v.total()), start = -1;
    for (int i = 0; i <= n; i++) {
        bool on = i < n && v.at<uint8_t>(i) != 0;
        if (on && start < 0)
            start = i;
        if (!on && start >= 0) {
            runs.emplace_back(start, i - start);
            start = -1;
        }
    }
    return runs;
}

// A large rectangle is labelled box by box: no 8-connected region crosses
// a row, or within a band of rows a column, without a pixel above the
// threshold, so cutting there is exact, and the (few, small) bright boxes
// are all OpenCV's labelling has to see.
static void label_rect(trk_cv *c, const cv::Mat &tz, int ox, int oy, int threshold,
                       double min_area, double max_area, double shape_min_area)
{
    if (tz.total() <= 64 * 64) {
        label_box(c, tz, ox, oy, threshold, min_area, max_area, shape_min_area);
        return;
    }
    c->active.create(tz.rows, 1, CV_8UC1);
    for (int y = 0; y < tz.rows; y++)
        c->active.at<uint8_t>(y) = cv::countNonZero(tz.row(y)) > 0;
    for (const auto &band : runs_of(c->active)) {
        cv::Mat rows = tz.rowRange(band.first, band.first + band.second), cols;
        cv::reduce(rows, cols, 0, cv::REDUCE_MAX);
        for (const auto &run : runs_of(cols))
            label_box(c, rows.colRange(run.first, run.first + run.second), ox + run.first,
                      oy + band.first, threshold, min_area, max_area, shape_min_area);
    }
}

extern "C" int trk_cv_components(trk_cv *c, const uint8_t *pix, int width, int height,
                                 size_t stride, int x0, int y0, int x1, int y1, int threshold,
                                 double min_area, double max_area, double shape_min_area,
                                 trk_cv_component *out, int max_out)
{
    try {
        cv::Mat roi = gray_view(pix, width, height, stride)(cv::Rect(x0, y0, x1 - x0 + 1,
                                                                     y1 - y0 + 1));
        cv::threshold(roi, c->tozero, threshold, 0, cv::THRESH_TOZERO);
        c->found.clear();
        // Only the box of the pixels above the threshold (for a marker in
        // its window, a tenth of it) goes on to the labelling.
        cv::Rect bright = bright_box(c->tozero);
        if (!bright.empty())
            label_rect(c, c->tozero(bright), x0 + bright.x, y0 + bright.y, threshold, min_area,
                       max_area, shape_min_area);
        std::sort(c->found.begin(), c->found.end(),
                  [](const auto &a, const auto &b) { return a.first < b.first; });
        int n_out = std::min(max_out, static_cast<int>(c->found.size()));
        for (int i = 0; i < n_out; i++)
            out[i] = c->found[i].second;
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
        // Every 4th row: plenty of samples for a histogram, a quarter of the work.
        cv::Mat image = gray_view(pix, width, (height + 3) / 4, 4 * stride), diff, hist;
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
