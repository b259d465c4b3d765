// flightplan_check FILE...: validates flight plans (docs/flight-language.md) the way the autopilot does before it
// queues anything, and prints every command normalised, in tum_ardrone's plan frame and in REP 103's map, or every
// error as FILE:line:column: message. Exit status: 0 when every plan is valid, 1 when any has an error, 2 on a
// usage error.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "ardrone_nav/core/plan/parser.h"
#include "ardrone_nav/core/plan/plan_frame.h"

using namespace ardrone_nav::core;

namespace {

void usage(FILE* out) {
  std::fprintf(out,
               "usage: flightplan_check [-q] FILE...\n"
               "  Validates flight plans and prints each command normalised, in the plan frame (tum_ardrone:\n"
               "  x right, y forward, z up, yaw clockwise in degrees) and in map (REP 103: x forward, y left,\n"
               "  z up, yaw counter-clockwise in radians), or every error as FILE:line:column: message.\n"
               "  -q  print only errors and one summary line per file\n"
               "  Exit status: 0 all valid, 1 an error in some plan, 2 usage.\n");
}

std::string num(double v) { return formatNumber(std::fabs(v) < 5e-13 ? 0.0 : v); }

std::string mapPose(const Pose4& m) {
  const double yaw = std::fabs(m.yaw) < 5e-13 ? 0.0 : m.yaw;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "yaw %.4f rad (%.6g deg)", yaw, yaw * 180.0 / M_PI);
  return "(" + num(m.x) + ", " + num(m.y) + ", " + num(m.z) + ") m, " + buf;
}

/// What the command means in map, as far as it can be known without flying (the reference is followed through
/// the plan while it is given as numbers).
class MapDescriber {
 public:
  std::string describe(const Command& c) {
    const auto& a = c.args;
    switch (c.type) {
      case CommandType::SetReference:
        if (c.macro != Macro::None) {
          known_ = c.macro == Macro::Reference && known_;
          return c.macro == Macro::Pose ? "reference := the estimate when this runs" : "reference unchanged";
        }
        reference_ = {a[0], a[1], a[2], a[3]};
        known_ = true;
        return "reference " + mapPose(planToMap(reference_));
      case CommandType::Goto:
        if (c.macro != Macro::None) {
          return std::string("target = reference + ") +
                 (c.macro == Macro::Pose ? "the estimate (plan frame)" : "the reference (plan frame)");
        }
        if (known_) {
          return "target " + mapPose(planToMap({reference_.x + a[0], reference_.y + a[1], reference_.z + a[2],
                                                reference_.yaw + a[3]}));
        }
        return "target = reference + " + mapPose(planToMap({a[0], a[1], a[2], a[3]}));
      case CommandType::MoveBy:
        if (c.macro != Macro::None) return "target = current target + a macro's pose";
        return "target = current target + " + mapPose(planToMap({a[0], a[1], a[2], a[3]}));
      case CommandType::MoveByRel:
        if (c.macro != Macro::None) return "target = estimate + a macro's pose";
        return "target = estimate + " + mapPose(planToMap({a[0], a[1], a[2], a[3]}));
      default:
        return "";
    }
  }

 private:
  PlanPose reference_;
  bool known_ = true;  // (0, 0, 0, 0) until a setReference
};

}  // namespace

int main(int argc, char** argv) {
  bool quiet = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      usage(stdout);
      return 0;
    } else if (arg == "-q" || arg == "--quiet") {
      quiet = true;
    } else if (arg.size() > 1 && arg[0] == '-') {
      std::fprintf(stderr, "flightplan_check: unknown option '%s'\n", arg.c_str());
      usage(stderr);
      return 2;
    } else {
      files.push_back(arg);
    }
  }
  if (files.empty()) {
    usage(stderr);
    return 2;
  }

  int bad = 0;
  for (const std::string& file : files) {
    const PlanResult r = parsePlanFile(file);
    if (!r.ok()) {
      ++bad;
      for (const PlanError& e : r.error()) std::fprintf(stderr, "%s\n", e.str().c_str());
      std::printf("%s: INVALID, %zu error%s\n", file.c_str(), r.error().size(), r.error().size() == 1 ? "" : "s");
      continue;
    }
    const Plan& plan = r.value();
    std::printf("%s: ok, %zu command%s\n", file.c_str(), plan.commands.size(),
                plan.commands.size() == 1 ? "" : "s");
    if (quiet) continue;
    MapDescriber map;
    for (const Command& c : plan.commands) {
      const std::string where = c.where.file == file ? c.where.str().substr(file.size() + 1) : c.where.str();
      const std::string m = map.describe(c);
      if (m.empty()) {
        std::printf("  %-8s %s\n", where.c_str(), c.str().c_str());
      } else {
        std::printf("  %-8s %-26s map: %s\n", where.c_str(), c.str().c_str(), m.c_str());
      }
    }
  }
  return bad == 0 ? 0 : 1;
}
