// The state estimator's figures (issue 5), through the core StateEstimator's public API on a flight of the
// simulated AR.Drone 2.0 (its firmware flight control, physics and sensor models, stepped at the navboard's 5 ms
// without sockets: test/core/estimation/sim_flight.h), with the nodelet's default options:
//   BM_EstimatorPredictNavdataInterval  the EKF prediction over one navdata interval (5 ms) with the buffered
//                                       commands: predictTo() of the estimate to the next packet's time
//                                       (budget: median <= 2 us)
//   BM_EstimatorNavdataUpdate           addNavdata() of a 200 Hz packet fused on time: its prediction, the
//                                       navdata update, the buffer and the odometry-only path (budget: <= 3 us)
//   BM_EstimatorLateVisualPose          addVisualPose() of a pose captured 500 ms earlier while navdata kept
//                                       arriving at 200 Hz: the update at its capture time and the re-prediction
//                                       over the ~100 navdata packets buffered after it (budget: <= 0.5 ms)
// Each call is timed on its own (manual time, steady clock); the inputs between the timed calls (the simulator's
// steps, commands at 100 Hz, the other measurements) are not timed. An iteration is one second of the flight and
// its time the median of its calls (CallTimes below); call_mean_us, call_p50_us and call_p99_us are over all the
// calls of a repetition.
//
// The visual poses are the simulator's true front-camera poses in an unscaled, rotated, shifted SLAM frame (2.5 m
// per SLAM unit) with 1 cm and 0.3 deg of tracker noise, as in test_estimation_scale_sim, at 30 fps. Before the
// timed part the drone takes off and flies the pattern until the scale is estimated and visual positions are
// fused, so that every timed visual pose takes the full 6-component update.
// Run: bench_estimator --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <vector>

#include "../test/core/estimation/sim_flight.h"
#include "ardrone_nav/core/estimation/state_estimator.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::estimation;
using ardrone_nav::core::estimation::testing::SimFlight;

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kLambda = 2.5;       // m per SLAM unit
constexpr double kSlamYaw = -0.6;     // rad
constexpr double kVideoPeriod = 1.0 / 30.0;
constexpr double kTrackerPositionNoise = 0.01;          // m
constexpr double kTrackerAngleNoise = 0.3 * kDegToRad;  // rad

// The flight after the take-off: 1.5 s segments of climbs, descents, tilts on both axes and turns, commands in
// cmd_vel terms (forward, left, up, counter-clockwise), repeated.
ControlInput flightCommand(double s) {
  static const double pattern[10][4] = {
      {0.0, 0.0, 0.8, 0.0},  {0.0, 0.0, 0.0, 0.0},  {0.0, 0.0, -0.8, 0.0}, {0.4, 0.0, 0.0, 0.0},
      {-0.4, 0.2, 0.3, 0.0}, {0.0, 0.3, 0.0, 0.4},  {0.0, -0.4, -0.3, 0.0}, {0.3, 0.0, 0.5, -0.4},
      {-0.3, 0.0, -0.5, 0.0}, {0.0, 0.0, 0.0, 0.0}};
  const int seg = static_cast<int>(std::floor(s / 1.5)) % 10;
  ControlInput u;
  u.linear_x = pattern[seg][0];
  u.linear_y = pattern[seg][1];
  u.linear_z = pattern[seg][2];
  u.angular_z = pattern[seg][3];
  return u;
}

EstimatorOptions benchOptions() {
  EstimatorOptions o;  // the nodelet's defaults
  o.body_from_camera = sim::CameraRendererConfig::ardroneFront().body_from_camera;
  return o;
}

// The simulated drone, the estimator it feeds and the tracker's poses in flight towards it.
class Flight {
 public:
  Flight(double video_latency, std::uint64_t seed)
      : sim_(seed), est_(benchOptions()), rng_(seed * 7919 + 1), video_latency_(video_latency) {
    est_.setTrackerStatus(TrackerStatus::Good, 0.0);
    sim::FlightCommand takeoff;
    takeoff.mode = sim::FlightMode::TakeOff;
    while (sim_.time() < 15.0) {
      sim_.step(takeoff);
      est_.addNavdata(sim_.navdata());
      if (sim_.sensors().readings().altitude > 0.8 && std::fabs(sim_.truth().velocity.z()) < 0.05) break;
    }
    start_ = sim_.time();
  }

  StateEstimator& estimator() { return est_; }

