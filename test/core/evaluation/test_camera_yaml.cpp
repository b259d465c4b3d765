// Camera calibration YAML (ROS camera_calibration format): the repository's own front-camera file, a round trip,
// and every refusal naming its field.
#include <gtest/gtest.h>

#include <cstdio>
#include <regex>
#include <string>

#include <unistd.h>  // close

#include "ardrone_nav/core/evaluation/camera_yaml.h"

using namespace ardrone_nav::core::evaluation;

namespace {

#ifndef ARDRONE_NAV_SOURCE_DIR
#define ARDRONE_NAV_SOURCE_DIR "."
#endif

const std::string kValid =
    "image_width: 640\n"
    "image_height: 360\n"
    "camera_name: ardrone_front\n"
    "camera_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [570.0, 0.0, 320.0, 0.0, 570.0, 180.0, 0.0, 0.0, 1.0]\n"
    "distortion_model: plumb_bob\n"
    "distortion_coefficients:\n"
    "  rows: 1\n"
    "  cols: 5\n"
    "  data: [-0.52, 0.27, 0.0, 0.0, 0.0]\n"
    "rectification_matrix:\n"
    "  rows: 3\n"
    "  cols: 3\n"
    "  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]\n"
    "projection_matrix:\n"
    "  rows: 3\n"
    "  cols: 4\n"
    "  data: [570.0, 0.0, 320.0, 0.0, 0.0, 570.0, 180.0, 0.0, 0.0, 0.0, 1.0, 0.0]\n";

std::string replaced(const std::string& from, const std::string& to) {
  const std::size_t at = kValid.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  std::string s = kValid;
  return s.replace(at, from.size(), to);
}

void expectError(const std::string& text, const std::string& prefix, const std::string& what) {
  const auto r = parseCameraYaml(text, "c.yaml");
  ASSERT_FALSE(r.ok()) << "parsed although invalid:\n" << text;
  EXPECT_EQ(r.error().message.rfind(prefix, 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
}

TEST(CameraYaml, ReadsTheFrontCameraFileOfThisRepository) {
  const auto r = readCameraYaml(std::string(ARDRONE_NAV_SOURCE_DIR) + "/config/ardrone_front.yaml");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const CameraCalibration& c = r.value();
  EXPECT_EQ(c.camera_name, "ardrone_front");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 360);
  EXPECT_DOUBLE_EQ(c.fx, 570.0);
  EXPECT_DOUBLE_EQ(c.fy, 570.0);
  EXPECT_DOUBLE_EQ(c.cx, 320.0);
  EXPECT_DOUBLE_EQ(c.cy, 180.0);
  EXPECT_EQ(c.distortion_model, "plumb_bob");
  EXPECT_EQ(c.distortion, (std::vector<double>{-0.52, 0.27, 0.0, 0.0, 0.0}));
}

TEST(CameraYaml, WritesWhatItReadsExactly) {
  CameraCalibration c;
  c.camera_name = "castle sim";  // needs quoting
  c.width = 641;
  c.height = 479;
  c.fx = 700.1234567890123;
  c.fy = 1.0 / 3.0;
  c.cx = 320.5;
  c.cy = 239.25;
  c.distortion_model = "rational_polynomial";
  c.distortion = {0.1, -0.2, 1e-5, -3e-6, 0.01, 0.02, -0.03, 1e-300};
  const auto back = parseCameraYaml(formatCameraYaml(c), "x");
  ASSERT_TRUE(back.ok()) << back.error().message << "\n" << formatCameraYaml(c);
  EXPECT_EQ(back.value().camera_name, c.camera_name);
  EXPECT_EQ(back.value().width, c.width);
  EXPECT_EQ(back.value().height, c.height);
  EXPECT_EQ(back.value().fx, c.fx);
  EXPECT_EQ(back.value().fy, c.fy);
  EXPECT_EQ(back.value().cx, c.cx);
  EXPECT_EQ(back.value().cy, c.cy);
  EXPECT_EQ(back.value().distortion_model, c.distortion_model);
  EXPECT_EQ(back.value().distortion, c.distortion);
  // The repository's file comes back as the same text, comments aside.
  const auto front = parseCameraYaml(kValid, "front");
  ASSERT_TRUE(front.ok());
  EXPECT_EQ(formatCameraYaml(front.value()), kValid);

  char path[] = "/tmp/test_evaluation_camera_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  ASSERT_FALSE(writeCameraYaml(path, c).has_value());
  const auto file = readCameraYaml(path);
  std::remove(path);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file.value().fx, c.fx);
  c.distortion.pop_back();
  const auto refused = writeCameraYaml("/tmp/never_written.yaml", c);
  ASSERT_TRUE(refused.has_value());
  EXPECT_NE(refused->message.find("distortion_coefficients: rational_polynomial has 8 coefficients, got 7"),
            std::string::npos)
      << refused->message;
}

TEST(CameraYaml, RefusesWhatItCannotRepresentNamingTheField) {
  expectError(replaced("image_width: 640\n", ""), "c.yaml:1: image_width: ", "missing");
  expectError(replaced("image_width: 640", "image_width: -640"), "c.yaml:1: image_width: ", "positive integer");
  expectError(replaced("image_height: 360", "image_height: 36.5"), "c.yaml:2: image_height: ", "positive integer");
  expectError(kValid + "binning_x: 1\n", "c.yaml:21: binning_x: ", "unknown field");
  expectError(replaced("0.0, 320.0, 0.0, 570.0", "0.5, 320.0, 0.0, 570.0"), "c.yaml:4: camera_matrix: ", "skew");
  expectError(replaced("180.0, 0.0, 0.0, 1.0]\ndistortion_model", "180.0, 0.0, 0.0, 2.0]\ndistortion_model"),
              "c.yaml:4: camera_matrix: ", "[fx 0 cx; 0 fy cy; 0 0 1]");
  expectError(replaced("[570.0, 0.0, 320.0, 0.0, 570.0, 180.0, 0.0, 0.0, 1.0]", "[570.0, 0.0, 320.0]"),
              "c.yaml:7: camera_matrix.data: ", "has 3 numbers, rows x cols is 9");
  expectError(replaced("[570.0, 0.0, 320.0, 0.0, 570.0, 180.0", "[570.0, 0.0, 320.0, 0.0, x, 180.0"),
              "c.yaml:7: camera_matrix.data[4]: ", "finite number");
  expectError(replaced("[570.0, 0.0, 320.0, 0.0, 570.0, 180.0", "[-570.0, 0.0, 320.0, 0.0, 570.0, 180.0"),
              "c.yaml:4: camera_matrix: ", "focal lengths must be positive");
  expectError(replaced("plumb_bob", "fisheye"), "c.yaml:8: distortion_model: ", "'fisheye' is not one of");
  expectError(replaced("cols: 5\n  data: [-0.52, 0.27, 0.0, 0.0, 0.0]", "cols: 4\n  data: [-0.52, 0.27, 0.0, 0.0]"),
              "c.yaml:9: distortion_coefficients: ", "expected 1 x 5, got 1 x 4");
  expectError(replaced("[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]", "[1.0, 0.0, 0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 1.0]"),
              "c.yaml:13: rectification_matrix: ", "must be the identity");
  expectError(replaced("[570.0, 0.0, 320.0, 0.0, 0.0,", "[570.0, 0.0, 320.0, -30.5, 0.0,"),
              "c.yaml:17: projection_matrix: ", "stereo pair");
  expectError(replaced("  rows: 3\n  cols: 4\n", "  rows: 3\n  cols: 4\n  step: 1\n"), "c.yaml:20: projection_matrix.step: ",
              "unknown field");
  expectError("image_width: [640\n", "c.yaml:", "not valid YAML");
  expectError("- 1\n- 2\n", "c.yaml:1: ", "expected a map");
  expectError(std::string("image_width: \xff\x00\x01", 16), "c.yaml", "");
}

}  // namespace
