// TUM RGB-D-style folders: rgb.txt (timestamp filename, comments, errors by line), the images made absolute and
// required to exist, groundtruth.txt read when present.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <stdlib.h>  // mkdtemp

#include "ardrone_nav/core/evaluation/tum_folder.h"

using namespace ardrone_nav::core::evaluation;
namespace fs = std::filesystem;

namespace {

class TumFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/test_evaluation_folder_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    fs::create_directories(dir_ + "/rgb");
    std::ofstream(dir_ + "/rgb/1.000000.png") << "x";
    std::ofstream(dir_ + "/rgb/1.033333.png") << "x";
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ + "/" + name) << text; }
  std::string dir_;
};

TEST_F(TumFolderTest, ReadsTheImageListAndTheGroundTruth) {
  write("rgb.txt", "# color images\n# timestamp filename\n1.000000 rgb/1.000000.png\n1.033333\trgb/1.033333.png\n");
  auto r = readTumFolder(dir_);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r.value().images.size(), 2u);
  EXPECT_DOUBLE_EQ(r.value().images[1].time, 1.033333);
  EXPECT_EQ(r.value().images[1].path, fs::path(dir_).lexically_normal().string() + "/rgb/1.033333.png");
  EXPECT_TRUE(fs::path(r.value().images[0].path).is_absolute());
  EXPECT_FALSE(r.value().ground_truth.has_value());
  write("groundtruth.txt", "# timestamp tx ty tz qx qy qz qw\n1.0 0 0 1 0 0 0 1\n1.1 0 0 1 0 0 0 1\n");
  r = readTumFolder(dir_);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r.value().ground_truth.has_value());
  EXPECT_EQ(r.value().ground_truth->size(), 2u);
}

TEST_F(TumFolderTest, ErrorsNameTheFileAndLine) {
  write("rgb.txt", "1.0 rgb/1.000000.png\n1.0 rgb/1.033333.png\n");
  auto r = readTumFolder(dir_);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("rgb.txt:2: timestamp 1 does not increase"), std::string::npos) << r.error().message;
  write("rgb.txt", "1.0 rgb/1.000000.png extra\n");
  EXPECT_NE(readTumFolder(dir_).error().message.find("rgb.txt:1: expected 2 fields"), std::string::npos);
  write("rgb.txt", "one rgb/1.000000.png\n");
  EXPECT_NE(readTumFolder(dir_).error().message.find("rgb.txt:1: timestamp 'one' is not a finite number"),
            std::string::npos);
  write("rgb.txt", "1.0 rgb/missing.png\n");
  EXPECT_NE(readTumFolder(dir_).error().message.find("missing.png does not exist"), std::string::npos);
  write("rgb.txt", "# nothing\n");
  EXPECT_NE(readTumFolder(dir_).error().message.find("lists no image"), std::string::npos);
  write("rgb.txt", "1.0 rgb/1.000000.png\n");
  write("groundtruth.txt", "1.0 0 0 1 0 0 0\n");
  EXPECT_NE(readTumFolder(dir_).error().message.find("groundtruth.txt:1: expected 8 fields"), std::string::npos);
  fs::remove(dir_ + "/rgb.txt");
  EXPECT_NE(readTumFolder(dir_).error().message.find("rgb.txt: cannot read"), std::string::npos);
  EXPECT_NE(readTumFolder(dir_ + "/nope").error().message.find("not a directory"), std::string::npos);
}

TEST(ImageList, AbsoluteNamesAreKept) {
  const auto r = parseImageList("0.5 /data/a.png\n0.6 b/../c.png\n", "list", "/base");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value()[0].path, "/data/a.png");
  EXPECT_EQ(r.value()[1].path, "/base/c.png");
}

}  // namespace
