/**
 * @file parameters.h
 * @brief Typed, validated ROS parameter reading: every bad value is collected with a message naming the
 * parameter, its value and what is allowed, so a node or nodelet can refuse to start with all of them at once.
 */
#pragma once

#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <ros/node_handle.h>

namespace ardrone_nav {

class ParameterReader {
 public:
  explicit ParameterReader(const ros::NodeHandle& nh) : nh_(nh) {}

  /// A double in [lo, hi].
  double number(const std::string& name, double fallback, double lo, double hi) {
    double v = fallback;
    nh_.param(name, v, fallback);
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream msg;
      msg << qualified(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
      errors_.push_back(msg.str());
      return fallback;
    }
    return v;
  }

  /// An integer in [lo, hi].
  int integer(const std::string& name, int fallback, int lo, int hi) {
    int v = fallback;
    nh_.param(name, v, fallback);
    if (v < lo || v > hi) {
      std::ostringstream msg;
      msg << qualified(name) << " = " << v << " is outside [" << lo << ", " << hi << "]";
      errors_.push_back(msg.str());
      return fallback;
    }
    return v;
  }

  bool boolean(const std::string& name, bool fallback) {
    bool v = fallback;
    nh_.param(name, v, fallback);
    return v;
  }

  /// A string; when `allowed` is not empty, one of its values.
  std::string text(const std::string& name, const std::string& fallback, const std::set<std::string>& allowed = {}) {
    std::string v = fallback;
    nh_.param(name, v, fallback);
    if (!allowed.empty() && allowed.count(v) == 0) {
      std::ostringstream msg;
      msg << qualified(name) << " = '" << v << "' is not one of:";
      for (const auto& a : allowed) msg << " '" << a << "'";
      errors_.push_back(msg.str());
      return fallback;
    }
    return v;
  }

  /// Records an error found by the caller (a cross-parameter check, a file that does not load).
  void fail(const std::string& name, const std::string& why) { errors_.push_back(qualified(name) + ": " + why); }

  bool ok() const { return errors_.empty(); }
  const std::vector<std::string>& errors() const { return errors_; }
  /// All errors, one per line.
  std::string report() const {
    std::string out;
    for (const auto& e : errors_) out += (out.empty() ? "" : "\n") + e;
    return out;
  }

 private:
  std::string qualified(const std::string& name) const { return nh_.resolveName(name); }

  ros::NodeHandle nh_;
  std::vector<std::string> errors_;
};

}  // namespace ardrone_nav
