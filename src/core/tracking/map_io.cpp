#include "ardrone_nav/core/tracking/map_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <unordered_set>

#include "ardrone_nav/core/util/byte_io.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

constexpr char kMagic[8] = {'A', 'R', 'D', 'N', 'M', 'A', 'P', '\0'};
// Sizes of the fixed parts, to refuse counts that the remaining bytes cannot hold before allocating anything.
constexpr std::size_t kMeasurementBytes = 4 + 8 + 8 + 4;
constexpr std::size_t kPointBytes = 4 + 24 + 24 + 4 + 4 + 16 + 12;
constexpr std::size_t kKeyFrameFixedBytes = 4 + 1 + 8 + 56 + 48 + 8 + 4;

void writePose(ByteWriter& w, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  for (int i = 0; i < 3; ++i) w.write<double>(T.translation()[i]);
  w.write<double>(q.x());
  w.write<double>(q.y());
  w.write<double>(q.z());
  w.write<double>(q.w());
}

class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : r_(data, size) {}
  template <typename T>
  bool get(T& v, const char* what) {
    if (r_.read(v)) return true;
    fail(std::string("truncated at ") + what);
    return false;
  }
  bool finite(double& v, const char* what) {
    if (!get(v, what)) return false;
    if (std::isfinite(v)) return true;
    fail(std::string(what) + " is not finite");
    return false;
  }
  void fail(const std::string& why) {
    if (error_.empty()) {
      std::ostringstream m;
      m << "byte " << r_.offset() << ": " << why;
      error_ = m.str();
    }
  }
  const std::string& error() const { return error_; }
  std::size_t remaining() const { return r_.remaining(); }
  const std::uint8_t* current() const { return r_.current(); }
  bool skip(std::size_t n) { return r_.skip(n); }

 private:
  ByteReader r_;
  std::string error_;
};

bool readPose(Reader& r, Eigen::Isometry3d& T) {
  double v[7];
  for (double& x : v)
    if (!r.finite(x, "a pose")) return false;
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) {
    r.fail("a pose's quaternion is not unit");
    return false;
  }
  T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return true;
}

}  // namespace

std::vector<std::uint8_t> encodeMap(const Map& map, const CameraParameters& c) {
  std::vector<std::uint8_t> out;
  ByteWriter w(out);
  w.writeBytes(kMagic, sizeof(kMagic));
  w.write<std::uint32_t>(kMapFileVersion);
  w.write<std::int32_t>(c.width);
  w.write<std::int32_t>(c.height);
  for (double v : {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3}) w.write<double>(v);
  w.write<std::int32_t>(map.next_keyframe_id);
  w.write<std::int32_t>(map.next_point_id);
  w.write<std::uint32_t>(static_cast<std::uint32_t>(map.keyframes.size()));
  for (const auto& kf : map.keyframes) {
    w.write<std::int32_t>(kf->id);
    w.write<std::uint8_t>(kf->fixed ? 1 : 0);
    w.write<double>(kf->time());
    writePose(w, kf->camera_from_world);
    for (int i = 0; i < 6; ++i) w.write<double>(kf->velocity[i]);
    const cv::Mat& image = kf->frame->level(0).image;
    w.write<std::int32_t>(image.cols);
    w.write<std::int32_t>(image.rows);
    for (int y = 0; y < image.rows; ++y) w.writeBytes(image.ptr<std::uint8_t>(y), static_cast<std::size_t>(image.cols));
    w.write<std::uint32_t>(static_cast<std::uint32_t>(kf->measurements.size()));
    for (const Measurement& m : kf->measurements) {
      w.write<std::int32_t>(m.point);
      w.write<double>(m.pixel.x());
      w.write<double>(m.pixel.y());
      w.write<std::int32_t>(m.level);
    }
  }
  w.write<std::uint32_t>(static_cast<std::uint32_t>(map.points.size()));
  // Points by id, so that the same map always gives the same bytes.
  std::vector<int> ids;
  for (const auto& [id, p] : map.points) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  for (int id : ids) {
    const MapPoint& p = map.points.at(id);
    w.write<std::int32_t>(p.id);
    for (int i = 0; i < 3; ++i) w.write<double>(p.position[i]);
    for (int i = 0; i < 3; ++i) w.write<double>(p.normal[i]);
    w.write<std::int32_t>(p.source_keyframe);
    w.write<std::int32_t>(p.source_level);
    w.write<double>(p.source_pixel.x());
    w.write<double>(p.source_pixel.y());
    w.write<std::int32_t>(p.searched);
    w.write<std::int32_t>(p.found);
    w.write<std::int32_t>(p.outlier_count);
  }
  return out;
}

