// calibrate_model BAG: fits the StateEstimator's prediction model constants c1..c8 (method.md §6) to a recorded
// flight (navdata and cmd_vel), prints them beside the defaults with the fit's residuals and the prediction error
// of both sets on the bag (and, with --validate, on another flight), and writes a YAML file of StateEstimator
// parameters (docs/calibration.md). The fit and the score are the core's calibrateModel() and scorePrediction()
// (core/estimation/model_calibration.h); this file only reads bags and prints.
//
// Stamps: navdata at header.stamp (the driver's drone-clock stamp; the bag time when it is zero), cmd_vel (no
// header) at the bag time, i.e. when it was published, as the StateEstimator nodelet stamps it on arrival.
//
// Exit status: 0 calibrated (and written); 1 the bag cannot give a calibration (unreadable, a topic missing or of
// the wrong type, no navdata in flight, too few samples, a pair not excited, the fit predicting worse than the
// defaults); 2 usage.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <geometry_msgs/Twist.h>
#include <ros/serialization.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/Header.h>

#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/core/estimation/model_calibration.h"
#include "ardrone_nav/ros/estimator_ros.h"

namespace est = ardrone_nav::core::estimation;

namespace {

constexpr const char* kAutonomyNavdata = "ardrone_autonomy/Navdata";
constexpr const char* kNavdata = "ardrone_nav/Navdata";
constexpr const char* kTwist = "geometry_msgs/Twist";

void usage(FILE* out) {
  std::fprintf(out,
               "usage: calibrate_model BAG [--navdata-topic T] [--cmd-topic T] [--yaml OUT] [--validate BAG2] [options]\n"
               "  Fits the StateEstimator's model constants c1..c8 to a recorded flight (navdata and cmd_vel,\n"
               "  e.g. `rosbag record ardrone/navdata cmd_vel`), prints them beside the defaults with the\n"
               "  residuals of the fit and the prediction error of both sets, and writes StateEstimator\n"
               "  parameters (docs/calibration.md).\n"
               "  --navdata-topic T    ardrone_nav/Navdata or ardrone_autonomy/Navdata (default ardrone/navdata)\n"
               "  --cmd-topic T        geometry_msgs/Twist (default cmd_vel)\n"
               "  --yaml OUT           write the fitted constants as StateEstimator parameters\n"
               "  --validate BAG2      also score both sets on another flight (same topics); that score then\n"
               "                       decides whether the fit beats the defaults\n"
               "  --delay S            use this control delay (s) instead of searching 0..0.3 s\n"
               "  --vertical-source altitude|navdata\n"
               "                       the vertical speed from the sonar altitude (default) or navdata vz\n"
               "  --horizon S          prediction horizon of the score (default 0.75 s)\n"
               "  --allow-partial      write the pairs that were fitted even when others were refused\n"
               "  --force              write even when the fit predicts the bag worse than the defaults\n"
               "  Exit status: 0 calibrated; 1 the bag cannot give a calibration (the message says why); 2 usage.\n");
}

std::string bare(const std::string& topic) {
  std::size_t i = 0;
  while (i < topic.size() && topic[i] == '/') ++i;
  return topic.substr(i);
}

bool parseSeconds(const char* text, double lo, double hi, double& out) {
  if (text == nullptr || *text == '\0') return false;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (*end != '\0' || !std::isfinite(v) || v < lo || v > hi) return false;
  out = v;
  return true;
}

// ardrone_autonomy/Navdata read field by field from its serialised bytes: its definition is the first block of
// ardrone_nav/Navdata (same names, types and order), so the fields the estimator uses are copied into one.
bool readAutonomyNavdata(const rosbag::MessageInstance& mi, ardrone_nav::Navdata& out) {
  std::vector<std::uint8_t> buffer(mi.size());
  ros::serialization::OStream os(buffer.data(), static_cast<std::uint32_t>(buffer.size()));
  mi.write(os);
  try {
    ros::serialization::IStream is(buffer.data(), static_cast<std::uint32_t>(buffer.size()));
    ros::serialization::deserialize(is, out.header);
    is.next(out.batteryPercent);
    is.next(out.state);
    is.next(out.magX);
    is.next(out.magY);
    is.next(out.magZ);
    is.next(out.pressure);
    is.next(out.temp);
    is.next(out.wind_speed);
    is.next(out.wind_angle);
    is.next(out.wind_comp_angle);
    is.next(out.rotX);
    is.next(out.rotY);
    is.next(out.rotZ);
    is.next(out.altd);
    is.next(out.vx);
    is.next(out.vy);
    is.next(out.vz);
  } catch (const ros::Exception&) {
    return false;
  }
  return true;
}

bool flyingState(std::uint32_t state) { return state == 3 || state == 4 || state == 7; }

struct Loaded {
  est::FlightRecording recording;
  std::size_t navdata = 0, flying = 0, commands = 0, unreadable = 0;
};

// Reads the navdata and command topics of one bag; false (after a message naming the problem) when it cannot.
bool loadBag(const std::string& path, const std::string& navdata_topic, const std::string& cmd_topic, Loaded& in) {
  const std::string nav = bare(navdata_topic), cmd = bare(cmd_topic);
  try {
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Read);
    std::map<std::string, std::string> types;  // bare topic -> type
    {
      rosbag::View all(bag);
      for (const rosbag::ConnectionInfo* c : all.getConnections()) types[bare(c->topic)] = c->datatype;
    }
    auto topicList = [&types]() {
      std::string s;
      for (const auto& t : types) s += "\n  /" + t.first + " (" + t.second + ")";
      return s.empty() ? std::string(" none: the bag is empty") : s;
    };
    if (!types.count(nav)) {
      std::fprintf(stderr, "calibrate_model: %s has no navdata topic /%s (--navdata-topic); its topics:%s\n",
                   path.c_str(), nav.c_str(), topicList().c_str());
      return false;
    }
    if (types[nav] != kNavdata && types[nav] != kAutonomyNavdata) {
      std::fprintf(stderr, "calibrate_model: /%s in %s is %s, not %s or %s\n", nav.c_str(), path.c_str(),
                   types[nav].c_str(), kNavdata, kAutonomyNavdata);
      return false;
    }
    if (!types.count(cmd)) {
      std::fprintf(stderr, "calibrate_model: %s has no command topic /%s (--cmd-topic); its topics:%s\n",
                   path.c_str(), cmd.c_str(), topicList().c_str());
      return false;
    }
    if (types[cmd] != kTwist) {
      std::fprintf(stderr, "calibrate_model: /%s in %s is %s, not %s\n", cmd.c_str(), path.c_str(),
                   types[cmd].c_str(), kTwist);
      return false;
    }
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{"/" + nav, nav, "/" + cmd, cmd}));
    for (const rosbag::MessageInstance& mi : view) {
      const std::string topic = bare(mi.getTopic());
      const double bag_time = mi.getTime().toSec();
      if (topic == nav) {
        ardrone_nav::Navdata msg;
        if (mi.getDataType() == kAutonomyNavdata) {
          if (!readAutonomyNavdata(mi, msg)) {
            ++in.unreadable;
            continue;
          }
        } else {
          const ardrone_nav::Navdata::ConstPtr p = mi.instantiate<ardrone_nav::Navdata>();
          if (!p) {
            ++in.unreadable;
            continue;
          }
          msg = *p;
        }
        est::RecordedNavdata r;
        r.m = ardrone_nav::toMeasurement(msg);
        if (msg.header.stamp.isZero()) r.m.stamp = bag_time;
        r.flying = flyingState(msg.state);
        in.flying += r.flying ? 1 : 0;
        ++in.navdata;
        in.recording.navdata.push_back(r);
      } else {
        const geometry_msgs::Twist::ConstPtr t = mi.instantiate<geometry_msgs::Twist>();
        if (!t) {
          ++in.unreadable;
          continue;
        }
        in.recording.commands.push_back(ardrone_nav::toCommand(*t, bag_time));
        ++in.commands;
      }
    }
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "calibrate_model: cannot read %s: %s\n", path.c_str(), e.what());
    return false;
  }
  std::printf("calibrate_model: %s\n  %zu navdata on /%s (%zu in flight), %zu commands on /%s%s\n", path.c_str(),
              in.navdata, nav.c_str(), in.flying, in.commands, cmd.c_str(),
              in.unreadable ? " (some messages unreadable, skipped)" : "");
  if (in.navdata == 0) {
    std::fprintf(stderr, "calibrate_model: %s: no messages on /%s\n", path.c_str(), nav.c_str());
    return false;
  }
  if (in.commands == 0) {
    std::fprintf(stderr, "calibrate_model: %s: no messages on /%s: the responses to commands cannot be fitted\n",
                 path.c_str(), cmd.c_str());
    return false;
  }
  return true;
}

