// A synthetic flight for the estimator's tests and benchmark: the truth flies the filter's own model (so the
// filter is consistent with it), and the sensors are that truth with white noise, the navdata yaw offset, the
// 25 Hz sonar and a visual tracker in a scaled, rotated, shifted SLAM frame. Deterministic for a seed.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "ardrone_nav/core/estimation/filter_model.h"
#include "ardrone_nav/core/estimation/slam_transform.h"
#include "ardrone_nav/core/estimation/state_estimator.h"

namespace ardrone_nav {
namespace core {
namespace estimation {
namespace testing {

struct SyntheticFlightOptions {
  double duration = 8.0;         ///< s
  double navdata_rate = 200.0;   ///< Hz
  double command_rate = 100.0;   ///< Hz
  double video_rate = 30.0;      ///< Hz
  double sonar_rate = 25.0;      ///< Hz
  double yaw_offset = 2.0;       ///< rad, navdata yaw - world yaw
  double slam_scale = 2.5;       ///< m per SLAM unit (lambda)
  double slam_yaw = -0.7;        ///< rad, SLAM frame yaw in the world
  Eigen::Vector3d slam_origin = Eigen::Vector3d(0.4, -0.3, 0.2);  ///< m, SLAM origin in the world
  double velocity_noise = 0.05;  ///< m/s
  double attitude_noise = 0.5 * kDegToRad;
  double yaw_noise = 0.2 * kDegToRad;
  double sonar_noise = 0.01;     ///< m
  double visual_position_noise = 0.002;  ///< SLAM units (5 mm at lambda 2.5)
  double visual_angle_noise = 0.5 * kDegToRad;
  std::uint64_t seed = 1;
};

/// One input of the stream, in time order of its stamp.
struct SyntheticInput {
  enum class Kind { Navdata, Command, Visual } kind;
  double stamp;
  NavdataMeasurement navdata;
  CommandSample command;
  VisualPose visual;
  StateVector truth;  ///< at the stamp
};

/// The command of the flight at time t: steps on every axis, climbs and turns (1 s segments).
inline ControlInput flightCommand(double t) {
  ControlInput u;
  const int seg = static_cast<int>(std::floor(t));
  const double pattern[8][4] = {{0.0, 0.0, 0.6, 0.0},  {0.5, 0.0, 0.0, 0.0}, {0.0, -0.4, 0.0, 0.3},
                                {-0.5, 0.3, -0.5, 0.0}, {0.0, 0.0, 0.7, -0.4}, {0.4, 0.4, 0.0, 0.0},
                                {-0.3, 0.0, -0.6, 0.5}, {0.0, -0.5, 0.3, 0.0}};
  const double* p = pattern[((seg % 8) + 8) % 8];
  u.linear_x = p[0];
  u.linear_y = p[1];
  u.linear_z = p[2];
  u.angular_z = p[3];
  return u;
}

/// The whole stream, sorted by stamp (navdata, commands and visual poses interleaved).
inline std::vector<SyntheticInput> syntheticFlight(const SyntheticFlightOptions& o, const ModelConstants& model) {
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Isometry3d mount = ardroneFrontCameraMount();
  std::vector<SyntheticInput> out;
  StateVector x = StateVector::Zero();
  x[kZ] = 1.0;
  const double dt = 0.001;
  const int steps = static_cast<int>(std::round(o.duration / dt));
  const int nav_every = static_cast<int>(std::round(1.0 / (o.navdata_rate * dt)));
  const int cmd_every = static_cast<int>(std::round(1.0 / (o.command_rate * dt)));
  const int vid_every = static_cast<int>(std::round(1.0 / (o.video_rate * dt)));
  const int sonar_every = static_cast<int>(std::round(1.0 / (o.sonar_rate * dt)));
  double sonar = x[kZ];
  for (int i = 0; i <= steps; ++i) {
    const double t = i * dt;
    const ControlInput u = flightCommand(t);
    if (i % sonar_every == 0) sonar = x[kZ] + o.sonar_noise * n01(rng);
    if (i % cmd_every == 0) {
      SyntheticInput in{SyntheticInput::Kind::Command, t, {}, {}, {}, x};
      in.command.stamp = t;
      in.command.u = u;
      out.push_back(in);
    }
    if (i % nav_every == 0) {
      SyntheticInput in{SyntheticInput::Kind::Navdata, t, {}, {}, {}, x};
      NavdataMeasurement& m = in.navdata;
      m.stamp = t;
      const double c = std::cos(x[kYaw]), s = std::sin(x[kYaw]);
      m.vx = c * x[kVx] + s * x[kVy] + o.velocity_noise * n01(rng);
      m.vy = -s * x[kVx] + c * x[kVy] + o.velocity_noise * n01(rng);
      m.vz = x[kVz];
      m.roll = x[kRoll] + o.attitude_noise * n01(rng);
      m.pitch = x[kPitch] + o.attitude_noise * n01(rng);
      m.yaw = wrapAngle(x[kYaw] + o.yaw_offset + o.yaw_noise * n01(rng));
      m.altitude = sonar;
      out.push_back(in);
    }
    if (i % vid_every == 0) {
      SyntheticInput in{SyntheticInput::Kind::Visual, t, {}, {}, {}, x};
      Eigen::Isometry3d world_body = Eigen::Isometry3d::Identity();
      world_body.linear() = rotationFromRollPitchYaw(x[kRoll] + o.visual_angle_noise * n01(rng),
                                                     x[kPitch] + o.visual_angle_noise * n01(rng),
                                                     x[kYaw] + o.visual_angle_noise * n01(rng));
      world_body.translation() = x.head<3>();
      const Eigen::Isometry3d world_camera = world_body * mount;
      const Eigen::Matrix3d Rs = yawRotation(-o.slam_yaw);
      in.visual.stamp = t;
      in.visual.position = Rs * (world_camera.translation() - o.slam_origin) / o.slam_scale +
                           o.visual_position_noise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
      in.visual.orientation = Eigen::Quaterniond(Rs * world_camera.linear());
      out.push_back(in);
    }
    x = predictStep(x, u, dt, model);
  }
  return out;
}

/// Feeds one input to the estimator.
inline InputResult feed(StateEstimator& est, const SyntheticInput& in) {
  switch (in.kind) {
    case SyntheticInput::Kind::Navdata: return est.addNavdata(in.navdata);
    case SyntheticInput::Kind::Command: return est.addCommand(in.command);
    case SyntheticInput::Kind::Visual: return est.addVisualPose(in.visual);
  }
  return InputResult::Invalid;
}

}  // namespace testing
}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
