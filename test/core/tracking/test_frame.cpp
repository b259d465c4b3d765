// Frames: the pyramid (sizes, 2x2 averages), the corners of each level (sorted by row with a row index, away from
// the border, capped per grid cell), rowsRange, the small blurry image, and lazy corner detection, also when
// several threads ask for the same level at once.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ardrone_nav/core/tracking/frame.h"

using namespace ardrone_nav::core::tracking;

namespace {

// A busy image: uniform noise, lightly blurred so that FAST finds corners of every strength on every level.
cv::Mat texturedImage(int width, int height, std::uint64_t seed) {
  cv::Mat noise(height, width, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat out;
  cv::GaussianBlur(noise, out, cv::Size(0, 0), 1.2);
  cv::normalize(out, out, 0, 255, cv::NORM_MINMAX);
  return out;
}

}  // namespace

TEST(Frame, PyramidSizesAndTwoByTwoAverages) {
  for (const cv::Size size : {cv::Size(640, 360), cv::Size(641, 363), cv::Size(100, 75)}) {
    const cv::Mat grey = texturedImage(size.width, size.height, 1);
    const auto frame = Frame::create(grey, 2.5);
    EXPECT_EQ(frame->time(), 2.5);
    EXPECT_EQ(frame->width(), size.width);
    EXPECT_EQ(frame->height(), size.height);
    int w = size.width, h = size.height;
    for (int l = 0; l < kPyramidLevels; ++l) {
      const cv::Mat& image = frame->image(l);
      ASSERT_EQ(image.cols, w) << "level " << l;
      ASSERT_EQ(image.rows, h) << "level " << l;
      EXPECT_EQ(image.type(), CV_8UC1);
      EXPECT_TRUE(image.isContinuous());
      if (l > 0) {
        // Level l pixel (x, y) is the rounded mean of level l-1's pixels 2x..2x+1, 2y..2y+1.
        const cv::Mat& finer = frame->image(l - 1);
        int mismatches = 0;
        for (int y = 0; y < h; ++y) {
          for (int x = 0; x < w; ++x) {
            const int sum = finer.at<std::uint8_t>(2 * y, 2 * x) + finer.at<std::uint8_t>(2 * y, 2 * x + 1) +
                            finer.at<std::uint8_t>(2 * y + 1, 2 * x) + finer.at<std::uint8_t>(2 * y + 1, 2 * x + 1);
            mismatches += image.at<std::uint8_t>(y, x) != (sum + 2) / 4;
          }
        }
        EXPECT_EQ(mismatches, 0) << "level " << l;
      }
      w /= 2;
      h /= 2;
    }
  }
  // Level 0 is a copy: the caller's buffer may change afterwards.
  cv::Mat grey = texturedImage(64, 48, 2);
  const cv::Mat original = grey.clone();
  const auto frame = Frame::create(grey, 0.0);
  grey.setTo(0);
  EXPECT_EQ(cv::countNonZero(frame->image(0) != original), 0);
  // A non-continuous view (a region of a larger image) is accepted and copied.
  const cv::Mat big = texturedImage(200, 100, 3);
  const cv::Mat roi = big(cv::Rect(13, 7, 120, 80));
  const auto from_roi = Frame::create(roi, 0.0);
  EXPECT_EQ(cv::countNonZero(from_roi->image(0) != roi), 0);
  EXPECT_TRUE(from_roi->image(0).isContinuous());
}

// Corners on every level: sorted by (row, column), indexed by row_start, away from the border, no more than the
// cap in any grid cell; rowsRange gives the brute-force range for arbitrary (also out-of-image) row windows.
TEST(Frame, CornersSortedIndexedAndCapped) {
  FrameConfig config;
  config.max_corners_per_cell = 3;
  const auto frame = Frame::create(texturedImage(640, 360, 4), 0.0, config);
  std::mt19937 rng(5);
  int capped_cells = 0;
  for (int l = 0; l < kPyramidLevels; ++l) {
    const PyramidLevel& level = frame->level(l);
    const std::vector<Corner>& corners = level.corners;
    ASSERT_GT(corners.size(), 20u) << "level " << l;
    for (std::size_t i = 1; i < corners.size(); ++i) {
      const bool ordered = corners[i - 1].y < corners[i].y ||
                           (corners[i - 1].y == corners[i].y && corners[i - 1].x < corners[i].x);
      ASSERT_TRUE(ordered) << "level " << l << " corner " << i;
    }
    ASSERT_EQ(level.row_start.size(), static_cast<std::size_t>(level.image.rows + 1));
    for (int r = 0; r <= level.image.rows; ++r) {
      const auto first = std::find_if(corners.begin(), corners.end(), [r](const Corner& c) { return c.y >= r; });
      ASSERT_EQ(level.row_start[static_cast<std::size_t>(r)], first - corners.begin()) << "level " << l << " row " << r;
    }
    // The border that patch searches need, and the grid cap.
    const int cell = std::max(8, config.grid_cell >> l);
    std::map<std::pair<int, int>, int> per_cell;
    for (const Corner& c : corners) {
      EXPECT_GE(c.x, 4);
      EXPECT_GE(c.y, 4);
      EXPECT_LT(c.x, level.image.cols - 4);
      EXPECT_LT(c.y, level.image.rows - 4);
      ++per_cell[{c.x / cell, c.y / cell}];
    }
    for (const auto& [key, n] : per_cell) {
      EXPECT_LE(n, config.max_corners_per_cell) << "level " << l << " cell " << key.first << "," << key.second;
      capped_cells += n == config.max_corners_per_cell;
    }
    // rowsRange against counting.
    std::uniform_int_distribution<int> row(-20, level.image.rows + 20);
    for (int trial = 0; trial < 300; ++trial) {
      const int y0 = row(rng), y1 = row(rng);
      int begin = -1, end = -1;
      level.rowsRange(y0, y1, begin, end);
      ASSERT_LE(begin, end);
      int expected_begin = -1, expected_count = 0;
      for (std::size_t i = 0; i < corners.size(); ++i) {
        if (corners[i].y >= y0 && corners[i].y <= y1) {
          if (expected_begin < 0) expected_begin = static_cast<int>(i);
          ++expected_count;
        }
      }
      ASSERT_EQ(end - begin, expected_count) << "rows " << y0 << ".." << y1;
      if (expected_count > 0) {
        ASSERT_EQ(begin, expected_begin) << "rows " << y0 << ".." << y1;
      }
    }
  }
  // The texture has more corners than the cap allows: the cap is what limited them.
  EXPECT_GT(capped_cells, 100);
  // Scores are FAST responses: positive.
  for (const Corner& c : frame->level(0).corners) EXPECT_GT(c.score, 0.0f);
}

TEST(Frame, SmallBlurryImageIsZeroMeanUnitRms) {
  const auto frame = Frame::create(texturedImage(640, 360, 6), 0.0);
  const cv::Mat& small = frame->smallImage();
  ASSERT_EQ(small.type(), CV_32F);
  // 40 wide, the coarsest level's aspect (80 x 45).
  EXPECT_EQ(small.cols, 40);
  EXPECT_EQ(small.rows, 23);
  EXPECT_NEAR(cv::mean(small)[0], 0.0, 1e-5);
  EXPECT_NEAR(std::sqrt(cv::mean(small.mul(small))[0]), 1.0, 1e-5);
  // A darker, lower-contrast copy of a scene gives the same small image (it compares places, not exposures). The
  // scene has structure at the small image's scale (the noise texture above averages away to a few grey levels).
  cv::Mat coarse(9, 16, CV_8UC1), scene, darker;
  cv::randu(coarse, 0, 256);
  cv::resize(coarse, scene, cv::Size(640, 360), 0, 0, cv::INTER_CUBIC);
  scene.convertTo(darker, CV_8UC1, 0.5, 60.0);
  const cv::Mat a = Frame::create(scene, 0.0)->smallImage(), b = Frame::create(darker, 0.0)->smallImage();
  EXPECT_LT(cv::norm(a - b, cv::NORM_INF), 0.05);
  // A uniform image: all zero, not NaN.
  const auto blank = Frame::create(cv::Mat(360, 640, CV_8UC1, cv::Scalar(200)), 0.0);
  EXPECT_EQ(blank->smallImage().size(), small.size());
  EXPECT_EQ(cv::countNonZero(blank->smallImage() != 0.0f), 0);
  EXPECT_EQ(blank->level(0).corners.size(), 0u);
}

// Corners are detected on first use of a level only.
TEST(Frame, CornersAreDetectedLazily) {
  const auto frame = Frame::create(texturedImage(320, 240, 7), 0.0);
  for (int l = 0; l < kPyramidLevels; ++l) EXPECT_FALSE(frame->hasCorners(l)) << l;
  // The image alone does not detect.
  EXPECT_EQ(frame->image(2).cols, 80);
  EXPECT_FALSE(frame->hasCorners(2));
  const std::size_t n2 = frame->level(2).corners.size();
  EXPECT_GT(n2, 0u);
  EXPECT_TRUE(frame->hasCorners(2));
  EXPECT_FALSE(frame->hasCorners(0));
  EXPECT_FALSE(frame->hasCorners(1));
  EXPECT_FALSE(frame->hasCorners(3));
  // A second call returns the same level (no re-detection).
  EXPECT_EQ(&frame->level(2), &frame->level(2));
  EXPECT_EQ(frame->level(2).corners.size(), n2);
  // cornerCount() detects the rest.
  std::size_t total = 0;
  for (int l = 0; l < kPyramidLevels; ++l) total += frame->level(l).corners.size();
  EXPECT_EQ(frame->cornerCount(), total);
  for (int l = 0; l < kPyramidLevels; ++l) EXPECT_TRUE(frame->hasCorners(l)) << l;
}

// Several threads asking for the same level of a fresh frame at the same moment all get the one detection.
TEST(Frame, LazyDetectionIsThreadSafe) {
  const cv::Mat grey = texturedImage(640, 360, 8);
  const auto reference = Frame::create(grey, 0.0);
  const std::vector<Corner> expected = reference->level(0).corners;
  ASSERT_GT(expected.size(), 500u);
  constexpr int kThreads = 6;
  for (int round = 0; round < 10; ++round) {
    const auto frame = Frame::create(grey, 0.0);
    std::atomic<int> ready{0};
    std::vector<const PyramidLevel*> seen(kThreads, nullptr);
    std::vector<std::size_t> counts(kThreads, 0), totals(kThreads, 0);
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        // Start together, so that the calls overlap.
        ready.fetch_add(1);
        while (ready.load() < kThreads) std::this_thread::yield();
        const PyramidLevel& level = frame->level(0);
        seen[static_cast<std::size_t>(t)] = &level;
        counts[static_cast<std::size_t>(t)] = level.corners.size();
        // Half of them go on to the other levels, racing each other there too.
        if (t % 2 == 1) totals[static_cast<std::size_t>(t)] = frame->cornerCount();
      });
    }
    for (auto& th : threads) th.join();
    for (int t = 0; t < kThreads; ++t) {
      EXPECT_EQ(seen[static_cast<std::size_t>(t)], &frame->level(0)) << "round " << round << " thread " << t;
      EXPECT_EQ(counts[static_cast<std::size_t>(t)], expected.size()) << "round " << round << " thread " << t;
      if (t % 2 == 1) {
        EXPECT_EQ(totals[static_cast<std::size_t>(t)], reference->cornerCount())
            << "round " << round << " thread " << t;
      }
    }
    const std::vector<Corner>& got = frame->level(0).corners;
    ASSERT_EQ(got.size(), expected.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_TRUE(got[i].x == expected[i].x && got[i].y == expected[i].y && got[i].score == expected[i].score) << i;
    }
  }
}

TEST(Frame, ShiTomasiScore) {
  // A flat image scores 0, a straight edge ~0 (one eigenvalue), a corner > 0; the border gives 0.
  cv::Mat flat(40, 40, CV_8UC1, cv::Scalar(100));
  EXPECT_EQ(shiTomasiScore(flat, 20, 20), 0.0);
  cv::Mat edge = flat.clone();
  edge(cv::Rect(20, 0, 20, 40)).setTo(200);
  EXPECT_NEAR(shiTomasiScore(edge, 20, 20), 0.0, 1e-9);
  cv::Mat corner = flat.clone();
  corner(cv::Rect(20, 20, 20, 20)).setTo(200);
  EXPECT_GT(shiTomasiScore(corner, 20, 20), 100.0);
  EXPECT_EQ(shiTomasiScore(corner, 2, 20), 0.0);
  EXPECT_EQ(shiTomasiScore(corner, 20, 37), 0.0);
}
