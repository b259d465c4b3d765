// The map file: an encode/decode round trip that re-encodes to the same bytes; every truncation and thousands of
// random single-byte corruptions give a map or an error message, never a crash, an exception or an inconsistent
// map; and each kind of bad file is refused with a message naming what is wrong.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ardrone_nav/core/tracking/map_io.h"
#include "ardrone_nav/core/tracking/se3.h"

using namespace ardrone_nav::core::tracking;

namespace {

// A small camera, so that the images (most of a file's bytes) stay small and every truncation can be tried.
CameraParameters smallCamera() {
  CameraParameters c;
  c.width = 32;
  c.height = 24;
  c.fx = 30.0;
  c.fy = 31.0;
  c.cx = 15.5;
  c.cy = 11.25;
  c.k1 = -0.12;
  c.k2 = 0.02;
  c.p1 = 1e-3;
  c.p2 = -5e-4;
  c.k3 = 0.001;
  return c;
}

// Three keyframes with noise images, sub-pixel measurements on several levels, 12 points with every field set.
Map makeMap(const Camera& camera, std::uint32_t seed = 61) {
  Map map;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    kf->id = 2 * k + 1;  // ids need not be contiguous
    kf->fixed = k == 0;
    Vector6d xi, v;
    xi << u(rng), u(rng), u(rng), 0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng);
    v << u(rng), u(rng), u(rng), u(rng), u(rng), u(rng);
    kf->camera_from_world = k == 0 ? Eigen::Isometry3d::Identity() : expSE3(xi);
    kf->velocity = k == 0 ? Vector6d::Zero() : v;
    cv::Mat image(camera.height(), camera.width(), CV_8UC1);
    cv::RNG(seed + static_cast<std::uint64_t>(k)).fill(image, cv::RNG::UNIFORM, 0, 256);
    kf->frame = Frame::create(image, 10.0 + 0.37 * k);
    map.keyframes.push_back(std::move(kf));
  }
  map.next_keyframe_id = 7;
  for (int i = 0; i < 12; ++i) {
    MapPoint p;
    p.id = 3 * i;
    p.position = Eigen::Vector3d(u(rng), u(rng), 2.0 + u(rng));
    p.normal = Eigen::Vector3d(u(rng), u(rng), -2.0).normalized();
    p.source_keyframe = map.keyframes[static_cast<std::size_t>(i % 3)]->id;
    p.source_level = i % 4;
    p.source_pixel = Eigen::Vector2d(3.25 + i * 2.0, 20.5 - i);
    p.searched = 40 + i;
    p.found = 30 + i;
    p.outlier_count = i % 2;
    map.points.emplace(p.id, p);
  }
  map.next_point_id = 40;
  for (auto& kf : map.keyframes) {
    for (const auto& [id, p] : map.points) {
      if ((id + kf->id) % 3 == 0 && id % 2 == 1) continue;  // not every point in every keyframe
      Measurement m;
      m.point = id;
      m.pixel = Eigen::Vector2d(1.0 + 0.6 * (id % 50) + 0.125, 2.0 + 0.45 * id + 0.0625 * kf->id);
      m.normalised = camera.pixelToNormalised(m.pixel);
      m.level = id % 3;
      map.addMeasurement(*kf, m);
    }
  }
  for (auto& kf : map.keyframes) map.updateMeanDepth(*kf);
  return map;
}

std::string decode(const std::vector<std::uint8_t>& bytes, Map& map, CameraParameters& camera) {
  return decodeMap(bytes.data(), bytes.size(), map, camera);
}

// What every successfully decoded map must satisfy, whatever the bytes were.
void expectSane(const Map& map, const CameraParameters& parameters) {
  ASSERT_EQ(Camera::validate(parameters), "");
  const Camera camera(parameters);
  int fixed = 0;
  for (const auto& kf : map.keyframes) {
    fixed += kf->fixed;
    ASSERT_NE(kf->frame, nullptr);
    EXPECT_EQ(kf->frame->width(), parameters.width);
    EXPECT_EQ(kf->frame->height(), parameters.height);
    EXPECT_TRUE(kf->camera_from_world.matrix().allFinite());
    EXPECT_TRUE(kf->velocity.allFinite());
    EXPECT_LT(kf->id, map.next_keyframe_id);
    for (const Measurement& m : kf->measurements) {
      const auto it = map.points.find(m.point);
      ASSERT_NE(it, map.points.end());
      EXPECT_TRUE(camera.inImage(m.pixel));
      EXPECT_GE(m.level, 0);
      EXPECT_LT(m.level, kPyramidLevels);
      EXPECT_EQ(std::count(it->second.observers.begin(), it->second.observers.end(), kf->id), 1);
    }
  }
  if (!map.keyframes.empty()) {
    EXPECT_EQ(fixed, 1);
  }
  for (const auto& [id, p] : map.points) {
    EXPECT_EQ(id, p.id);
    EXPECT_LT(id, map.next_point_id);
    EXPECT_TRUE(p.position.allFinite());
    EXPECT_NEAR(p.normal.norm(), 1.0, 1e-3);
    EXPECT_NE(map.keyframe(p.source_keyframe), nullptr);
  }
}

