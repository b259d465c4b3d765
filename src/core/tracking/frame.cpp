#include "ardrone_nav/core/tracking/frame.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

// 2x2 box average (PTAM's halfSample): level L+1 pixel p covers level L pixels 2p and 2p + 1.
void halfSample(const cv::Mat& in, cv::Mat& out) {
  out.create(in.rows / 2, in.cols / 2, CV_8UC1);
  for (int y = 0; y < out.rows; ++y) {
    const std::uint8_t* a = in.ptr<std::uint8_t>(2 * y);
    const std::uint8_t* b = in.ptr<std::uint8_t>(2 * y + 1);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < out.cols; ++x) {
      o[x] = static_cast<std::uint8_t>((a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1] + 2) >> 2);
    }
  }
}

void detectCorners(PyramidLevel& level, int threshold, int cell, int per_cell) {
  std::vector<cv::KeyPoint> keypoints;
  cv::FAST(level.image, keypoints, threshold, true, cv::FastFeatureDetector::TYPE_9_16);
  const cv::Mat& image = level.image;
  // Keep the strongest corners of each grid cell, and none within 4 px of the border (patch searches need room).
  const int border = 4;
  const int gx = (image.cols + cell - 1) / cell, gy = (image.rows + cell - 1) / cell;
  std::vector<std::vector<Corner>> cells(static_cast<std::size_t>(gx * gy));
  for (const cv::KeyPoint& k : keypoints) {
    const int x = static_cast<int>(k.pt.x), y = static_cast<int>(k.pt.y);
    if (x < border || y < border || x >= image.cols - border || y >= image.rows - border) continue;
    Corner c;
    c.x = static_cast<std::int16_t>(x);
    c.y = static_cast<std::int16_t>(y);
    c.score = k.response;
    cells[static_cast<std::size_t>((y / cell) * gx + x / cell)].push_back(c);
  }
  level.corners.clear();
  for (auto& c : cells) {
    if (static_cast<int>(c.size()) > per_cell) {
      std::nth_element(c.begin(), c.begin() + per_cell, c.end(),
                       [](const Corner& a, const Corner& b) { return a.score > b.score; });
      c.resize(static_cast<std::size_t>(per_cell));
    }
    level.corners.insert(level.corners.end(), c.begin(), c.end());
  }
  std::sort(level.corners.begin(), level.corners.end(),
            [](const Corner& a, const Corner& b) { return a.y != b.y ? a.y < b.y : a.x < b.x; });
  level.row_start.assign(static_cast<std::size_t>(image.rows + 1), 0);
  std::size_t i = 0;
  for (int r = 0; r <= image.rows; ++r) {
    while (i < level.corners.size() && level.corners[i].y < r) ++i;
    level.row_start[static_cast<std::size_t>(r)] = static_cast<int>(i);
  }
}

}  // namespace

void PyramidLevel::rowsRange(int y0, int y1, int& begin, int& end) const {
  const int rows = image.rows;
  y0 = std::max(0, y0);
  y1 = std::min(rows - 1, y1);
  if (y1 < y0) {
    begin = end = 0;
    return;
  }
  begin = row_start[static_cast<std::size_t>(y0)];
  end = row_start[static_cast<std::size_t>(y1 + 1)];
}

std::shared_ptr<const Frame> Frame::create(const cv::Mat& grey, double time, const FrameConfig& config) {
  std::shared_ptr<Frame> f(new Frame());
  f->time_ = time;
  CV_Assert(grey.type() == CV_8UC1 && !grey.empty());
  f->config_ = config;
  f->levels_[0].image = grey.clone();
  for (int l = 1; l < kPyramidLevels; ++l) halfSample(f->levels_[l - 1].image, f->levels_[l].image);
  // The small blurry image: the coarsest level shrunk to ~40 px wide, blurred, zero mean, unit RMS.
  const cv::Mat& top = f->levels_[kPyramidLevels - 1].image;
  const int w = std::max(8, config.small_image_width);
  const int h = std::max(6, static_cast<int>(std::lround(double(w) * top.rows / top.cols)));
  cv::Mat small;
  cv::resize(top, small, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  small.convertTo(small, CV_32F);
  cv::GaussianBlur(small, small, cv::Size(0, 0), config.small_image_blur);
  small -= cv::mean(small)[0];
  const double rms = std::sqrt(cv::mean(small.mul(small))[0]);
  if (rms > 1e-3) small /= rms; else small.setTo(0.0f);
  f->small_ = small;
  return f;
}

const PyramidLevel& Frame::level(int l) const {
  const auto i = static_cast<std::size_t>(l);
  std::call_once(detected_[i], [&] {
    const int cell = std::max(8, config_.grid_cell >> l);
    detectCorners(levels_[i], config_.fast_threshold[i], cell, config_.max_corners_per_cell);
    has_corners_[i] = true;
  });
  return levels_[i];
}

bool Frame::hasCorners(int l) const { return has_corners_[static_cast<std::size_t>(l)]; }

std::size_t Frame::cornerCount() const {
  std::size_t n = 0;
  for (int l = 0; l < kPyramidLevels; ++l) n += level(l).corners.size();
  return n;
}

double shiTomasiScore(const cv::Mat& image, int x, int y, int half) {
  if (x - half - 1 < 0 || y - half - 1 < 0 || x + half + 1 >= image.cols || y + half + 1 >= image.rows) return 0.0;
  // Integer sums, exact (|dx|, |dy| <= 255: a 7x7 window's sums stay below 2^22, any half up to 60 below 2^31),
  // and vectorised by the compiler: the mapper scores every corner of a new keyframe.
  std::int32_t sxx = 0, sxy = 0, syy = 0;
  for (int v = y - half; v <= y + half; ++v) {
    const std::uint8_t* row = image.ptr<std::uint8_t>(v);
    const std::uint8_t* up = image.ptr<std::uint8_t>(v - 1);
    const std::uint8_t* down = image.ptr<std::uint8_t>(v + 1);
    for (int u = x - half; u <= x + half; ++u) {
      const std::int32_t dx = std::int32_t(row[u + 1]) - row[u - 1];
      const std::int32_t dy = std::int32_t(down[u]) - up[u];
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
    }
  }
  const double n = double((2 * half + 1) * (2 * half + 1)) * 4.0;  // central differences are twice the gradient
  const double xx = sxx / n, xy = sxy / n, yy = syy / n;
  return 0.5 * (xx + yy - std::sqrt((xx - yy) * (xx - yy) + 4.0 * xy * xy));
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
