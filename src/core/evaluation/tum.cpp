#include "ardrone_nav/core/evaluation/tum.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "text_fields.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

namespace detail {

bool readFile(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

}  // namespace detail

namespace {

EvaluationError errorAt(const std::string& name, int line, const std::string& what) {
  return EvaluationError{name + ":" + std::to_string(line) + ": " + what};
}

}  // namespace

Result<Trajectory, EvaluationError> parseTum(const std::string& text, const std::string& name) {
  static const char* kFieldNames[8] = {"timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  Trajectory trajectory;
  std::optional<EvaluationError> error;
  detail::forEachLine(text, [&](int line_number, std::string_view line) {
    const auto fields = detail::splitFields(line);
    if (fields.empty()) return true;
    if (fields.size() != 8) {
      error = errorAt(name, line_number,
                      "expected 8 fields (timestamp tx ty tz qx qy qz qw), found " + std::to_string(fields.size()));
      return false;
    }
    double v[8];
    for (int k = 0; k < 8; ++k) {
      if (!detail::parseNumber(fields[k], v[k])) {
        error = errorAt(name, line_number,
                        std::string(kFieldNames[k]) + " '" + detail::printable(fields[k]) + "' is not a finite number");
        return false;
      }
    }
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 0.01) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6g", norm);
      error = errorAt(name, line_number, std::string("quaternion norm ") + buf + " is not 1 (qx qy qz qw)");
      return false;
    }
    if (!trajectory.empty() && !(v[0] > trajectory.back().time)) {
      std::ostringstream m;
      m.precision(17);
      m << "timestamp " << v[0] << " does not increase (previous " << trajectory.back().time << ")";
      error = errorAt(name, line_number, m.str());
      return false;
    }
    StampedPose p;
    p.time = v[0];
    p.pose.linear() = q.normalized().toRotationMatrix();
    p.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    trajectory.push_back(p);
    return true;
  });
  if (error) return *error;
  return trajectory;
}

Result<Trajectory, EvaluationError> readTum(const std::string& path) {
  std::string text;
  if (!detail::readFile(path, text)) {
    return EvaluationError{path + ": cannot read the trajectory file (" + std::strerror(errno) + ")"};
  }
  return parseTum(text, path);
}

std::string formatTum(const Trajectory& trajectory, const std::string& comment) {
  std::string out;
  if (!comment.empty()) {
    std::istringstream lines(comment);
    std::string line;
    while (std::getline(lines, line)) out += "# " + line + "\n";
  }
  // Fixed 9 decimals (ns, nm) for ordinary values; beyond 1e12 that would print hundreds of digits, so those keep
  // their 17 significant digits instead.
  const auto number = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, std::abs(v) < 1e12 ? "%.9f" : "%.17g", v);
    return std::string(buf);
  };
  char buf[128];
  for (const StampedPose& p : trajectory) {
    Eigen::Quaterniond q(p.pose.rotation());
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one of the two signs, so that files diff cleanly
    const Eigen::Vector3d t = p.pose.translation();
    std::snprintf(buf, sizeof buf, " %.9g %.9g %.9g %.9g\n", q.x(), q.y(), q.z(), q.w());
    out += number(p.time) + " " + number(t.x()) + " " + number(t.y()) + " " + number(t.z()) + buf;
  }
  return out;
}

std::optional<EvaluationError> writeTum(const std::string& path, const Trajectory& trajectory,
                                        const std::string& comment) {
  std::ofstream out(path, std::ios::binary);
  if (out) out << formatTum(trajectory, comment);
  out.close();
  if (!out) return EvaluationError{path + ": cannot write the trajectory file (" + std::strerror(errno) + ")"};
  return std::nullopt;
}

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double fraction) {
  const Eigen::Quaterniond qa(a.rotation()), qb(b.rotation());
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = qa.slerp(fraction, qb).toRotationMatrix();  // Eigen's slerp takes the shorter arc
  p.translation() = (1.0 - fraction) * a.translation() + fraction * b.translation();
  return p;
}

Result<Eigen::Isometry3d, EvaluationError> interpolatePose(const Trajectory& trajectory, double time) {
  if (trajectory.empty()) return EvaluationError{"cannot interpolate an empty trajectory"};
  const double first = trajectory.front().time, last = trajectory.back().time;
  if (!(time >= first && time <= last)) {
    std::ostringstream m;
    m.precision(12);
    m << "time " << time << " is outside the trajectory [" << first << ", " << last << "] s";
    return EvaluationError{m.str()};
  }
  const auto after = std::upper_bound(trajectory.begin(), trajectory.end(), time,
                                      [](double t, const StampedPose& p) { return t < p.time; });
  if (after == trajectory.end()) return trajectory.back().pose;  // time == last
  const StampedPose& b = *after;
  const StampedPose& a = *(after - 1);  // exists: time >= first, so after != begin()
  const double f = (time - a.time) / (b.time - a.time);
  return interpolate(a.pose, b.pose, f);
}

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
