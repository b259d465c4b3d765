// TUM trajectory files: parsing (comments, any whitespace, every kind of bad line named by file:line, bad bytes),
// writing and reading back, and interpolation (linear position, slerp rotation, out of range refused).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <unistd.h>  // close

#include "ardrone_nav/core/evaluation/tum.h"

using namespace ardrone_nav::core::evaluation;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Isometry3d pose(double x, double y, double z, double yaw, double pitch = 0.0, double roll = 0.0) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, z);
  return p;
}

void expectError(const std::string& text, const std::string& prefix, const std::string& what) {
  const auto r = parseTum(text, "t.tum");
  ASSERT_FALSE(r.ok()) << "parsed although invalid:\n" << text;
  EXPECT_EQ(r.error().message.rfind(prefix, 0), 0u) << r.error().message;
  EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
}

TEST(Tum, ParsesCommentsAndAnyWhitespace) {
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\n"
      "\n"
      "   # indented comment\n"
      "1.0 1 2 3 0 0 0 1\n"
      "1.5\t-1\t+2e-1  3.5 0 0 0.7071067811865476 0.7071067811865476   # trailing comment\r\n"
      "2 0 0 0 0 0 0 -1";  // no final newline; -1: the same rotation as +1
  const auto r = parseTum(text, "t.tum");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Trajectory& t = r.value();
  ASSERT_EQ(t.size(), 3u);
  EXPECT_DOUBLE_EQ(t[0].time, 1.0);
  EXPECT_TRUE(t[0].pose.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE(t[0].pose.linear().isIdentity(1e-12));
  EXPECT_DOUBLE_EQ(t[1].pose.translation().y(), 0.2);
  EXPECT_NEAR(Eigen::AngleAxisd(t[1].pose.linear()).angle(), kPi / 2, 1e-12);
  EXPECT_GT(Eigen::AngleAxisd(t[1].pose.linear()).axis().z(), 0.99);
  EXPECT_TRUE(t[2].pose.linear().isIdentity(1e-12));
}

TEST(Tum, OnlyCommentsIsAnEmptyTrajectory) {
  const auto r = parseTum("# nothing\n\n", "t.tum");
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.value().empty());
}

TEST(Tum, NormalisesAQuaternionOfFewDigits) {
  const auto r = parseTum("0 0 0 0 0 0 0.7071 0.7071\n", "t.tum");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR((r.value()[0].pose.linear() * r.value()[0].pose.linear().transpose() - Eigen::Matrix3d::Identity())
                  .norm(), 0.0, 1e-12);
}

TEST(Tum, BadLinesAreNamedByFileAndLine) {
  expectError("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 1\n", "t.tum:2: ", "expected 8 fields");
  expectError("0 0 0 0 0 0 0 1 5\n", "t.tum:1: ", "found 9");
  expectError("# c\n0 0 x 0 0 0 0 1\n", "t.tum:2: ", "ty 'x' is not a finite number");
  expectError("0 0 0 0 0 0 0 nan\n", "t.tum:1: ", "qw 'nan' is not a finite number");
  expectError("0 0 0 1e999 0 0 0 1\n", "t.tum:1: ", "tz");
  expectError("0 0 0 0 0 0 0 0.5\n", "t.tum:1: ", "quaternion norm 0.5 is not 1");
  expectError("0 0 0 0 0 0 0 0\n", "t.tum:1: ", "quaternion norm 0 is not 1");
  expectError("1 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "t.tum:2: ", "timestamp 1 does not increase (previous 1)");
  expectError("2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n", "t.tum:2: ", "does not increase");
  expectError("0,0,0,0,0,0,0,1\n", "t.tum:1: ", "expected 8 fields");
  expectError("0 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1x\n", "t.tum:2: ", "qw '1x'");
}

TEST(Tum, BadBytesGiveAnErrorNotACrash) {
  const std::string nul("0 0 0\0 0 0 0 0 1\n", 17);
  expectError(nul, "t.tum:1: ", "\\x00");
  expectError("0 0 0 0 \xff\xfe 0 0 1\n", "t.tum:1: ", "qx '\\xff\\xfe'");
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int round = 0; round < 2000; ++round) {
    std::string junk(static_cast<std::size_t>(byte(rng)), '\0');
    for (char& c : junk) c = static_cast<char>(byte(rng) % 4 == 0 ? ' ' : byte(rng));
    const auto r = parseTum(junk, "junk");
    if (!r.ok()) {
      EXPECT_EQ(r.error().message.rfind("junk:", 0), 0u);
    }
  }
}