  /// One 5 ms tick: the command (every other tick, 100 Hz) to the drone and the estimator, the simulator's step,
  /// a camera frame when one is due. Returns the tick's navdata, not yet given to the estimator.
  NavdataMeasurement tick() {
    const ControlInput u = flightCommand(sim_.time() - start_);
    if (ticks_++ % 2 == 0) {
      CommandSample c;
      c.stamp = sim_.time();
      c.u = u;
      est_.addCommand(c);
    }
    sim_.step(SimFlight::fromCmdVel(u));
    if (sim_.time() + 1e-9 >= next_frame_) {
      next_frame_ += kVideoPeriod;
      captured_.push_back(capture());
    }
    return sim_.navdata();
  }

  /// The oldest captured pose whose delivery time has come, if any.
  bool deliverable(VisualPose& p) {
    if (captured_.empty() || captured_.front().stamp + video_latency_ > sim_.time() + 1e-9) return false;
    p = captured_.front();
    captured_.pop_front();
    return true;
  }

  /// Flies (everything fused, nothing timed) until visual positions are fused and the scale is known.
  bool warmUp(double min_seconds, double max_seconds) {
    const double until = sim_.time() + min_seconds, limit = sim_.time() + max_seconds;
    while (sim_.time() < until || !(est_.slamToWorld().placed() && est_.estimate().vision_active)) {
      if (sim_.time() > limit) return false;
      est_.addNavdata(tick());
      VisualPose p;
      while (deliverable(p)) est_.addVisualPose(p);
    }
    return true;
  }

 private:
  VisualPose capture() {
    std::normal_distribution<double> n01(0.0, 1.0);
    const Eigen::Isometry3d world_camera = sim_.cameraPose();
    const Eigen::Matrix3d Rs = yawRotation(-kSlamYaw);
    const Eigen::Matrix3d noise = rotationFromRollPitchYaw(
        kTrackerAngleNoise * n01(rng_), kTrackerAngleNoise * n01(rng_), kTrackerAngleNoise * n01(rng_));
    VisualPose p;
    p.stamp = sim_.time();
    p.position = Rs * (world_camera.translation() - Eigen::Vector3d(0.3, -0.2, 0.9) +
                       kTrackerPositionNoise * Eigen::Vector3d(n01(rng_), n01(rng_), n01(rng_))) / kLambda;
    p.orientation = Eigen::Quaterniond(Rs * world_camera.linear() * noise);
    return p;
  }

  SimFlight sim_;
  StateEstimator est_;
  std::mt19937_64 rng_;
  double video_latency_;
  double start_ = 0.0;
  double next_frame_ = 0.0;
  std::uint64_t ticks_ = 0;
  std::deque<VisualPose> captured_;
};

double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// The durations of the timed calls. One benchmark iteration is a batch of calls (one second of the flight) and
// its time is the batch's median call, so that a preemption by another process, which lands on one call and
// adds milliseconds to it, does not move the figure; the mean and the 99th percentile over all calls are
// counters (call_mean_us, call_p99_us), so that expensive calls stay visible.
class CallTimes {
 public:
  explicit CallTimes(std::size_t expected) { all_.reserve(expected); }
  void add(double s) {
    batch_.push_back(s);
    all_.push_back(s);
  }
  void endBatch(benchmark::State& state) {
    const auto mid = batch_.begin() + static_cast<std::ptrdiff_t>(batch_.size() / 2);
    std::nth_element(batch_.begin(), mid, batch_.end());
    state.SetIterationTime(*mid);
    batch_.clear();
  }
  std::size_t calls() const { return all_.size(); }
  void report(benchmark::State& state) {
    if (all_.empty()) return;
    double sum = 0.0;
    for (double s : all_) sum += s;
    std::sort(all_.begin(), all_.end());
    state.counters["call_mean_us"] = 1e6 * sum / static_cast<double>(all_.size());
    state.counters["call_p50_us"] = 1e6 * all_[all_.size() / 2];
    state.counters["call_p99_us"] = 1e6 * all_[std::min(all_.size() - 1, all_.size() * 99 / 100)];
  }

 private:
  std::vector<double> batch_, all_;
};

constexpr int kNavdataBatch = 200;  // navdata packets per iteration: one second at 200 Hz
constexpr int kVisualBatch = 30;    // visual poses per iteration: one second at 30 fps

}  // namespace