std::string decodeMap(const std::uint8_t* data, std::size_t size, Map& map, CameraParameters& camera,
                      const FrameConfig& frame_config) {
  Reader r(data, size);
  if (size < sizeof(kMagic) || std::memcmp(data, kMagic, sizeof(kMagic)) != 0) return "not a map file (bad magic)";
  r.skip(sizeof(kMagic));
  std::uint32_t version = 0;
  if (!r.get(version, "the version")) return r.error();
  if (version != kMapFileVersion) {
    return "map file version " + std::to_string(version) + ", this build reads version " +
           std::to_string(kMapFileVersion);
  }
  CameraParameters c;
  std::int32_t w = 0, h = 0;
  if (!r.get(w, "the camera") || !r.get(h, "the camera")) return r.error();
  c.width = w;
  c.height = h;
  for (double* v : {&c.fx, &c.fy, &c.cx, &c.cy, &c.k1, &c.k2, &c.p1, &c.p2, &c.k3})
    if (!r.finite(*v, "the camera")) return r.error();
  const std::string bad_camera = Camera::validate(c);
  if (!bad_camera.empty()) return "the map's camera: " + bad_camera;
  const Camera cam(c);

  Map m;
  std::int32_t next_kf = 0, next_point = 0;
  std::uint32_t n_kf = 0;
  if (!r.get(next_kf, "the next keyframe id") || !r.get(next_point, "the next point id") ||
      !r.get(n_kf, "the keyframe count")) {
    return r.error();
  }
  const std::size_t image_bytes = static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height);
  if (n_kf > r.remaining() / (kKeyFrameFixedBytes + image_bytes)) return "keyframe count " + std::to_string(n_kf) + " exceeds the file";
  std::unordered_set<int> kf_ids;
  int fixed_count = 0;
  for (std::uint32_t k = 0; k < n_kf; ++k) {
    auto kf = std::make_unique<KeyFrame>();
    std::int32_t id = 0;
    std::uint8_t fixed = 0;
    double time = 0.0;
    if (!r.get(id, "a keyframe id") || !r.get(fixed, "a keyframe") || !r.finite(time, "a keyframe time")) return r.error();
    if (id < 0 || id >= next_kf || !kf_ids.insert(id).second) return "keyframe " + std::to_string(k) + ": bad or repeated id " + std::to_string(id);
    if (fixed > 1) return "keyframe " + std::to_string(id) + ": fixed flag " + std::to_string(fixed);
    kf->id = id;
    kf->fixed = fixed == 1;
    fixed_count += fixed;
    if (!readPose(r, kf->camera_from_world)) return r.error();
    for (int i = 0; i < 6; ++i)
      if (!r.finite(kf->velocity[i], "a keyframe velocity")) return r.error();
    std::int32_t iw = 0, ih = 0;
    if (!r.get(iw, "an image size") || !r.get(ih, "an image size")) return r.error();
    if (iw != c.width || ih != c.height) {
      return "keyframe " + std::to_string(id) + ": image " + std::to_string(iw) + "x" + std::to_string(ih) +
             " does not match the camera";
    }
    if (r.remaining() < image_bytes) return "truncated in keyframe " + std::to_string(id) + "'s image";
    cv::Mat image(ih, iw, CV_8UC1);
    std::memcpy(image.data, r.current(), image_bytes);
    r.skip(image_bytes);
    kf->frame = Frame::create(image, time, frame_config);
    std::uint32_t n_meas = 0;
    if (!r.get(n_meas, "a measurement count")) return r.error();
    if (n_meas > r.remaining() / kMeasurementBytes) return "keyframe " + std::to_string(id) + ": measurement count exceeds the file";
    kf->measurements.reserve(n_meas);
    for (std::uint32_t i = 0; i < n_meas; ++i) {
      Measurement me;
      std::int32_t point = 0, level = 0;
      double x = 0, y = 0;
      if (!r.get(point, "a measurement") || !r.finite(x, "a measurement") || !r.finite(y, "a measurement") ||
          !r.get(level, "a measurement")) {
        return r.error();
      }
      if (level < 0 || level >= kPyramidLevels) return "keyframe " + std::to_string(id) + ": measurement level " + std::to_string(level);
      if (!cam.inImage({x, y})) return "keyframe " + std::to_string(id) + ": measurement outside the image";
      me.point = point;
      me.pixel = Eigen::Vector2d(x, y);
      me.normalised = cam.pixelToNormalised(me.pixel);
      me.level = level;
      kf->measurements.push_back(me);
    }
    m.keyframes.push_back(std::move(kf));
  }
  if (n_kf > 0 && fixed_count != 1) return "the map has " + std::to_string(fixed_count) + " fixed keyframes (needs one)";
  std::uint32_t n_points = 0;
  if (!r.get(n_points, "the point count")) return r.error();
  if (n_points > r.remaining() / kPointBytes) return "point count " + std::to_string(n_points) + " exceeds the file";
  for (std::uint32_t i = 0; i < n_points; ++i) {
    MapPoint p;
    std::int32_t id = 0, source = 0, level = 0, searched = 0, found = 0, outliers = 0;
    if (!r.get(id, "a point id")) return r.error();
    for (int k = 0; k < 3; ++k)
      if (!r.finite(p.position[k], "a point position")) return r.error();
    for (int k = 0; k < 3; ++k)
      if (!r.finite(p.normal[k], "a point normal")) return r.error();
    if (!r.get(source, "a point") || !r.get(level, "a point") || !r.finite(p.source_pixel.x(), "a point") ||
        !r.finite(p.source_pixel.y(), "a point") || !r.get(searched, "a point") || !r.get(found, "a point") ||
        !r.get(outliers, "a point")) {
      return r.error();
    }
    if (id < 0 || id >= next_point || m.points.count(id)) return "point " + std::to_string(i) + ": bad or repeated id " + std::to_string(id);
    if (!kf_ids.count(source)) return "point " + std::to_string(id) + ": unknown source keyframe " + std::to_string(source);
    if (level < 0 || level >= kPyramidLevels) return "point " + std::to_string(id) + ": source level " + std::to_string(level);
    if (!cam.inImage(p.source_pixel)) return "point " + std::to_string(id) + ": source pixel outside the image";
    if (std::abs(p.normal.norm() - 1.0) > 1e-3) return "point " + std::to_string(id) + ": normal is not unit";
    p.id = id;
    p.source_keyframe = source;
    p.source_level = level;
    p.searched = searched;
    p.found = found;
    p.outlier_count = outliers;
    m.points.emplace(id, p);
  }
  if (r.remaining() != 0) return std::to_string(r.remaining()) + " bytes after the points";
  // Observers from the measurements; a measurement of an unknown point is an error.
  for (auto& kf : m.keyframes) {
    for (const Measurement& me : kf->measurements) {
      MapPoint* p = m.point(me.point);
      if (p == nullptr) return "keyframe " + std::to_string(kf->id) + " measures unknown point " + std::to_string(me.point);
      if (std::find(p->observers.begin(), p->observers.end(), kf->id) != p->observers.end()) {
        return "keyframe " + std::to_string(kf->id) + " measures point " + std::to_string(me.point) + " twice";
      }
      p->observers.push_back(kf->id);
    }
  }
  for (auto& kf : m.keyframes) m.updateMeanDepth(*kf);
  m.next_keyframe_id = next_kf;
  m.next_point_id = next_point;
  map = std::move(m);
  camera = c;
  return "";
}

std::string saveMap(const Map& map, const CameraParameters& camera, const std::string& path) {
  const std::vector<std::uint8_t> bytes = encodeMap(map, camera);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return path + ": cannot write";
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) return path + ": write failed";
  }
  // Replace the old file only once the new one is complete.
  if (std::rename(tmp.c_str(), path.c_str()) != 0) return path + ": cannot rename " + tmp;
  return "";
}

std::string loadMap(const std::string& path, Map& map, CameraParameters& camera, const FrameConfig& frame_config) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return path + ": cannot open";
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string error = decodeMap(bytes.data(), bytes.size(), map, camera, frame_config);
  return error.empty() ? error : path + ": " + error;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