void printPair(const est::PairFit& p, est::ModelPair which) {
  std::printf("  %-20s %7zu %8.1f s %10.4g %-6s %7.3f   %s\n", est::modelPairName(which), p.windows, p.excited_time,
              p.residual_rms, p.residual_unit, p.relative_residual, p.fitted ? "fitted" : "REFUSED");
}

void printScore(const char* label, const est::PredictionScore& s) {
  std::printf("  %-9s %8.2f deg %7.2f deg %8.3f m/s %8.3f m %8.3f m %8.3f\n", label, s.attitude_rms / est::kDegToRad,
              s.yaw_rms / est::kDegToRad, s.velocity_rms, s.position_rms, s.altitude_rms, s.score);
}

bool writeYaml(const std::string& path, const std::string& bag, const std::string& validated,
               const est::CalibrationResult& r, const est::ModelConstants& defaults,
               const est::PredictionScore& fitted, const est::PredictionScore& base) {
  std::ofstream out(path);
  if (!out) return false;
  char line[256];
  out << "# StateEstimator model constants fitted by calibrate_model (docs/calibration.md) from\n# " << bag << "\n";
  std::snprintf(line, sizeof(line), "# %.1f s of flight; prediction score %.3f (defaults %.3f, ratio %.3f) on\n",
                r.flight_time, fitted.score, base.score, base.score > 0 ? fitted.score / base.score : 0.0);
  out << line << "# " << (validated.empty() ? bag + " (the same flight)" : validated) << "\n";
  out << "# Load into the nodelet's private namespace, e.g. <rosparam command=\"load\" file=\"...\"/> inside its\n"
         "# <node> tag, or `rosparam load FILE /state_estimator` before it is loaded.\n";
  struct Entry {
    est::ModelPair pair;
    const char* name;
    double value, fallback;
    const char* what;
  };
  const est::ModelConstants& c = r.constants;
  const Entry entries[] = {
      {est::ModelPair::Horizontal, "c1", c.c1, defaults.c1, "1/s, horizontal drag rate"},
      {est::ModelPair::Horizontal, "c2", c.c2, defaults.c2, "m/s, steady speed per unit of thrust tilt"},
      {est::ModelPair::Attitude, "c3", c.c3, defaults.c3, "1/s, roll/pitch response rate"},
      {est::ModelPair::Attitude, "c4", c.c4, defaults.c4, "deg, steady tilt per unit command"},
      {est::ModelPair::Yaw, "c5", c.c5, defaults.c5, "1/s, yaw-rate response rate"},
      {est::ModelPair::Yaw, "c6", c.c6, defaults.c6, "deg/s, steady yaw rate per unit command"},
      {est::ModelPair::Vertical, "c7", c.c7, defaults.c7, "1/s, climb-rate response rate"},
      {est::ModelPair::Vertical, "c8", c.c8, defaults.c8, "m/s, steady climb rate per unit gaz"},
  };
  for (const Entry& e : entries) {
    if (!r.pair(e.pair).fitted) {
      std::snprintf(line, sizeof(line), "# %s: not fitted (%s refused), the nodelet's default applies\n", e.name,
                    est::modelPairName(e.pair));
    } else {
      std::snprintf(line, sizeof(line), "%s: %.6g  # %s (default %.4g)\n", e.name, e.value, e.what, e.fallback);
    }
    out << line;
  }
  std::snprintf(line, sizeof(line),
                "tilt_command_clamp: %.6g  # as used by the fit\ndescent_factor: %.6g  # as used by the fit\n",
                c.tilt_command_clamp, c.descent_factor);
  out << line;
  std::snprintf(line, sizeof(line),
                "# The control delay that fitted best: %.3f s from cmd_vel publication to the navdata stamps.\n"
                "# The estimator's delays in use (estimator/state: control_delay + navdata_delay) should be near it.\n",
                r.control_delay);
  out << line;
  return static_cast<bool>(out);
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag_path, validate_path, navdata_topic = "ardrone/navdata", cmd_topic = "cmd_vel", yaml;
  est::CalibrationOptions options;
  est::PredictionScoreOptions score_options;
  bool allow_partial = false, force = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--navdata-topic" && has_value) {
      navdata_topic = argv[++i];
    } else if (a == "--cmd-topic" && has_value) {
      cmd_topic = argv[++i];
    } else if (a == "--yaml" && has_value) {
      yaml = argv[++i];
    } else if (a == "--validate" && has_value) {
      validate_path = argv[++i];
    } else if (a == "--delay" && has_value) {
      if (!parseSeconds(argv[++i], 0.0, 1.0, options.control_delay)) {
        std::fprintf(stderr, "calibrate_model: --delay takes seconds in [0, 1], not '%s'\n", argv[i]);
        return 2;
      }
      options.search_delay = false;
    } else if (a == "--horizon" && has_value) {
      if (!parseSeconds(argv[++i], 0.05, 10.0, score_options.horizon)) {
        std::fprintf(stderr, "calibrate_model: --horizon takes seconds in [0.05, 10], not '%s'\n", argv[i]);
        return 2;
      }
    } else if (a == "--vertical-source" && has_value) {
      const std::string v = argv[++i];
      if (v == "altitude") {
        options.recording.vertical_source = est::VerticalSpeedSource::Altitude;
      } else if (v == "navdata") {
        options.recording.vertical_source = est::VerticalSpeedSource::NavdataVz;
      } else {
        std::fprintf(stderr, "calibrate_model: --vertical-source takes altitude or navdata, not '%s'\n", v.c_str());
        return 2;
      }
    } else if (a == "--allow-partial") {
      allow_partial = true;
    } else if (a == "--force") {
      force = true;
    } else if (!a.empty() && a[0] != '-' && bag_path.empty()) {
      bag_path = a;
    } else {
      std::fprintf(stderr, "calibrate_model: unexpected argument '%s'%s\n", a.c_str(),
                   a.rfind("--", 0) == 0 && !has_value ? " (missing its value?)" : "");
      usage(stderr);
      return 2;
    }
  }
  if (bag_path.empty()) {
    usage(stderr);
    return 2;
  }
  score_options.recording = options.recording;

  // ----- read the bags -----
  Loaded in;
  if (!loadBag(bag_path, navdata_topic, cmd_topic, in)) return 1;
  Loaded check;
  if (!validate_path.empty() && !loadBag(validate_path, navdata_topic, cmd_topic, check)) return 1;

  // ----- fit and score -----
  const est::CalibrationResult r = est::calibrateModel(in.recording, options);
  if (!r.error.empty()) {
    std::fprintf(stderr, "calibrate_model: %s: %s\n", bag_path.c_str(), r.error.c_str());
    return 1;
  }
  std::printf("  %.1f s of usable flight in %zu segments; control delay %.3f s (%s)\n\n", r.flight_time, r.segments,
              r.control_delay, options.search_delay ? "searched 0..0.3 s" : "given");
  std::printf("  %-20s %7s %10s %17s %7s\n", "pair", "windows", "excited", "residual RMS", "1-R^2");
  for (int i = 0; i < est::kModelPairCount; ++i) printPair(r.pairs[i], static_cast<est::ModelPair>(i));

  const est::ModelConstants defaults;
  const est::ModelConstants& c = r.constants;
  std::printf("\n  %-9s %9s %9s\n", "constant", "default", "fitted");
  const double dv[] = {defaults.c1, defaults.c2, defaults.c3, defaults.c4,
                       defaults.c5, defaults.c6, defaults.c7, defaults.c8};
  const double fv[] = {c.c1, c.c2, c.c3, c.c4, c.c5, c.c6, c.c7, c.c8};
  const char* what[] = {"1/s  horizontal drag rate", "m/s  speed per unit thrust tilt", "1/s  roll/pitch rate",
                        "deg  tilt per unit command", "1/s  yaw-rate rate", "deg/s yaw rate per unit command",
                        "1/s  climb-rate rate", "m/s  climb rate per unit gaz"};
  for (int i = 0; i < 8; ++i) {
    char value[32] = "-";
    if (r.pairs[i / 2].fitted) std::snprintf(value, sizeof(value), "%.4g", fv[i]);
    std::printf("  c%-8d %9.4g %9s  %s\n", i + 1, dv[i], value, what[i]);
  }

  // Scored on the bag itself (in sample), and with --validate on another flight (out of sample), which then
  // decides whether the fit is better than the defaults.
  score_options.control_delay = r.control_delay;
  struct Scores {
    est::PredictionScore fitted, base;
  };
  auto scoreOn = [&](const Loaded& bag, const std::string& path, Scores& out) {
    out.fitted = est::scorePrediction(bag.recording, c, score_options);
    out.base = est::scorePrediction(bag.recording, defaults, score_options);
    const std::string& error = out.fitted.error.empty() ? out.base.error : out.fitted.error;
    if (!error.empty()) {
      std::fprintf(stderr, "calibrate_model: %s: cannot score the prediction: %s\n", path.c_str(), error.c_str());
      return false;
    }
    std::printf("\n  prediction error on %s over %.2f s open-loop horizons (%zu starts; %zu skipped while the "
                "firmware hovered):\n",
                path.c_str(), score_options.horizon, out.fitted.horizons, out.fitted.hover_skipped);
    std::printf("  %-9s %12s %11s %12s %10s %10s %8s\n", "", "attitude", "yaw", "velocity", "position", "altitude",
                "score");
    printScore("defaults", out.base);
    printScore("fitted", out.fitted);
    std::printf("  score ratio fitted / defaults: %.3f (lower is better)\n",
                out.base.score > 0.0 ? out.fitted.score / out.base.score : 1.0);
    return true;
  };
  Scores own, other;
  if (!scoreOn(in, bag_path, own)) return 1;
  if (!validate_path.empty() && !scoreOn(check, validate_path, other)) return 1;
  const Scores& judge = validate_path.empty() ? own : other;
  const std::string& judged = validate_path.empty() ? bag_path : validate_path;
  const double ratio = judge.base.score > 0.0 ? judge.fitted.score / judge.base.score : 1.0;

  if (!r.ok()) {
    std::fprintf(stderr, "\ncalibrate_model: %s: not every pair could be fitted:\n%s\n", bag_path.c_str(),
                 r.problems().c_str());
    if (!allow_partial) {
      std::fprintf(stderr, "calibrate_model: nothing written (--allow-partial writes the fitted pairs)\n");
      return 1;
    }
  }
  if (ratio >= 1.0) {
    std::fprintf(stderr, "\ncalibrate_model: %s: the fitted constants predict it no better than the defaults "
                 "(ratio %.3f)%s\n",
                 judged.c_str(), ratio, force ? "" : "; nothing written (--force writes them anyway)");
    if (!force) return 1;
  }
  if (!yaml.empty()) {
    if (!writeYaml(yaml, bag_path, validate_path, r, defaults, judge.fitted, judge.base)) {
      std::fprintf(stderr, "calibrate_model: cannot write %s\n", yaml.c_str());
      return 1;
    }
    std::printf("\n  wrote %s\n", yaml.c_str());
  }
  return 0;
}