// The prediction of one navdata interval, as addNavdata() starts it: the estimate predicted from the newest event
// to the next packet's (effective) time through the commands buffered for that interval.
static void BM_EstimatorPredictNavdataInterval(benchmark::State& state) {
  Flight flight(0.1, 1);
  StateEstimator& est = flight.estimator();
  if (!flight.warmUp(6.0, 30.0)) {
    state.SkipWithError("the warm-up flight never fused a visual position");
    return;
  }
  CallTimes times(static_cast<std::size_t>(state.max_iterations) * kNavdataBatch);
  double interval = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < kNavdataBatch; ++i) {
      const NavdataMeasurement m = flight.tick();
      const double t = m.stamp - est.delays().navdata;
      interval += t - est.estimate().time;
      const Clock::time_point a = Clock::now();
      const EstimateSnapshot predicted = est.predictTo(t);
      const Clock::time_point b = Clock::now();
      benchmark::DoNotOptimize(predicted.x.data());
      times.add(seconds(a, b));
      est.addNavdata(m);
      VisualPose p;
      while (flight.deliverable(p)) est.addVisualPose(p);
    }
    times.endBatch(state);
  }
  state.counters["interval_ms"] = 1e3 * interval / static_cast<double>(times.calls());
  times.report(state);
}
BENCHMARK(BM_EstimatorPredictNavdataInterval)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(20);

// One 200 Hz navdata packet fused on time, its prediction included.
static void BM_EstimatorNavdataUpdate(benchmark::State& state) {
  Flight flight(0.1, 2);
  StateEstimator& est = flight.estimator();
  if (!flight.warmUp(6.0, 30.0)) {
    state.SkipWithError("the warm-up flight never fused a visual position");
    return;
  }
  CallTimes times(static_cast<std::size_t>(state.max_iterations) * kNavdataBatch);
  const EstimatorCounters before = est.counters();
  std::uint64_t accepted = 0, replays = 0;
  for (auto _ : state) {
    for (int i = 0; i < kNavdataBatch; ++i) {
      const NavdataMeasurement m = flight.tick();
      const std::uint64_t replays_before = est.counters().replays;
      const Clock::time_point a = Clock::now();
      const InputResult r = est.addNavdata(m);
      const Clock::time_point b = Clock::now();
      times.add(seconds(a, b));
      accepted += r == InputResult::Accepted;
      replays += est.counters().replays - replays_before;
      VisualPose p;
      while (flight.deliverable(p)) est.addVisualPose(p);
    }
    times.endBatch(state);
  }
  const double n = static_cast<double>(times.calls());
  state.counters["accepted_fraction"] = static_cast<double>(accepted) / n;
  state.counters["replaying_fraction"] = static_cast<double>(replays) / n;  // 0: every packet appended on time
  state.counters["vision_fused"] = static_cast<double>(est.counters().visual_fused - before.visual_fused);
  times.report(state);
}
BENCHMARK(BM_EstimatorNavdataUpdate)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(20);

// A visual pose fused 500 ms after its capture: the 100 navdata packets of those 500 ms are in the buffer.
static void BM_EstimatorLateVisualPose(benchmark::State& state) {
  Flight flight(0.5, 3);
  StateEstimator& est = flight.estimator();
  if (!flight.warmUp(8.0, 40.0)) {
    state.SkipWithError("the warm-up flight never fused a visual position");
    return;
  }
  CallTimes times(static_cast<std::size_t>(state.max_iterations) * kVisualBatch);
  const EstimatorCounters before = est.counters();
  for (auto _ : state) {
    for (int i = 0; i < kVisualBatch; ++i) {
      VisualPose p;
      while (!flight.deliverable(p)) est.addNavdata(flight.tick());
      const Clock::time_point a = Clock::now();
      const InputResult r = est.addVisualPose(p);
      const Clock::time_point b = Clock::now();
      benchmark::DoNotOptimize(r);
      times.add(seconds(a, b));
    }
    times.endBatch(state);
  }
  const EstimatorCounters& after = est.counters();
  const double n = static_cast<double>(times.calls());
  state.counters["replayed_per_pose"] = static_cast<double>(after.replayed_events - before.replayed_events) / n;
  state.counters["fused_fraction"] = static_cast<double>(after.visual_fused - before.visual_fused) / n;
  state.counters["buffered_events"] = static_cast<double>(est.bufferedEvents());
  state.counters["scale_error_percent"] = est.scale().valid ? 100.0 * (est.scale().scale / kLambda - 1.0) : -100.0;
  times.report(state);
}
BENCHMARK(BM_EstimatorLateVisualPose)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(10);

BENCHMARK_MAIN();
