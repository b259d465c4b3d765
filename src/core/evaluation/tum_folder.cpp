#include "ardrone_nav/core/evaluation/tum_folder.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "text_fields.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

namespace fs = std::filesystem;

Result<std::vector<ImageEntry>, EvaluationError> parseImageList(const std::string& text, const std::string& name,
                                                                const std::string& base_dir) {
  std::vector<ImageEntry> images;
  std::optional<EvaluationError> error;
  const fs::path base = fs::absolute(fs::path(base_dir.empty() ? "." : base_dir));
  detail::forEachLine(text, [&](int line_number, std::string_view line) {
    const auto fields = detail::splitFields(line);
    if (fields.empty()) return true;
    const std::string where = name + ":" + std::to_string(line_number) + ": ";
    if (fields.size() != 2) {
      error = EvaluationError{where + "expected 2 fields (timestamp filename), found " +
                              std::to_string(fields.size())};
      return false;
    }
    ImageEntry e;
    if (!detail::parseNumber(fields[0], e.time)) {
      error = EvaluationError{where + "timestamp '" + detail::printable(fields[0]) + "' is not a finite number"};
      return false;
    }
    if (!images.empty() && !(e.time > images.back().time)) {
      std::ostringstream m;
      m.precision(17);
      m << where << "timestamp " << e.time << " does not increase (previous " << images.back().time << ")";
      error = EvaluationError{m.str()};
      return false;
    }
    const fs::path file{std::string(fields[1])};
    e.path = (file.is_absolute() ? file : base / file).lexically_normal().string();
    images.push_back(std::move(e));
    return true;
  });
  if (error) return *error;
  return images;
}

Result<TumFolder, EvaluationError> readTumFolder(const std::string& dir) {
  TumFolder folder;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return EvaluationError{dir + ": not a directory"};
  folder.root = fs::absolute(dir).lexically_normal().string();
  const std::string list = (fs::path(folder.root) / "rgb.txt").string();
  std::string text;
  if (!detail::readFile(list, text)) {
    return EvaluationError{list + ": cannot read the image list (" + std::strerror(errno) + ")"};
  }
  auto images = parseImageList(text, list, folder.root);
  if (!images) return images.error();
  if (images.value().empty()) return EvaluationError{list + ": lists no image"};
  for (const ImageEntry& e : images.value()) {
    if (!fs::is_regular_file(e.path, ec)) return EvaluationError{list + ": image " + e.path + " does not exist"};
  }
  folder.images = std::move(images.value());
  const fs::path truth = fs::path(folder.root) / "groundtruth.txt";
  if (fs::exists(truth, ec)) {
    auto gt = readTum(truth.string());
    if (!gt) return gt.error();
    folder.ground_truth = std::move(gt.value());
  }
  return folder;
}

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
