// libFuzzer: the tracker's map file reader (decodeMap) on arbitrary bytes: a file from anywhere on disk. Whatever
// decodes must be a consistent map (every measurement of a known point, observers in step, the one fixed
// keyframe, finite values, measurements in the image) that encodes to a file of the same size which decodes again.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/tracking/map_io.h"

namespace {

using namespace ardrone_nav::core::tracking;

void checkConsistent(const Map& map, const CameraParameters& parameters) {
  if (!Camera::validate(parameters).empty()) __builtin_trap();
  const Camera camera(parameters);
  int fixed = 0;
  for (const auto& kf : map.keyframes) {
    fixed += kf->fixed ? 1 : 0;
    if (!kf->frame || kf->frame->width() != parameters.width || kf->frame->height() != parameters.height) {
      __builtin_trap();
    }
    if (!kf->camera_from_world.matrix().allFinite() || !kf->velocity.allFinite()) __builtin_trap();
    if (kf->id < 0 || kf->id >= map.next_keyframe_id) __builtin_trap();
    for (const Measurement& m : kf->measurements) {
      const auto it = map.points.find(m.point);
      if (it == map.points.end()) __builtin_trap();
      if (!camera.inImage(m.pixel) || m.level < 0 || m.level >= kPyramidLevels) __builtin_trap();
      const auto& observers = it->second.observers;
      if (std::count(observers.begin(), observers.end(), kf->id) != 1) __builtin_trap();
    }
  }
  if (!map.keyframes.empty() && fixed != 1) __builtin_trap();
  for (const auto& [id, p] : map.points) {
    if (id != p.id || id < 0 || id >= map.next_point_id) __builtin_trap();
    if (!p.position.allFinite() || std::abs(p.normal.norm() - 1.0) > 1e-3) __builtin_trap();
    if (map.keyframe(p.source_keyframe) == nullptr) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Map map;
  CameraParameters camera;
  const std::string error = decodeMap(data, size, map, camera);
  if (!error.empty()) {
    if (!map.keyframes.empty() || !map.points.empty()) __builtin_trap();  // a refused file leaves the map alone
    return 0;
  }
  checkConsistent(map, camera);
  // Written back it has the same layout (the poses may differ in their last bits) and reads again.
  const std::vector<std::uint8_t> again = encodeMap(map, camera);
  if (again.size() != size) __builtin_trap();
  Map reread;
  CameraParameters reread_camera;
  if (!decodeMap(again.data(), again.size(), reread, reread_camera).empty()) __builtin_trap();
  if (reread.keyframes.size() != map.keyframes.size() || reread.points.size() != map.points.size()) __builtin_trap();
  return 0;
}
