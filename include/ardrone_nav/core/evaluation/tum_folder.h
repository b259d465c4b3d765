/**
 * @file tum_folder.h
 * @brief Image sequences laid out like the TUM RGB-D benchmark's folders: `rgb.txt` lists `timestamp filename`
 * (filenames relative to the folder, e.g. `rgb/1.033333.png`), `groundtruth.txt` the camera trajectory in TUM
 * format (tum.h). This project's sequences (render_sequence, scripts/castle_to_tum.py) add `camera.yaml`
 * (camera_yaml.h); docs/evaluation.md describes the whole folder.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

/// One image of a sequence.
struct ImageEntry {
  double time = 0.0;  ///< s
  std::string path;   ///< absolute path of the image file
};

/// What readTumFolder() found in a folder.
struct TumFolder {
  std::string root;                  ///< the folder, absolute
  std::vector<ImageEntry> images;    ///< from rgb.txt, in increasing time
  std::optional<Trajectory> ground_truth;  ///< groundtruth.txt when the folder has one
};

/**
 * @brief Parses an image list (`timestamp filename` lines, `#` comments, any whitespace); relative filenames are
 * made absolute against @p base_dir, absolute ones are kept. Errors are "name:line: what": a line without exactly
 * two fields, a time that is not a finite number or does not increase.
 */
Result<std::vector<ImageEntry>, EvaluationError> parseImageList(const std::string& text, const std::string& name,
                                                                const std::string& base_dir);

/**
 * @brief Reads @p dir's rgb.txt (required, at least one image, every listed file must exist) and its
 * groundtruth.txt when present.
 */
Result<TumFolder, EvaluationError> readTumFolder(const std::string& dir);

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
