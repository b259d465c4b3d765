// The metric scale on the simulator's own motion (method.md §8, "scale estimate" rows): the simulated drone
// (firmware flight control, physics, sensors with their error models) flies the paper's motions, the estimator
// gets its navdata exactly as the driver publishes it and visual poses made from the true camera poses in an
// unscaled SLAM frame, and the scale it reaches, and when, is reported beside the paper's.
//
// The visual poses: the true front-camera pose (world <- optical) expressed in a SLAM frame that is the world
// turned by -0.6 rad about z, shifted, and divided by lambda = 2.5 m per SLAM unit (the map's mean scene depth
// in the default room), plus the tracker's noise: 1 cm per axis (metric) and 0.3 deg per axis, white, per frame,
// at 30 fps, delivered 100 ms after capture (the simulator's 90 ms video delay plus tracking) and stamped at
// capture. The noise is an ASSUMPTION: no PTAM jitter figure for the AR.Drone was found (drone-figures.md
// lists none); 1 cm is ~0.4 % of the scene depth, the order of a keyframe tracker's frame-to-frame jitter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>
#include <vector>

#include "ardrone_nav/core/estimation/state_estimator.h"
#include "sim_flight.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::estimation;
using namespace ardrone_nav::core::estimation::testing;

namespace {

constexpr double kLambda = 2.5;
constexpr double kSlamYaw = -0.6;
const Eigen::Vector3d kSlamOrigin(0.3, -0.2, 0.9);
constexpr double kTrackerPositionNoise = 0.01;          // m
constexpr double kTrackerAngleNoise = 0.3 * kDegToRad;  // rad
constexpr double kVideoPeriod = 1.0 / 30.0;
constexpr double kVideoLatency = 0.1;

enum class Motion { Vertical, Rectangle };

// The command of the motion at time s since its start (cmd_vel terms).
ControlInput motionCommand(Motion m, double s) {
  ControlInput u;
  if (m == Motion::Vertical) {
    // 1 m legs: 1.43 s at full climb rate (0.7 m/s), 0.5 s of hover, down again.
    const double period = 2.0 * (1.43 + 0.5);
    const double p = std::fmod(s, period);
    if (p < 1.43) u.linear_z = 1.0;
    else if (p >= 1.93 && p < 3.36) u.linear_z = -1.0;
    return u;
  }
  // A horizontal rectangle: each leg accelerates 2 s at a 0.5 tilt command, brakes 1 s, hovers 1.5 s
  // (~1.5 m per leg): forward, left, back, right.
  const double leg = 4.5;
  const int side = static_cast<int>(std::floor(s / leg)) % 4;
  const double p = std::fmod(s, leg);
  const double a = p < 2.0 ? 0.5 : (p < 3.0 ? -0.5 : 0.0);
  switch (side) {
    case 0: u.linear_x = a; break;
    case 1: u.linear_y = a; break;
    case 2: u.linear_x = -a; break;
    default: u.linear_y = -a; break;
  }
  return u;
}

struct ScaleTrace {
  std::vector<double> time;       // s since the motion started
  std::vector<double> error;      // lambda_hat / lambda - 1 (NaN while no scale)
  std::vector<double> sigma;      // published sigma_lambda / lambda
};

ScaleTrace fly(Motion motion, std::uint64_t seed, double duration) {
  EstimatorOptions o;
  o.delays.adapt_from_round_trip = false;
  o.delays.navdata = 0.0;  // stamped at the sample time
  o.delays.video = 0.0;    // stamped at capture
  o.body_from_camera = sim::CameraRendererConfig::ardroneFront().body_from_camera;
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  SimFlight sim(seed);
  std::mt19937_64 rng(seed * 7919 + 1);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::deque<VisualPose> in_flight;  // captured, not yet delivered
  double next_frame = 0.0;
  auto tick = [&](const ControlInput& u) {
    if (std::fmod(sim.time() + 1e-9, 0.01) < 0.005) {
      CommandSample c;
      c.stamp = sim.time();
      c.u = u;
      est.addCommand(c);
    }
    sim.step(SimFlight::fromCmdVel(u));
    est.addNavdata(sim.navdata());
    if (sim.time() + 1e-9 >= next_frame) {
      next_frame += kVideoPeriod;
      const Eigen::Isometry3d world_camera = sim.cameraPose();
      const Eigen::Matrix3d Rs = yawRotation(-kSlamYaw);
      const Eigen::Matrix3d noise =
          rotationFromRollPitchYaw(kTrackerAngleNoise * n01(rng), kTrackerAngleNoise * n01(rng),
                                   kTrackerAngleNoise * n01(rng));
      VisualPose p;
      p.stamp = sim.time();
      p.position = Rs * (world_camera.translation() - kSlamOrigin +
                         kTrackerPositionNoise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))) / kLambda;
      p.orientation = Eigen::Quaterniond(Rs * world_camera.linear() * noise);
      in_flight.push_back(p);
    }
    while (!in_flight.empty() && in_flight.front().stamp + kVideoLatency <= sim.time() + 1e-9) {
      est.addVisualPose(in_flight.front());
      in_flight.pop_front();
    }
  };
  // Take off and hover 2 s with the tracker running, then fly the motion.
  sim::FlightCommand takeoff;
  takeoff.mode = sim::FlightMode::TakeOff;
  while (sim.time() < 15.0) {
    sim.step(takeoff);
    est.addNavdata(sim.navdata());
    if (sim.sensors().readings().altitude > 0.8 && std::fabs(sim.truth().velocity.z()) < 0.05) break;
  }
  const double hover_until = sim.time() + 2.0;
  while (sim.time() < hover_until) tick(ControlInput{});
  const double start = sim.time();
  ScaleTrace trace;
  double next_sample = 0.0;
  while (sim.time() - start < duration) {
    tick(motionCommand(motion, sim.time() - start));
    if (sim.time() - start + 1e-9 >= next_sample) {
      next_sample += 0.5;
      const ScaleEstimate& s = est.scale();
      trace.time.push_back(sim.time() - start);
      trace.error.push_back(s.valid ? s.scale / kLambda - 1.0 : std::nan(""));
      trace.sigma.push_back(s.valid ? s.sigma / kLambda : std::nan(""));
    }
  }
  EXPECT_EQ(est.counters().numerical_recoveries, 0u);
  return trace;
}