// Byte offsets of the fields the refusal tests patch (the layout of map_io.h).
constexpr std::size_t kVersionOffset = 8;
constexpr std::size_t kFxOffset = 20;
constexpr std::size_t kKeyFrameCountOffset = 100;
constexpr std::size_t kFirstKeyFrameOffset = 104;
constexpr std::size_t kPointBytes = 88;

constexpr std::size_t kKeyFrameHeaderBytes = 4 + 1 + 8 + 56 + 48 + 8;  // id, fixed, time, pose, velocity, size

// Where the parts of a file of @p map lie.
struct Layout {
  std::vector<std::size_t> keyframe;           // start of each keyframe
  std::vector<std::size_t> quaternion;         // its pose's quaternion (x y z w, 32 bytes)
  std::vector<std::size_t> image;              // its image
  std::vector<std::size_t> measurement_count;  // its measurement count, followed by the measurements
  std::size_t point_count = 0;
  std::size_t size = 0;
};

Layout layout(const Map& map, const CameraParameters& c) {
  Layout l;
  std::size_t offset = kFirstKeyFrameOffset;
  const std::size_t image = static_cast<std::size_t>(c.width * c.height);
  for (const auto& kf : map.keyframes) {
    l.keyframe.push_back(offset);
    l.quaternion.push_back(offset + 4 + 1 + 8 + 24);
    l.image.push_back(offset + kKeyFrameHeaderBytes);
    l.measurement_count.push_back(offset + kKeyFrameHeaderBytes + image);
    offset += kKeyFrameHeaderBytes + image + 4 + 24 * kf->measurements.size();
  }
  l.point_count = offset;
  l.size = offset + 4 + kPointBytes * map.points.size();
  return l;
}

template <typename T>
void put(std::vector<std::uint8_t>& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof(T));
}

// decodeMap must refuse @p bytes with a message containing @p what, and leave the output map as it was.
void expectRefused(const std::vector<std::uint8_t>& bytes, const std::string& what) {
  Map map;
  map.next_keyframe_id = 12345;
  CameraParameters camera;
  camera.width = 99;
  const std::string error = decode(bytes, map, camera);
  EXPECT_NE(error.find(what), std::string::npos) << "got \"" << error << "\", expected \"" << what << "\"";
  EXPECT_EQ(map.next_keyframe_id, 12345);
  EXPECT_EQ(camera.width, 99);
}

}  // namespace

