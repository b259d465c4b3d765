// libFuzzer: the evaluation module's text parsers on arbitrary bytes (TUM trajectories, rgb.txt image lists,
// camera calibration YAML: files a tracker benchmark reads from anywhere). Whatever parses must write back to text
// that parses again to the same thing.
#include <cstddef>
#include <cstdint>
#include <string>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/evaluation/tum_folder.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core::evaluation;
  const std::string text(reinterpret_cast<const char*>(data), size);

  const auto trajectory = parseTum(text, "fuzz");
  if (!trajectory.ok() && trajectory.error().message.rfind("fuzz:", 0) != 0) __builtin_trap();  // names the input
  if (trajectory.ok()) {
    const auto again = parseTum(formatTum(trajectory.value()), "again");
    // 9 decimals can merge two times closer than 1e-9 s; anything else must read back.
    if (!again.ok() && again.error().message.find("does not increase") == std::string::npos) __builtin_trap();
    if (again.ok() && again.value().size() != trajectory.value().size()) __builtin_trap();
  }

  const auto images = parseImageList(text, "fuzz", "/base");
  if (images.ok()) {
    for (const ImageEntry& e : images.value()) {
      if (e.path.empty() || e.path[0] != '/') __builtin_trap();  // always absolute
    }
  }

  const auto calibration = parseCameraYaml(text, "fuzz");
  if (calibration.ok()) {
    if (!validateCalibration(calibration.value()).empty()) __builtin_trap();
    const auto again = parseCameraYaml(formatCameraYaml(calibration.value()), "again");
    if (!again.ok() || again.value().fx != calibration.value().fx ||
        again.value().distortion != calibration.value().distortion ||
        again.value().camera_name != calibration.value().camera_name) {
      __builtin_trap();
    }
  }
  return 0;
}
