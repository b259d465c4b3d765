// The folders the tools write, read back through this module as the tracker's tests will read them:
// render_sequence (a few frames) and scripts/castle_to_tum.py (when visp-images-data is installed).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <stdlib.h>  // mkdtemp

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/evaluation/alignment.h"
#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum_folder.h"

using namespace ardrone_nav::core::evaluation;
namespace fs = std::filesystem;

namespace {

#ifndef ARDRONE_NAV_SOURCE_DIR
#define ARDRONE_NAV_SOURCE_DIR "."
#endif
#ifndef ARDRONE_NAV_TOOLS_DIR
#define ARDRONE_NAV_TOOLS_DIR "."
#endif

const char* kCastle = "/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu";

class FoldersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/test_evaluation_folders_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }
  static int run(const std::string& command) { return std::system((command + " > /dev/null 2>&1").c_str()); }
  std::string dir_;
};

TEST_F(FoldersTest, RenderSequenceFolderReadsBack) {
  const std::string tool = std::string(ARDRONE_NAV_TOOLS_DIR) + "/render_sequence";
  if (!fs::exists(tool)) GTEST_SKIP() << tool << " is not built";
  const std::string src = ARDRONE_NAV_SOURCE_DIR;
  const std::string out = dir_ + "/seq";
  ASSERT_EQ(run(tool + " --world " + src + "/worlds/room.yaml --trajectory " + src +
                "/test/data/trajectories/figure8_32s.tum --out " + out + " --start 10 --duration 0.1"),
            0);
  const auto folder = readTumFolder(out);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  ASSERT_EQ(folder.value().images.size(), 3u);
  EXPECT_DOUBLE_EQ(folder.value().images[0].time, 10.0);
  ASSERT_TRUE(folder.value().ground_truth.has_value());
  EXPECT_EQ(folder.value().ground_truth->size(), 3u);
  const cv::Mat image = cv::imread(folder.value().images[2].path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.type(), CV_8UC1);
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 360);
  const auto camera = readCameraYaml(out + "/camera.yaml");
  ASSERT_TRUE(camera.ok()) << camera.error().message;
  EXPECT_EQ(camera.value().camera_name, "ardrone_front");
  EXPECT_DOUBLE_EQ(camera.value().fx, 570.0);
  EXPECT_EQ(camera.value().distortion, (std::vector<double>{-0.52, 0.27, 0.0, 0.0, 0.0}));
  // The same calibration as the driver's default file.
  const auto config = readCameraYaml(src + "/config/ardrone_front.yaml");
  ASSERT_TRUE(config.ok());
  EXPECT_EQ(formatCameraYaml(camera.value()), formatCameraYaml(config.value()));
}

TEST_F(FoldersTest, CastleFolderReadsBack) {
  if (!fs::is_directory(kCastle)) GTEST_SKIP() << "visp-images-data is not installed";
  const std::string out = dir_ + "/castle";
  ASSERT_EQ(run("/usr/bin/python3 " + std::string(ARDRONE_NAV_SOURCE_DIR) + "/scripts/castle_to_tum.py --out " + out),
            0);
  const auto folder = readTumFolder(out);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  ASSERT_EQ(folder.value().images.size(), 40u);
  EXPECT_NEAR(folder.value().images[39].time, 39.0 / 30.0, 1e-6);
  ASSERT_TRUE(folder.value().ground_truth.has_value());
  const Trajectory& truth = *folder.value().ground_truth;
  ASSERT_EQ(truth.size(), 40u);
  const cv::Mat image = cv::imread(folder.value().images[0].path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.type(), CV_8UC1);
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 480);
  const auto camera = readCameraYaml(out + "/camera.yaml");
  ASSERT_TRUE(camera.ok()) << camera.error().message;
  EXPECT_EQ(camera.value().width, 640);
  EXPECT_EQ(camera.value().height, 480);
  EXPECT_DOUBLE_EQ(camera.value().fx, 700.0);
  EXPECT_DOUBLE_EQ(camera.value().cy, 240.0);
  // Castle-simu's camera travels on a straight line (position singular values 1.1 m and 2e-7 m): the positions
  // cannot fix the rotation about that line, so the ATE takes it from the orientations, and says so.
  const auto ate = absoluteTrajectoryError(truth, truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  EXPECT_TRUE(ate.value().rotation_from_orientations);
  EXPECT_LT(ate.value().rmse, 1e-9);
  AteOptions none;
  none.alignment = AlignmentKind::kNone;
  const auto same = absoluteTrajectoryError(truth, truth, none);
  ASSERT_TRUE(same.ok()) << same.error().message;
  EXPECT_EQ(same.value().pairs, 40u);
  EXPECT_EQ(same.value().rmse, 0.0);
}

}  // namespace