TEST(MapIo, RoundTripIsExact) {
  const CameraParameters parameters = smallCamera();
  const Camera camera(parameters);
  const Map original = makeMap(camera);
  const std::vector<std::uint8_t> bytes = encodeMap(original, parameters);
  Map map;
  CameraParameters read;
  ASSERT_EQ(decode(bytes, map, read), "");
  expectSane(map, read);
  // The camera.
  EXPECT_EQ(read.width, parameters.width);
  EXPECT_EQ(read.height, parameters.height);
  for (double CameraParameters::*f : {&CameraParameters::fx, &CameraParameters::fy, &CameraParameters::cx,
                                      &CameraParameters::cy, &CameraParameters::k1, &CameraParameters::k2,
                                      &CameraParameters::p1, &CameraParameters::p2, &CameraParameters::k3}) {
    EXPECT_EQ(read.*f, parameters.*f);
  }
  EXPECT_EQ(map.next_keyframe_id, original.next_keyframe_id);
  EXPECT_EQ(map.next_point_id, original.next_point_id);
  // The keyframes: ids, flags, times, poses, velocities, images, measurements.
  ASSERT_EQ(map.keyframes.size(), original.keyframes.size());
  for (std::size_t k = 0; k < map.keyframes.size(); ++k) {
    const KeyFrame& a = *original.keyframes[k];
    const KeyFrame& b = *map.keyframes[k];
    EXPECT_EQ(b.id, a.id);
    EXPECT_EQ(b.fixed, a.fixed);
    EXPECT_EQ(b.time(), a.time());
    EXPECT_LT((b.camera_from_world.matrix() - a.camera_from_world.matrix()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(b.velocity, a.velocity);
    EXPECT_EQ(cv::countNonZero(b.frame->image(0) != a.frame->image(0)), 0);
    EXPECT_NEAR(b.mean_depth, a.mean_depth, 1e-12);
    ASSERT_EQ(b.measurements.size(), a.measurements.size());
    for (std::size_t i = 0; i < a.measurements.size(); ++i) {
      EXPECT_EQ(b.measurements[i].point, a.measurements[i].point);
      EXPECT_EQ(b.measurements[i].pixel, a.measurements[i].pixel);
      EXPECT_EQ(b.measurements[i].level, a.measurements[i].level);
      EXPECT_LT((b.measurements[i].normalised - a.measurements[i].normalised).norm(), 1e-15);
    }
  }
  // The points, and their observers rebuilt from the measurements.
  ASSERT_EQ(map.points.size(), original.points.size());
  for (const auto& [id, a] : original.points) {
    const MapPoint& b = map.points.at(id);
    EXPECT_EQ(b.position, a.position);
    EXPECT_EQ(b.normal, a.normal);
    EXPECT_EQ(b.source_keyframe, a.source_keyframe);
    EXPECT_EQ(b.source_level, a.source_level);
    EXPECT_EQ(b.source_pixel, a.source_pixel);
    EXPECT_EQ(b.searched, a.searched);
    EXPECT_EQ(b.found, a.found);
    EXPECT_EQ(b.outlier_count, a.outlier_count);
    EXPECT_EQ(b.observers, a.observers);
  }
  // Saving what was loaded gives the same bytes, but for the poses' quaternions: the decoder keeps a rotation
  // matrix, and quaternion -> matrix -> quaternion is exact only to an ulp (a third of the time exactly).
  const std::vector<std::uint8_t> again = encodeMap(map, read);
  const Layout l = layout(original, parameters);
  ASSERT_EQ(l.size, bytes.size());
  ASSERT_EQ(again.size(), bytes.size());
  std::vector<char> in_quaternion(bytes.size(), 0);
  for (std::size_t q : l.quaternion) std::fill(in_quaternion.begin() + q, in_quaternion.begin() + q + 32, 1);
  std::size_t differing = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) differing += !in_quaternion[i] && again[i] != bytes[i];
  EXPECT_EQ(differing, 0u);
  for (std::size_t q : l.quaternion) {
    for (std::size_t i = 0; i < 4; ++i) {
      double a, b;
      std::memcpy(&a, bytes.data() + q + 8 * i, 8);
      std::memcpy(&b, again.data() + q + 8 * i, 8);
      EXPECT_NEAR(a, b, 4e-16);
    }
  }
  // An empty map is a valid file too.
  Map empty;
  ASSERT_EQ(decode(encodeMap(Map{}, parameters), empty, read), "");
  EXPECT_TRUE(empty.keyframes.empty());
}

TEST(MapIo, SaveAndLoadFiles) {
  const CameraParameters parameters = smallCamera();
  const Map original = makeMap(Camera(parameters));
  char dir_template[] = "/tmp/test_tracking_map_io_XXXXXX";
  const char* dir = mkdtemp(dir_template);
  ASSERT_NE(dir, nullptr);
  const std::string path = std::string(dir) + "/map.bin";
  ASSERT_EQ(saveMap(original, parameters, path), "");
  Map map;
  CameraParameters read;
  ASSERT_EQ(loadMap(path, map, read), "");
  ASSERT_EQ(map.keyframes.size(), original.keyframes.size());
  EXPECT_EQ(map.points.size(), original.points.size());
  EXPECT_EQ(encodeMap(map, read).size(), encodeMap(original, parameters).size());
  const std::string missing = loadMap(std::string(dir) + "/none.bin", map, read);
  EXPECT_NE(missing.find("none.bin: cannot open"), std::string::npos) << missing;
  EXPECT_NE(saveMap(original, parameters, std::string(dir) + "/no/such/dir/map.bin").find("cannot write"),
            std::string::npos);
  std::remove(path.c_str());
  ::rmdir(dir);
}

// Every proper prefix of a valid file is refused with a message (and leaves the output alone).
TEST(MapIo, EveryTruncationIsAnError) {
  const CameraParameters parameters = smallCamera();
  const std::vector<std::uint8_t> bytes = encodeMap(makeMap(Camera(parameters)), parameters);
  ASSERT_GT(bytes.size(), 3000u);
  const auto t0 = std::chrono::steady_clock::now();
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    Map map;
    CameraParameters camera;
    std::string error;
    ASSERT_NO_THROW(error = decodeMap(bytes.data(), n, map, camera)) << "length " << n;
    ASSERT_FALSE(error.empty()) << "length " << n << " of " << bytes.size() << " decoded";
    EXPECT_TRUE(map.keyframes.empty()) << n;
  }
  std::printf("[figures] %zu truncations decoded in %.2f s\n", bytes.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  // Messages say where: the offset and the field.
  Map map;
  CameraParameters camera;
  EXPECT_EQ(decodeMap(bytes.data(), 10, map, camera), "byte 8: truncated at the version");
  EXPECT_EQ(decodeMap(bytes.data(), 30, map, camera), "byte 28: truncated at the camera");
  const Layout l = layout(makeMap(Camera(parameters)), parameters);
  EXPECT_EQ(decodeMap(bytes.data(), l.image[2] + 700, map, camera), "truncated in keyframe 5's image");
  // Cut before the last keyframe's image, the keyframe count is already more than the rest can hold.
  EXPECT_EQ(decodeMap(bytes.data(), l.image[0] + 100, map, camera), "keyframe count 3 exceeds the file");
}

// Random single-byte changes: each gives a map that is consistent, or an error; never a crash or an exception.
TEST(MapIo, RandomCorruptionsNeverCrash) {
  const CameraParameters parameters = smallCamera();
  const std::vector<std::uint8_t> bytes = encodeMap(makeMap(Camera(parameters)), parameters);
  // Most bytes are image pixels, where any value is valid: half of the changes go to the other bytes.
  const Layout l = layout(makeMap(Camera(parameters)), parameters);
  ASSERT_EQ(l.size, bytes.size());
  std::vector<std::size_t> structure;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    bool in_image = false;
    for (std::size_t image : l.image) in_image |= i >= image && i < image + parameters.width * parameters.height;
    if (!in_image) structure.push_back(i);
  }
  std::mt19937 rng(62);
  std::uniform_int_distribution<std::size_t> anywhere(0, bytes.size() - 1), in_structure(0, structure.size() - 1);
  std::uniform_int_distribution<int> value(0, 255);
  int refused = 0, accepted = 0;
  double slowest = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int trial = 0; trial < 4000; ++trial) {
    std::vector<std::uint8_t> corrupt = bytes;
    const std::size_t at = trial % 2 == 0 ? anywhere(rng) : structure[in_structure(rng)];
    std::uint8_t v;
    do {
      v = static_cast<std::uint8_t>(value(rng));
    } while (v == corrupt[at]);
    corrupt[at] = v;
    Map map;
    CameraParameters camera;
    std::string error;
    const auto start = std::chrono::steady_clock::now();
    ASSERT_NO_THROW(error = decode(corrupt, map, camera)) << "byte " << at << " = " << int(v);
    slowest = std::max(slowest, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    if (error.empty()) {
      ++accepted;
      expectSane(map, camera);
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "byte " << at << " = " << int(v) << " decoded into an inconsistent map";
        return;
      }
    } else {
      ++refused;
    }
  }
  std::printf("[figures] 4000 single-byte corruptions: %d refused, %d accepted, %.2f s, slowest %.2f ms\n", refused,
              accepted, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1e3 * slowest);
  EXPECT_GT(refused, 500);
  EXPECT_GT(accepted, 1000);
  // No input makes the reader loop or allocate its way into seconds (a decode takes well under a millisecond;
  // the bound is only for a hang, not a budget).
  EXPECT_LT(slowest, 1.0);
}