TEST(Tum, UnreadableFileIsNamed) {
  const auto r = readTum("/nonexistent/dir/x.tum");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("/nonexistent/dir/x.tum: cannot read"), std::string::npos) << r.error().message;
}

TEST(Tum, WritesAndReadsBack) {
  Trajectory t;
  for (int i = 0; i < 50; ++i) {
    t.push_back({1000.0 + i * 0.01, pose(0.1 * i, -0.2 * i, 1.0 + 0.01 * i, 0.3 * i - 2.0, 0.05 * i, -0.02 * i)});
  }
  char path[] = "/tmp/test_evaluation_tum_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  ASSERT_FALSE(writeTum(path, t, "a comment\nof two lines").has_value());
  const auto r = readTum(path);
  std::remove(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r.value().size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR(r.value()[i].time, t[i].time, 1e-9);
    EXPECT_LT((r.value()[i].pose.translation() - t[i].pose.translation()).norm(), 2e-9);
    EXPECT_LT(Eigen::AngleAxisd(r.value()[i].pose.linear().transpose() * t[i].pose.linear()).angle(), 1e-7);
  }
  EXPECT_EQ(formatTum(t, "x\ny").rfind("# x\n# y\n1000.000000000 ", 0), 0u);
  EXPECT_TRUE(writeTum("/nonexistent/dir/x.tum", t).has_value());
}

TEST(Tum, InterpolatesLinearlyAndBySlerp) {
  const Trajectory t = {{0.0, pose(0, 0, 1, 0.0)}, {1.0, pose(2, -4, 3, 1.0)}, {3.0, pose(2, -4, 3, 1.0)}};
  const auto mid = interpolatePose(t, 0.25);
  ASSERT_TRUE(mid.ok());
  EXPECT_TRUE(mid.value().translation().isApprox(Eigen::Vector3d(0.5, -1.0, 1.5)));
  const Eigen::AngleAxisd aa(mid.value().linear());
  EXPECT_NEAR(aa.angle(), 0.25, 1e-12);
  EXPECT_NEAR(aa.axis().z(), 1.0, 1e-12);
  // The samples themselves and the ends.
  EXPECT_TRUE(interpolatePose(t, 0.0).value().isApprox(t[0].pose));
  EXPECT_TRUE(interpolatePose(t, 1.0).value().isApprox(t[1].pose));
  EXPECT_TRUE(interpolatePose(t, 3.0).value().isApprox(t[2].pose));
  EXPECT_TRUE(interpolatePose(t, 2.0).value().isApprox(t[1].pose));
}

TEST(Tum, SlerpTakesTheShorterWay) {
  // yaw 170 deg to -170 deg: 20 deg through 180, not 340 deg through 0.
  const Trajectory t = {{0.0, pose(0, 0, 0, 170 * kPi / 180)}, {1.0, pose(0, 0, 0, -170 * kPi / 180)}};
  const Eigen::Matrix3d m = interpolatePose(t, 0.5).value().linear();
  EXPECT_NEAR(std::abs(std::atan2(m(1, 0), m(0, 0))), kPi, 1e-9);
}

TEST(Tum, OutOfRangeIsAnErrorNotAnExtrapolation) {
  const Trajectory t = {{1.0, pose(0, 0, 0, 0)}, {2.0, pose(1, 0, 0, 0)}};
  const auto before = interpolatePose(t, 0.999);
  ASSERT_FALSE(before.ok());
  EXPECT_NE(before.error().message.find("outside the trajectory [1, 2]"), std::string::npos)
      << before.error().message;
  EXPECT_FALSE(interpolatePose(t, 2.001).ok());
  EXPECT_FALSE(interpolatePose(t, std::nan("")).ok());
  EXPECT_FALSE(interpolatePose({}, 0.0).ok());
  const Trajectory one = {{5.0, pose(1, 2, 3, 0)}};
  EXPECT_TRUE(interpolatePose(one, 5.0).value().isApprox(one[0].pose));
  EXPECT_FALSE(interpolatePose(one, 5.1).ok());
}

}  // namespace