struct Summary {
  std::vector<double> time, rms, sigma;  // across seeds: RMS relative error, median published sigma
  double final_rms = 0.0;
  double time_to_accuracy = -1.0;  // first time after which the RMS stays below `target`
};

Summary summarise(const std::vector<ScaleTrace>& traces, double target) {
  Summary s;
  const std::size_t n = traces.front().time.size();
  for (std::size_t i = 0; i < n; ++i) {
    double sum = 0.0;
    int count = 0;
    std::vector<double> sig;
    for (const ScaleTrace& t : traces) {
      const double e = t.error[i];
      sum += std::isfinite(e) ? e * e : 1.0;  // no scale yet counts as 100 % wrong
      ++count;
      if (std::isfinite(t.sigma[i])) sig.push_back(t.sigma[i]);
    }
    std::sort(sig.begin(), sig.end());
    s.time.push_back(traces.front().time[i]);
    s.rms.push_back(std::sqrt(sum / count));
    s.sigma.push_back(sig.empty() ? std::nan("") : sig[sig.size() / 2]);
  }
  s.final_rms = s.rms.back();
  for (std::size_t i = n; i-- > 0;) {
    if (s.rms[i] > target) break;
    s.time_to_accuracy = s.time[i];
  }
  return s;
}

void report(const char* name, const Summary& s, const char* paper) {
  std::printf("\nscale on the simulator, %s (%s); RMS relative error over seeds, median published sigma:\n", name,
              paper);
  for (std::size_t i = 0; i < s.time.size(); ++i) {
    const double t = std::round(s.time[i] * 2.0) / 2.0;
    if (t == 1.0 || t == 2.0 || t == 3.0 || t == 4.0 || t == 6.0 || t == 8.0 || t == 10.0 || t == 15.0 ||
        t == 20.0 || t == 30.0 || t == 40.0 || i + 1 == s.time.size()) {
      std::printf("  t = %5.1f s: error %6.2f %%, sigma %6.2f %%\n", t, 100 * s.rms[i], 100 * s.sigma[i]);
    }
  }
  std::printf("  final %.2f %%; within the paper's accuracy from t = %.1f s\n", 100 * s.final_rms,
              s.time_to_accuracy);
}

}  // namespace

// Vertical 1 m legs; the paper: +-1.7 % in ~2 s.
TEST(ScaleOnSimulator, VerticalLegs) {
  std::vector<ScaleTrace> traces;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) traces.push_back(fly(Motion::Vertical, seed, 20.0));
  const Summary s = summarise(traces, 0.017);
  report("vertical 1 m legs", s, "paper: +-1.7 % in ~2 s");
  EXPECT_LT(s.final_rms, 0.03);
  EXPECT_GE(s.time_to_accuracy, 0.0) << "never within 1.7 %";
  EXPECT_LT(s.time_to_accuracy, 10.0);
}

// A horizontal rectangle of ~1.5 m legs; the paper: +-5 % in ~15 s. Horizontal displacements come from the
// bottom camera's velocities, whose per-flight scale error (4 % per axis in the simulator) bounds the accuracy.
TEST(ScaleOnSimulator, HorizontalRectangle) {
  std::vector<ScaleTrace> traces;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) traces.push_back(fly(Motion::Rectangle, seed, 45.0));
  const Summary s = summarise(traces, 0.05);
  report("horizontal rectangle", s, "paper: +-5 % in ~15 s");
  EXPECT_LT(s.final_rms, 0.08);
  EXPECT_GE(s.time_to_accuracy, 0.0) << "never within 5 %";
  EXPECT_LT(s.time_to_accuracy, 40.0);
}