TEST(MapIo, RefusesBadFilesNamingWhatIsWrong) {
  const CameraParameters parameters = smallCamera();
  const Camera camera(parameters);
  const std::vector<std::uint8_t> good = encodeMap(makeMap(camera), parameters);
  {
    Map m;
    CameraParameters c;
    ASSERT_EQ(decode(good, m, c), "");
  }
  // Magic and version.
  std::vector<std::uint8_t> b = good;
  b[3] = 'X';
  expectRefused(b, "not a map file (bad magic)");
  expectRefused({}, "bad magic");
  expectRefused(std::vector<std::uint8_t>(good.begin(), good.begin() + 5), "bad magic");
  b = good;
  put<std::uint32_t>(b, kVersionOffset, 2);
  expectRefused(b, "map file version 2, this build reads version 1");
  // The camera.
  b = good;
  put<double>(b, kFxOffset, std::numeric_limits<double>::quiet_NaN());
  expectRefused(b, "the camera is not finite");
  b = good;
  put<double>(b, kFxOffset, -3.0);
  expectRefused(b, "the map's camera: focal lengths");
  // Counts beyond what the file holds, refused before anything is allocated.
  b = good;
  put<std::uint32_t>(b, kKeyFrameCountOffset, 1000000);
  expectRefused(b, "keyframe count 1000000 exceeds the file");
  b = good;
  const Layout l = layout(makeMap(camera), parameters);
  put<std::uint32_t>(b, l.measurement_count[0], 0xffffffffu);
  expectRefused(b, "keyframe 1: measurement count exceeds the file");
  b = good;
  put<std::uint32_t>(b, l.point_count, 5000000);
  expectRefused(b, "point count 5000000 exceeds the file");
  // Trailing bytes.
  b = good;
  b.push_back(0);
  expectRefused(b, "1 bytes after the points");

  // Values, written through the encoder from a map holding them.
  const auto refusedMap = [&](const std::function<void(Map&)>& damage, const std::string& what) {
    Map m = makeMap(camera);
    damage(m);
    expectRefused(encodeMap(m, parameters), what);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  refusedMap([&](Map& m) { m.keyframes[1]->camera_from_world.translation().x() = nan; }, "a pose is not finite");
  refusedMap([&](Map& m) { m.keyframes[2]->velocity[4] = nan; }, "a keyframe velocity is not finite");
  refusedMap([&](Map& m) { m.points.at(6).position.y() = nan; }, "a point position is not finite");
  refusedMap([&](Map& m) { m.points.at(6).normal.z() = std::numeric_limits<double>::infinity(); },
             "a point normal is not finite");
  refusedMap([&](Map& m) { m.keyframes[0]->measurements[2].pixel.x() = nan; }, "a measurement is not finite");
  refusedMap([&](Map& m) { m.points.at(9).normal *= 2.0; }, "point 9: normal is not unit");
  refusedMap([&](Map& m) { m.keyframes[0]->measurements[1].pixel.y() = 24.5; },
             "keyframe 1: measurement outside the image");
  refusedMap([&](Map& m) { m.keyframes[1]->measurements[0].level = 4; }, "keyframe 3: measurement level 4");
  refusedMap([&](Map& m) { m.points.at(3).source_level = -1; }, "point 3: source level -1");
  refusedMap([&](Map& m) { m.points.at(3).source_pixel.x() = -0.5; }, "point 3: source pixel outside the image");
  // Unknown references and repeated or out-of-range ids.
  refusedMap([&](Map& m) { m.points.at(12).source_keyframe = 4; }, "point 12: unknown source keyframe 4");
  refusedMap([&](Map& m) { m.keyframes[2]->measurements[0].point = 13; }, "keyframe 5 measures unknown point 13");
  refusedMap([&](Map& m) { m.keyframes[2]->measurements[1].point = m.keyframes[2]->measurements[0].point; },
             "twice");
  refusedMap([&](Map& m) { m.keyframes[1]->id = 1; }, "bad or repeated id 1");
  refusedMap([&](Map& m) { m.next_keyframe_id = 5; }, "bad or repeated id 5");
  refusedMap([&](Map& m) { m.next_point_id = 30; }, "bad or repeated id 30");
  refusedMap([&](Map& m) { m.keyframes[1]->fixed = true; }, "the map has 2 fixed keyframes (needs one)");
  refusedMap([&](Map& m) { m.keyframes[0]->fixed = false; }, "the map has 0 fixed keyframes");
  // A keyframe image of another size than the camera's.
  {
    Map m = makeMap(camera);
    m.keyframes[1]->frame = Frame::create(cv::Mat(20, 32, CV_8UC1, cv::Scalar(5)), 1.0);
    expectRefused(encodeMap(m, parameters), "keyframe 3: image 32x20 does not match the camera");
  }
  // A non-unit quaternion (patched: the encoder always writes unit ones).
  b = good;
  put<double>(b, l.quaternion[0] + 24, 0.5);  // the first keyframe's w (identity: 1)
  expectRefused(b, "a pose's quaternion is not unit");
}
