#include "ardrone_nav/core/estimation/state_estimator.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Cholesky>

namespace ardrone_nav {
namespace core {
namespace estimation {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool finiteCore(const StateVector& x, const StateMatrix& P) {
  if (!x.allFinite() || !P.allFinite()) return false;
  for (int i = 0; i < kStateSize; ++i) {
    if (P(i, i) < 0.0) return false;
  }
  return true;
}

double interpolate(double a, double b, double f) { return a + f * (b - a); }

}  // namespace

std::string EstimatorOptions::validate() const {
  std::ostringstream errors;
  auto check = [&errors](bool ok, const char* what) {
    if (!ok) errors << what << "\n";
  };
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  const std::string model_error = model.invalidReason();
  if (!model_error.empty()) errors << "model: " << model_error << "\n";
  const std::string scale_error = visual.scale.invalidReason();
  if (!scale_error.empty()) errors << "visual.scale: " << scale_error << "\n";
  const NoiseOptions& n = noise;
  check(in(n.navdata_velocity, 1e-4, 100.0), "noise.navdata_velocity must be in [1e-4, 100] m/s");
  check(in(n.navdata_velocity_vision_factor, 1.0, 1000.0), "noise.navdata_velocity_vision_factor must be in [1, 1000]");
  check(in(n.navdata_velocity_fallback_factor, 1.0, 1000.0),
        "noise.navdata_velocity_fallback_factor must be in [1, 1000]");
  check(in(n.navdata_vz, 1e-4, 100.0), "noise.navdata_vz must be in [1e-4, 100] m/s");
  check(in(n.navdata_attitude, 1e-5, 1.0), "noise.navdata_attitude must be in [1e-5, 1] rad");
  check(in(n.navdata_yaw, 1e-5, 1.0), "noise.navdata_yaw must be in [1e-5, 1] rad");
  check(in(n.navdata_yaw_vision, 1e-5, 1.0), "noise.navdata_yaw_vision must be in [1e-5, 1] rad");
  check(in(n.navdata_height, 1e-4, 10.0), "noise.navdata_height must be in [1e-4, 10] m");
  check(in(n.navdata_height_vision, 1e-4, 10.0), "noise.navdata_height_vision must be in [1e-4, 10] m");
  check(in(n.visual_xy, 1e-4, 10.0), "noise.visual_xy must be in [1e-4, 10] m");
  check(in(n.visual_z, 1e-4, 10.0), "noise.visual_z must be in [1e-4, 10] m");
  check(in(n.visual_attitude, 1e-5, 1.0), "noise.visual_attitude must be in [1e-5, 1] rad");
  check(in(n.visual_yaw, 1e-5, 1.0), "noise.visual_yaw must be in [1e-5, 1] rad");
  check(in(n.process.acceleration_xy, 1e-8, 1e4), "noise.process.acceleration_xy must be in [1e-8, 1e4]");
  check(in(n.process.acceleration_z, 1e-8, 1e4), "noise.process.acceleration_z must be in [1e-8, 1e4]");
  check(in(n.process.attitude_rate, 1e-8, 1e4), "noise.process.attitude_rate must be in [1e-8, 1e4]");
  check(in(n.process.yaw_acceleration, 1e-8, 1e4), "noise.process.yaw_acceleration must be in [1e-8, 1e4]");
  check(in(delays.navdata, 0.0, 1.0), "delays.navdata must be in [0, 1] s");
  check(in(delays.video, 0.0, 1.0), "delays.video must be in [0, 1] s");
  check(in(delays.control, 0.0, 1.0), "delays.control must be in [0, 1] s");
  check(in(delays.round_trip_navdata_share, 0.0, 1.0), "delays.round_trip_navdata_share must be in [0, 1]");
  check(in(visual.gate_probability, 0.5, 1.0 - 1e-12), "visual.gate_probability must be in [0.5, 1)");
  check(in(visual.attitude_consistency, 1e-3, kPiValue), "visual.attitude_consistency must be in [0.001, pi] rad");
  check(visual.good_frames_before_fusion >= 1 && visual.good_frames_before_fusion <= 1000,
        "visual.good_frames_before_fusion must be in [1, 1000]");
  check(in(visual.active_timeout, 0.01, 10.0), "visual.active_timeout must be in [0.01, 10] s");
  check(visual.resync_after_rejections >= 1, "visual.resync_after_rejections must be >= 1");
  check(std::isfinite(visual.reacquire_gap) && visual.reacquire_gap > 0.0, "visual.reacquire_gap must be > 0 s");
  check(std::isfinite(visual.climb_scale_sigma) && visual.climb_scale_sigma > 0.0,
        "visual.climb_scale_sigma must be > 0");
  check(std::isfinite(visual.pair_scale_bias) && visual.pair_scale_bias >= 0.0, "visual.pair_scale_bias must be >= 0");
  check(in(visual.initial_scale, 0.0, 1e3), "visual.initial_scale must be in [0, 1000] (0: unknown)");
  check(in(visual.initial_scale_relative_sigma, 0.0, 10.0), "visual.initial_scale_relative_sigma must be in [0, 10]");
  check(visual.climb_scale_poses >= 1, "visual.climb_scale_poses must be at least 1");
  check(visual.climb_scale_memory == 0 || visual.climb_scale_memory >= 2,
        "visual.climb_scale_memory must be 0 (never forget) or at least 2 poses");
  check(in(visual.climb_scale_min_height, 0.0, 100.0), "visual.climb_scale_min_height must be in [0, 100] m");
  check(in(visual.anchor_history, 1.0, 3600.0), "visual.anchor_history must be in [1, 3600] s");
  check(in(visual.pair_interval, 0.1, 30.0), "visual.pair_interval must be in [0.1, 30] s");
  check(in(visual.pair_max_interval, 0.1, 60.0) && visual.pair_max_interval >= visual.pair_interval,
        "visual.pair_max_interval must be in [pair_interval, 60] s");
  check(in(visual.pair_navdata_gap, 0.001, 10.0), "visual.pair_navdata_gap must be in [0.001, 10] s");
  check(in(visual.pair_altitude_jump, 0.001, 10.0), "visual.pair_altitude_jump must be in [0.001, 10] m");
  check(in(visual.pair_completion_delay, 0.0, 1.0), "visual.pair_completion_delay must be in [0, 1] s");
  check(in(navdata.altitude_jump, 0.001, 10.0), "navdata.altitude_jump must be in [0.001, 10] m");
  check(in(navdata.altitude_jump_vision, 0.001, 10.0), "navdata.altitude_jump_vision must be in [0.001, 10] m");
  check(in(navdata.yaw_jump, 1e-3, kPiValue), "navdata.yaw_jump must be in [0.001, pi] rad");
  check(in(navdata.altitude_refresh, 0.0, 10.0), "navdata.altitude_refresh must be in [0, 10] s");
  check(in(navdata.max_tilt, 0.01, kPiValue), "navdata.max_tilt must be in [0.01, pi] rad");
  check(in(navdata.max_velocity, 0.01, 1000.0), "navdata.max_velocity must be in [0.01, 1000] m/s");
  check(in(navdata.max_altitude, 0.01, 1e4), "navdata.max_altitude must be in [0.01, 1e4] m");
  check(body_from_camera.matrix().allFinite() &&
            (body_from_camera.linear() * body_from_camera.linear().transpose() - Eigen::Matrix3d::Identity())
                    .norm() < 1e-6,
        "body_from_camera must be a finite rigid transform");
  check(in(buffer_duration, 0.05, 10.0), "buffer_duration must be in [0.05, 10] s");
  check(std::isfinite(buffer_duration) && buffer_duration > std::max(delays.navdata, delays.video),
        "buffer_duration must exceed the navdata and video delays");
  check(in(max_step, 1e-4, 0.1), "max_step must be in [1e-4, 0.1] s");
  check(in(command_timeout, 0.0, 10.0), "command_timeout must be in [0, 10] s");
  check(in(max_prediction, 0.0, 10.0), "max_prediction must be in [0, 10] s");
  check(in(max_time_jump, 0.1, 3600.0), "max_time_jump must be in [0.1, 3600] s");
  check(clock_jump_confirmations >= 1 && clock_jump_confirmations <= 10000,
        "clock_jump_confirmations must be in [1, 10000]");
  check(in(initial_velocity_sigma, 1e-4, 100.0), "initial_velocity_sigma must be in [1e-4, 100] m/s");
  check(in(initial_attitude_sigma, 1e-5, 2.0), "initial_attitude_sigma must be in [1e-5, 2] rad");
  check(in(initial_yaw_rate_sigma, 1e-5, 100.0), "initial_yaw_rate_sigma must be in [1e-5, 100] rad/s");
  check(in(max_position_variance, 1.0, 1e12), "max_position_variance must be in [1, 1e12]");
  check(in(max_velocity_variance, 1.0, 1e12), "max_velocity_variance must be in [1, 1e12]");
  check(in(max_angle_variance, 0.1, 1e12), "max_angle_variance must be in [0.1, 1e12]");
  check(in(max_yaw_rate_variance, 0.1, 1e12), "max_yaw_rate_variance must be in [0.1, 1e12]");
  check(in(dead_reckoning.max_step, 1e-3, 100.0), "dead_reckoning.max_step must be in [0.001, 100] s");
  check(in(dead_reckoning_history, 0.5, 600.0) && dead_reckoning_history >= visual.pair_max_interval + 1.0,
        "dead_reckoning_history must be in [pair_max_interval + 1, 600] s");
  return errors.str();
}

StateEstimator::StateEstimator(const EstimatorOptions& options) {
  if (!setOptions(options)) setOptions(EstimatorOptions{});
}

bool StateEstimator::setOptions(const EstimatorOptions& options) {
  if (!options.validate().empty()) return false;
  const ScaleEstimatorOptions& a = options_.visual.scale;
  const ScaleEstimatorOptions& b = options.visual.scale;
  const bool scale_changed = a.sigma_visual != b.sigma_visual || a.sigma_metric != b.sigma_metric ||
                             a.weight_xy != b.weight_xy || a.weight_z != b.weight_z ||
                             a.min_pair_norm != b.min_pair_norm || a.median_gate_pairs != b.median_gate_pairs ||
                             a.median_gate_factor != b.median_gate_factor || a.max_pairs != b.max_pairs;
  options_ = options;
  if (scale_changed || scale_.pairs() == 0) scale_.setOptions(options_.visual.scale);
  gate6_ = chiSquareQuantile(options_.visual.gate_probability, 6);
  gate3_ = chiSquareQuantile(options_.visual.gate_probability, 3);
  updateDelays();
  return true;
}

void StateEstimator::updateDelays() {
  const DelayOptions& d = options_.delays;
  const bool adapt = d.adapt_from_round_trip && round_trip_ >= 0.0;
  const double rtt = adapt ? round_trip_ : 0.0;
  auto clamp = [](double v) { return std::min(1.0, std::max(0.0, v)); };
  delays_.navdata = clamp(d.navdata + d.round_trip_navdata_share * rtt);
  delays_.video = clamp(d.video + d.round_trip_navdata_share * rtt);
  delays_.control = clamp(d.control + (1.0 - d.round_trip_navdata_share) * rtt);
  delays_.round_trip = adapt ? round_trip_ : -1.0;
}

void StateEstimator::setRoundTrip(double round_trip) {
  round_trip_ = std::isfinite(round_trip) && round_trip >= 0.0 ? std::min(round_trip, 2.0) : -1.0;
  updateDelays();
}

void StateEstimator::reset() {
  initialized_ = false;
  events_.clear();
  commands_.clear();
  base_ = FilterCore{};
  current_ = FilterCore{};
  transform_.clear();
  scale_.clear();
  pair_ = PairInterval{};
  pending_pair_ = PendingPair{};
  have_accepted_pose_ = false;
  fixpoint_locked_ = false;
  lost_since_fused_ = false;
  placed_by_climb_ = false;
  dr_state_ = DeadReckoningState{};
  odometry_ = DeadReckoningOutput{};
  have_odometry_ = false;
  odometry_history_.clear();
  history_.clear();
  origin_valid_ = anchored_ = false;
  climb_ratios_.clear();
  odom_alignment_yaw_ = 0.0;
  odom_alignment_translation_.setZero();
  tracker_was_tracking_ = false;
}

void StateEstimator::initialize(double time) {
  FilterCore c;
  c.time = time;
  c.x.setZero();
  c.P.setZero();
  // The world frame is defined here: origin below the drone, x along its heading. Position and yaw are known
  // exactly by definition; a tiny variance keeps P positive definite.
  const double v = options_.initial_velocity_sigma * options_.initial_velocity_sigma;
  const double a = options_.initial_attitude_sigma * options_.initial_attitude_sigma;
  const double r = options_.initial_yaw_rate_sigma * options_.initial_yaw_rate_sigma;
  c.P.diagonal() << 1e-6, 1e-6, 1e-6, v, v, v, a, a, 1e-6, r;
  base_ = c;
  current_ = c;
  events_.clear();
  initialized_ = true;
}

// ----- inputs ------------------------------------------------------------------------------------------------

InputResult StateEstimator::addNavdata(const NavdataMeasurement& m) {
  ++counters_.navdata_received;
  const NavdataOptions& o = options_.navdata;
  const bool finite = std::isfinite(m.stamp) && std::isfinite(m.roll) && std::isfinite(m.pitch) &&
                      std::isfinite(m.yaw) && std::isfinite(m.vx) && std::isfinite(m.vy) && std::isfinite(m.vz) &&
                      std::isfinite(m.altitude);
  if (!finite || std::fabs(m.roll) > o.max_tilt || std::fabs(m.pitch) > o.max_tilt ||
      std::fabs(m.yaw) > 4.0 * kPiValue || std::fabs(m.vx) > o.max_velocity || std::fabs(m.vy) > o.max_velocity ||
      std::fabs(m.vz) > o.max_velocity || m.altitude < 0.0 || m.altitude > o.max_altitude) {
    ++counters_.navdata_invalid;
    return InputResult::Invalid;
  }
  const double t = m.stamp - delays_.navdata;
  if (initialized_ && (t > current_.time + options_.max_time_jump || t < base_.time)) {
    // Out of the buffer's reach: a late packet, a garbage stamp, or a clock that really jumped. Only the last
    // is confirmed by the packets that follow it.
    jump_count_ = jump_count_ > 0 && std::fabs(t - jump_candidate_) < 1.0 ? jump_count_ + 1 : 1;
    jump_candidate_ = t;
    if (jump_count_ < options_.clock_jump_confirmations) {
      if (t < base_.time) {
        ++counters_.navdata_too_old;
        return InputResult::TooOld;
      }
      ++counters_.time_jumps;
      return InputResult::TimeJump;
    }
    ++counters_.clock_resets;
    reset();
  }
  jump_count_ = 0;
  if (!initialized_) initialize(t);
  Event e;
  e.kind = Event::Kind::Navdata;
  e.time = t;
  e.sequence = sequence_++;
  e.navdata = m;
  insert(std::move(e));  // within [base, newest + max_time_jump]: always accepted
  ++counters_.navdata_fused;
  recordOdometry(m, t);
  return InputResult::Accepted;
}

InputResult StateEstimator::addCommand(const CommandSample& c) {
  ++counters_.commands_received;
  const ControlInput& u = c.u;
  const bool finite = std::isfinite(c.stamp) && std::isfinite(u.linear_x) && std::isfinite(u.linear_y) &&
                      std::isfinite(u.linear_z) && std::isfinite(u.angular_z);
  // [tum]: a command with |u| > 1.01 is not one the drone can have received.
  if (!finite || std::fabs(u.linear_x) > 1.01 || std::fabs(u.linear_y) > 1.01 || std::fabs(u.linear_z) > 1.01 ||
      std::fabs(u.angular_z) > 1.01) {
    ++counters_.commands_invalid;
    return InputResult::Invalid;
  }
  const double t = c.stamp + delays_.control;
  if (initialized_ && t > current_.time + options_.max_time_jump) {
    ++counters_.time_jumps;
    return InputResult::TimeJump;
  }
  if (initialized_ && t + options_.command_timeout < base_.time) {
    ++counters_.commands_too_old;  // it stopped acting before anything the buffer can still change
    return InputResult::TooOld;
  }
  Command cmd;
  cmd.time = t;
  cmd.sequence = sequence_++;
  cmd.u.linear_x = std::clamp(u.linear_x, -1.0, 1.0);
  cmd.u.linear_y = std::clamp(u.linear_y, -1.0, 1.0);
  cmd.u.linear_z = std::clamp(u.linear_z, -1.0, 1.0);
  cmd.u.angular_z = std::clamp(u.angular_z, -1.0, 1.0);
  const auto pos = std::upper_bound(commands_.begin(), commands_.end(), cmd, [](const Command& a, const Command& b) {
    return a.time < b.time || (a.time == b.time && a.sequence < b.sequence);
  });
  commands_.insert(pos, cmd);
  if (initialized_ && cmd.time < current_.time) {
    // The command acts inside what was already predicted: re-process from the first event after it.
    if (cmd.time < base_.time) ++counters_.commands_too_old;
    auto first = std::upper_bound(events_.begin(), events_.end(), cmd.time,
                                  [](double t, const Event& e) { return t < e.time; });
    if (first != events_.end()) processFrom(first, nullptr);
  }
  return InputResult::Accepted;
}

InputResult StateEstimator::addVisualPose(const VisualPose& p) {
  ++counters_.visual_received;
  const double qn = p.orientation.coeffs().norm();
  if (!std::isfinite(p.stamp) || !p.position.allFinite() || !p.orientation.coeffs().allFinite() || qn < 0.5 ||
      qn > 2.0 || p.position.norm() > 1e6) {
    ++counters_.visual_invalid;
    return InputResult::Invalid;
  }
  if (!initialized_) {
    ++counters_.visual_not_initialized;
    return InputResult::NotInitialized;
  }
  if ((tracker_status_ == TrackerStatus::Lost || tracker_status_ == TrackerStatus::Initializing) &&
      tracker_status_stamp_ >= p.stamp) {
    ++counters_.visual_not_tracking;
    return InputResult::NotTracking;
  }
  if (p.stamp - delays_.video > current_.time + options_.max_time_jump) {
    ++counters_.time_jumps;
    return InputResult::TimeJump;
  }
  Event e;
  e.kind = Event::Kind::Visual;
  e.time = p.stamp - delays_.video;
  e.sequence = sequence_++;
  e.visual = p;
  e.visual.orientation.normalize();
  e.after_tracking_loss = lost_since_fused_;
  const InputResult r = insert(std::move(e));
  if (r == InputResult::TooOld) ++counters_.visual_too_old;
  return r;
}

void StateEstimator::setTrackerStatus(TrackerStatus status, double stamp) {
  const bool tracking = status == TrackerStatus::Good || status == TrackerStatus::Dodgy;
  if (status == TrackerStatus::Lost) lost_since_fused_ = true;
  if (status == TrackerStatus::Initializing && tracker_was_tracking_) {
    // A new map: its frame and scale have nothing to do with the old one's.
    transform_.clear();
    scale_.clear();
    pair_ = PairInterval{};
    pending_pair_ = PendingPair{};
    have_accepted_pose_ = false;
    fixpoint_locked_ = false;
    tracker_was_tracking_ = false;
    anchored_ = false;
    origin_valid_ = false;  // the new map's origin comes with its first tracked frame
    climb_ratios_.clear();
    placed_by_climb_ = false;
    ++counters_.map_resets;
  }
  if (tracking) tracker_was_tracking_ = true;
  if (!tracking) pair_.open = false;
  tracker_status_ = status;
  if (std::isfinite(stamp)) tracker_status_stamp_ = stamp;
}

void StateEstimator::setMapOrigin(double stamp, const Eigen::Isometry3d& slam_from_camera) {
  if (!std::isfinite(stamp) || !slam_from_camera.matrix().allFinite()) return;
  const double t = stamp - delays_.video;
  if (origin_valid_ && std::abs(t - origin_time_) < 1e-6) return;
  origin_valid_ = true;
  origin_time_ = t;
  origin_pose_ = slam_from_camera;
}

bool StateEstimator::filterPoseAt(double t, Eigen::Vector3d& position, double& yaw) const {
  // The final history, then the buffered events' states: one time-sorted sequence.
  const auto sample = [&](std::size_t i, double& time, Eigen::Vector3d& p, double& y) {
    if (i < history_.size()) {
      time = history_[i].time;
      p = history_[i].position;
      y = history_[i].yaw;
    } else {
      const FilterCore& c = events_[i - history_.size()].after;
      time = c.time;
      p = c.x.head<3>();
      y = c.x[kYaw];
    }
  };
  // Events still being processed (the one being fused now, those after it) have no state yet.
  std::size_t processed = events_.size();
  while (processed > 0 && !(events_[processed - 1].after.time >= events_[processed - 1].time)) --processed;
  const std::size_t n = history_.size() + processed;
  if (n < 2 || !std::isfinite(t)) return false;
  double t0 = 0.0, t1 = 0.0, y0 = 0.0, y1 = 0.0;
  Eigen::Vector3d p0, p1;
  sample(0, t0, p0, y0);
  sample(n - 1, t1, p1, y1);
  if (t < t0 || t > t1) return false;
  std::size_t lo = 0, hi = n - 1;  // binary search: sample(lo).time <= t < sample(hi).time
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    double tm, ym;
    Eigen::Vector3d pm;
    sample(mid, tm, pm, ym);
    (tm <= t ? lo : hi) = mid;
  }
  sample(lo, t0, p0, y0);
  sample(hi, t1, p1, y1);
  const double f = t1 > t0 ? std::clamp((t - t0) / (t1 - t0), 0.0, 1.0) : 0.0;
  position = p0 + f * (p1 - p0);
  yaw = wrapAngle(y0 + f * wrapAngle(y1 - y0));
  return true;
}

bool StateEstimator::lockScaleFixpoint() {
  if (!have_accepted_pose_) return false;
  fixpoint_ = last_accepted_camera_;
  fixpoint_locked_ = true;
  return true;
}

// ----- the buffer ----------------------------------------------------------------------------------------------

InputResult StateEstimator::insert(Event&& event) {
  if (event.time < base_.time) return InputResult::TooOld;
  const auto pos = std::upper_bound(events_.begin(), events_.end(), event, [](const Event& a, const Event& b) {
    return a.time < b.time || (a.time == b.time && a.sequence < b.sequence);
  });
  const auto it = events_.insert(pos, std::move(event));
  processFrom(it, &*it);
  trim();
  return InputResult::Accepted;
}

void StateEstimator::processFrom(std::deque<Event>::iterator first, const Event* fresh) {
  FilterCore core = first == events_.begin() ? base_ : std::prev(first)->after;
  std::uint64_t replayed = 0;
  for (auto it = first; it != events_.end(); ++it) {
    const bool is_fresh = &*it == fresh;
    if (!is_fresh) ++replayed;
    predictTo(core, it->time);
    if (it->kind == Event::Kind::Navdata) {
      applyNavdata(core, it->navdata, is_fresh);
    } else {
      applyVisual(core, it->visual, it->after_tracking_loss, is_fresh);
    }
    if (!finiteCore(core.x, core.P)) {
      // Never let a non-finite value in: undo this event (keep the time moving).
      core = it == events_.begin() ? base_ : std::prev(it)->after;
      core.time = it->time;
      ++counters_.numerical_recoveries;
    }
    it->after = core;
  }
  current_ = core;
  if (replayed > 0) {
    ++counters_.replays;
    counters_.replayed_events += replayed;
  }
}

void StateEstimator::trim() {
  if (events_.empty()) return;
  const double oldest = events_.back().time - options_.buffer_duration;
  while (!events_.empty() && events_.front().time < oldest) {
    base_ = events_.front().after;
    events_.pop_front();
    // States that leave the buffer are final: the map origin is looked up among them (every 20 ms).
    if (history_.empty() || base_.time - history_.back().time >= 0.02) {
      history_.push_back({base_.time, base_.x.head<3>(), base_.x[kYaw]});
      while (history_.front().time < base_.time - options_.visual.anchor_history) history_.pop_front();
    }
  }
  // Keep the command that acts at the base time and everything after it.
  while (commands_.size() >= 2 && commands_[1].time <= base_.time) commands_.pop_front();
}

// ----- prediction ----------------------------------------------------------------------------------------------

void StateEstimator::predictTo(FilterCore& core, double t1) const {
  double t = core.time;
  if (!(t1 > t)) return;
  auto next = std::upper_bound(commands_.begin(), commands_.end(), t,
                               [](double v, const Command& c) { return v < c.time; });
  while (t < t1) {
    ControlInput u;  // zero: no command acts (none yet, or the last one is stale)
    double end = t1;
    if (next != commands_.begin()) {
      const Command& active = *std::prev(next);
      const double expiry = active.time + options_.command_timeout;
      if (t < expiry) {
        u = active.u;
        end = std::min(end, expiry);
      }
    }
    if (next != commands_.end()) end = std::min(end, next->time);
    integrate(core, u, end - t);
    t = end;
    while (next != commands_.end() && next->time <= t) ++next;
  }
  core.time = t1;
}

void StateEstimator::integrate(FilterCore& core, const ControlInput& u, double dt) const {
  if (!(dt > 0.0)) return;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / options_.max_step - 1e-9)));
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    const StateMatrix F = predictJacobian(core.x, u, h, options_.model);
    core.x = predictStep(core.x, u, h, options_.model);
    propagateCovariance(core.P, F);
    addProcessNoise(core.P, h, options_.noise.process);
  }
  capVariances(core.P);
}

void StateEstimator::capVariances(StateMatrix& P) const {
  for (int i = 0; i < kStateSize; ++i) {
    const double cap = i <= kZ               ? options_.max_position_variance
                       : i <= kVz            ? options_.max_velocity_variance
                       : i == kYawRate       ? options_.max_yaw_rate_variance
                                             : options_.max_angle_variance;
    if (P(i, i) > cap) {
      // Scaling row and column keeps P positive semi-definite and the correlations as they were.
      const double f = std::sqrt(cap / P(i, i));
      P.row(i) *= f;
      P.col(i) *= f;
    }
  }
}

// ----- updates -------------------------------------------------------------------------------------------------

bool StateEstimator::scalarUpdate(FilterCore& core, const int* idx, const double* h, int n, double innovation,
                                  double variance) const {
  StateVector ph = h[0] * core.P.col(idx[0]);
  for (int k = 1; k < n; ++k) ph += h[k] * core.P.col(idx[k]);
  double s = variance;
  for (int k = 0; k < n; ++k) s += h[k] * ph[idx[k]];
  if (!(s > 0.0) || !std::isfinite(s) || !std::isfinite(innovation)) return false;
  core.x += ph * (innovation / s);
  // P -= ph ph^T / s as u u^T: exactly symmetric.
  const StateVector w = ph / std::sqrt(s);
  core.P.noalias() -= w * w.transpose();
  return true;
}

void StateEstimator::applyNavdata(FilterCore& core, const NavdataMeasurement& m, bool) {
  const NoiseOptions& no = options_.noise;
  const NavdataOptions& nav = options_.navdata;
  const double t = core.time;
  const bool vision = core.last_visual_position >= t - options_.visual.active_timeout;

  // Sequential scalar updates of one linearisation (at the prior x0): with a diagonal R this is the batch EKF
  // update. Each innovation is z - h(x0) - H (x - x0).
  const StateVector x0 = core.x;
  const double c = std::cos(x0[kYaw]), s = std::sin(x0[kYaw]);
  auto update = [&](const int* idx, const double* h, int n, double z_minus_h0, double sigma) {
    double corr = 0.0;
    for (int k = 0; k < n; ++k) corr += h[k] * (core.x[idx[k]] - x0[idx[k]]);
    scalarUpdate(core, idx, h, n, z_minus_h0 - corr, sigma * sigma);
  };

  double sv = no.navdata_velocity;
  if (vision) sv *= no.navdata_velocity_vision_factor;
  if (!m.velocity_from_vision) sv *= no.navdata_velocity_fallback_factor;
  {
    const int idx[3] = {kVx, kVy, kYaw};
    const double hx[3] = {c, s, -s * x0[kVx] + c * x0[kVy]};
    update(idx, hx, 3, m.vx - (c * x0[kVx] + s * x0[kVy]), sv);
    const double hy[3] = {-s, c, -c * x0[kVx] - s * x0[kVy]};
    update(idx, hy, 3, m.vy - (-s * x0[kVx] + c * x0[kVy]), sv);
  }
  const double one = 1.0;
  if (no.use_navdata_vz) {
    const int idx = kVz;
    update(&idx, &one, 1, m.vz - x0[kVz], no.navdata_vz);
  }
  {
    const int ir = kRoll, ip = kPitch;
    update(&ir, &one, 1, m.roll - x0[kRoll], no.navdata_attitude);
    update(&ip, &one, 1, m.pitch - x0[kPitch], no.navdata_attitude);
  }

  // Altitude against its baseline (method.md §4): without vision the baseline holds, so z follows the sonar
  // relative to the floor it was set over; with vision it moves with every reading, so only the sonar's
  // increments are used and the visual z holds the absolute height. A step between readings larger than any
  // climb is a floor edge (a table below): re-baseline instead of fusing it.
  const double a = m.altitude;
  bool altitude_fused = false;
  if (!core.have_altitude) {
    core.have_altitude = true;
    core.x[kZ] = a;
    core.P.row(kZ).setZero();
    core.P.col(kZ).setZero();
    core.P(kZ, kZ) = no.navdata_height * no.navdata_height;
    core.z_base_filter = a;
    core.z_base_sensor = a;
    core.last_altitude_fused = t;
  } else {
    const double jump = vision ? nav.altitude_jump_vision : nav.altitude_jump;
    // 0 is the firmware's "on the ground": leaving or reaching it is a real change of height, not a floor edge.
    const bool on_ground_edge = core.last_altitude <= 0.0 || a <= 0.0;
    if (std::fabs(a - core.last_altitude) > jump && !on_ground_edge) {
      core.z_base_filter = core.x[kZ];
      core.z_base_sensor = a;
      ++counters_.altitude_jumps;
    } else if (a != core.last_altitude || t - core.last_altitude_fused >= nav.altitude_refresh) {
      const double z_obs = core.z_base_filter + (a - core.z_base_sensor);
      const int idx = kZ;
      update(&idx, &one, 1, z_obs - x0[kZ], vision ? no.navdata_height_vision : no.navdata_height);
      core.last_altitude_fused = t;
      altitude_fused = true;
    }
  }
  core.last_altitude = a;

  // Yaw against its baseline: navdata yaw has an arbitrary offset and drifts; differences are wrapped.
  bool yaw_fused = false;
  if (!core.have_yaw) {
    core.have_yaw = true;
    core.yaw_base_filter = core.x[kYaw];
    core.yaw_base_sensor = m.yaw;
  } else if (std::fabs(wrapAngle(m.yaw - core.last_nav_yaw)) > nav.yaw_jump) {
    core.yaw_base_filter = core.x[kYaw];
    core.yaw_base_sensor = m.yaw;
    ++counters_.yaw_jumps;
  } else {
    const double yaw_obs = core.yaw_base_filter + wrapAngle(m.yaw - core.yaw_base_sensor);
    const int idx = kYaw;
    update(&idx, &one, 1, wrapAngle(yaw_obs - x0[kYaw]), vision ? no.navdata_yaw_vision : no.navdata_yaw);
    yaw_fused = true;
  }
  core.last_nav_yaw = m.yaw;
  core.x[kYaw] = wrapAngle(core.x[kYaw]);

  if (vision) {
    if (altitude_fused) {
      core.z_base_filter = core.x[kZ];
      core.z_base_sensor = a;
    }
    if (yaw_fused) {
      core.yaw_base_filter = core.x[kYaw];
      core.yaw_base_sensor = m.yaw;
    }
  }
}

namespace {

// The joint update of M selected states with measurement covariance R; returns false (nothing changed) when S is not
// positive definite or the squared Mahalanobis distance exceeds `gate` (then *d2 is set).
template <int M>
bool selectedUpdate(StateVector& x, StateMatrix& P, const int (&sel)[M], const Eigen::Matrix<double, M, 1>& nu,
                    const Eigen::Matrix<double, M, M>& R, double gate, double* d2) {
  Eigen::Matrix<double, M, M> S;
  Eigen::Matrix<double, kStateSize, M> PHt;
  for (int j = 0; j < M; ++j) {
    PHt.col(j) = P.col(sel[j]);
    for (int i = 0; i < M; ++i) S(i, j) = P(sel[i], sel[j]) + R(i, j);
  }
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    *d2 = kInf;
    return false;
  }
  const Eigen::Matrix<double, M, 1> white = llt.matrixL().solve(nu);
  *d2 = white.squaredNorm();
  if (!(*d2 <= gate)) return false;
  const Eigen::Matrix<double, kStateSize, M> K = llt.solve(PHt.transpose()).transpose();
  x += K * nu;
  P.noalias() -= K * PHt.transpose();
  const StateMatrix sym = 0.5 * (P + P.transpose());
  P = sym;
  return true;
}

}  // namespace

StateEstimator::VisualOutcome StateEstimator::applyVisual(FilterCore& core, const VisualPose& p,
                                                          bool after_tracking_loss, bool fresh) {
  const VisualOptions& vo = options_.visual;
  const NoiseOptions& no = options_.noise;
  Eigen::Isometry3d slam_from_camera = Eigen::Isometry3d::Identity();
  slam_from_camera.linear() = p.orientation.toRotationMatrix();
  slam_from_camera.translation() = p.position;
  const Eigen::Vector3d slam_rpy = rollPitchYaw(bodyRotationInSlam(slam_from_camera, options_.body_from_camera));
  if (fresh) completePendingPair(core.time);
  auto outcome = [&](VisualOutcome o) {
    if (fresh) {
      switch (o) {
        case VisualOutcome::Fused: ++counters_.visual_fused; break;
        case VisualOutcome::Gated: ++counters_.visual_gated; break;
        case VisualOutcome::AttitudeRejected: ++counters_.visual_attitude_rejected; break;
        case VisualOutcome::WarmingUp: ++counters_.visual_warming_up; break;
        case VisualOutcome::Unused: break;
      }
    }
    return o;
  };

  // [tum]'s attitude check: the map's z is vertical, so its roll and pitch must agree with the filter's
  // (navdata-driven) ones; a pose that does not is a tracking failure, whatever the tracker says.
  if (std::fabs(slam_rpy[0] - core.x[kRoll]) > vo.attitude_consistency ||
      std::fabs(slam_rpy[1] - core.x[kPitch]) > vo.attitude_consistency) {
    core.good_streak = 0;
    if (fresh) buildScalePair(core, slam_from_camera, false);
    return outcome(VisualOutcome::AttitudeRejected);
  }
  ++core.good_streak;
  if (core.good_streak < vo.good_frames_before_fusion) return outcome(VisualOutcome::WarmingUp);

  if (!transform_.oriented()) {
    if (!fresh) return outcome(VisualOutcome::Unused);
    Eigen::Vector3d origin_world;
    double origin_yaw = 0.0;
    if (vo.anchor_at_map_origin && origin_valid_ && filterPoseAt(origin_time_, origin_world, origin_yaw)) {
      // The yaw the filter had when the map's first keyframe was taken (see anchor_at_map_origin).
      const Eigen::Vector3d origin_rpy = rollPitchYaw(bodyRotationInSlam(origin_pose_, options_.body_from_camera));
      transform_.orient(origin_yaw, origin_rpy[2]);
    } else {
      transform_.orient(core.x[kYaw], slam_rpy[2]);
    }
  }
  const Eigen::Vector3d& camera = slam_from_camera.translation();
  if (!transform_.placed() && fresh) {
    double known = scale_.estimate().valid ? scale_.estimate().scale : vo.initial_scale;
    if (known <= 0.0) {
      // The climb since the map's origin (the sonar against the map) places the map at once.
      // The median over the first poses high enough: one pose, a young map's first, can be off by 15 %.
      known = 0.0;
      const double ratio = scaleFromTheClimb(slam_from_camera, core);
      if (ratio > 0.0) climb_ratios_.push_back(ratio);
      if (static_cast<int>(climb_ratios_.size()) >= vo.climb_scale_poses) {
        std::vector<double> sorted = climb_ratios_;
        std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
        known = sorted[sorted.size() / 2];
        climb_ratios_.clear();
      }
      // Not kept as a scale pair: measured on the young map, it can differ by up to ~10 % from what the map's
      // later adjustments make of it (the first keyframes with a wider baseline); the pairs take over from it.
    }
    const bool from_the_climb = known > 0.0 && !scale_.estimate().valid && !(vo.initial_scale > 0.0);
    if (known > 0.0 && !placeAtMapOrigin(known)) {
      transform_.placeBody(known, slam_from_camera, options_.body_from_camera, core.x.head<3>());
      scale_anchor_ = camera;
    } else if (from_the_climb) {
      placed_by_climb_ = true;  // anchored at the origin by the climb: refined below until the pairs take over
      // The sums start with the placement's poses (climb_scale_poses of them at about this height), so that the
      // first refinement does not jump to one pose's ratio.
      const double dz = camera.z() - origin_pose_.translation().z();
      climb_zz_ = vo.climb_scale_poses * dz * dz;
      climb_hz_ = known * climb_zz_;
    }
  } else if (fresh && placed_by_climb_ && vo.climb_scale_refine && anchored_ && !fixpoint_locked_) {
    refineClimbScale(slam_from_camera, core);
  }
  const BodyPose body = transform_.bodyPose(slam_from_camera, options_.body_from_camera);

  bool fused;
  double d2 = 0.0;
  const double ra = no.visual_attitude * no.visual_attitude, ry = no.visual_yaw * no.visual_yaw;
  const bool with_position = transform_.placed();
  if (with_position) {
    const int sel[6] = {kX, kY, kZ, kRoll, kPitch, kYaw};
    Eigen::Matrix<double, 6, 1> nu, r;
    nu << body.position - core.x.head<3>(), body.rpy[0] - core.x[kRoll], body.rpy[1] - core.x[kPitch],
        wrapAngle(body.rpy[2] - core.x[kYaw]);
    r << no.visual_xy * no.visual_xy, no.visual_xy * no.visual_xy, no.visual_z * no.visual_z, ra, ra, ry;
    Eigen::Matrix<double, 6, 6> R = r.asDiagonal();
    // The scale's own uncertainty: lambda is off by ~sigma_lambda, which moves this position by sigma_lambda
    // times its distance from where the transform was pinned.
    const double sigma_lambda = scale_.estimate().valid ? scale_.estimate().sigma
                                                        : vo.initial_scale_relative_sigma * transform_.scale();
    const Eigen::Vector3d lever = transform_.directionToWorld(camera - scale_anchor_) * sigma_lambda;
    R.topLeftCorner<3, 3>() += lever * lever.transpose();
    // After a tracking loss the filter holds the navdata drift of the gap; decided by what the event carries and
    // the filter's own state, so that a replay of this event decides the same. (Poses gated for a while without a
    // loss are not re-acquired: that is a map that moved, the resync's case.)
    const bool reacquiring = after_tracking_loss && std::isfinite(core.last_visual_position) &&
                             core.time - core.last_visual_position > vo.reacquire_gap;
    if ((position_unknown_ && fresh) || reacquiring) {
      // The map was just anchored at its origin, or vision is back after a gap: the filter's position holds the
      // navdata drift since, which nothing observed; it is this far off, and its covariance must say so, or the
      // gate would refuse the map.
      const Eigen::Vector3d d = nu.head<3>();
      core.P.block<3, 3>(kX, kX) += d * d.transpose() + 0.05 * 0.05 * Eigen::Matrix3d::Identity();
      position_unknown_ = false;
      if (reacquiring && fresh) ++counters_.visual_reacquisitions;
    }
    fused = selectedUpdate<6>(core.x, core.P, sel, nu, R, gate6_, &d2);
  } else {
    const int sel[3] = {kRoll, kPitch, kYaw};
    Eigen::Matrix<double, 3, 1> nu, r;
    nu << body.rpy[0] - core.x[kRoll], body.rpy[1] - core.x[kPitch], wrapAngle(body.rpy[2] - core.x[kYaw]);
    r << ra, ra, ry;
    const Eigen::Matrix<double, 3, 3> R = r.asDiagonal();
    fused = selectedUpdate<3>(core.x, core.P, sel, nu, R, gate3_, &d2);
  }
  if (!fused) {
    ++core.reject_streak;
    if (fresh && core.reject_streak >= vo.resync_after_rejections) {
      // The map moved under us (a relocalisation into another part of it, a bad map merge): realign the
      // transform to the filter, keeping the scale, rather than rejecting the tracker forever.
      transform_.orient(core.x[kYaw], slam_rpy[2]);
      if (transform_.placed()) {
        transform_.placeBody(transform_.scale(), slam_from_camera, options_.body_from_camera, core.x.head<3>());
        scale_anchor_ = camera;
      }
      core.reject_streak = 0;
      ++counters_.visual_resyncs;
    }
    if (fresh) buildScalePair(core, slam_from_camera, false);
    return outcome(VisualOutcome::Gated);
  }
  core.reject_streak = 0;
  core.x[kYaw] = wrapAngle(core.x[kYaw]);
  if (with_position) core.last_visual_position = core.time;
  if (with_position && fresh) lost_since_fused_ = false;
  if (fresh) buildScalePair(core, slam_from_camera, true);
  return outcome(VisualOutcome::Fused);
}

// ----- scale pairs ---------------------------------------------------------------------------------------------

void StateEstimator::buildScalePair(const FilterCore& core, const Eigen::Isometry3d& slam_from_camera,
                                    bool accepted) {
  if (!accepted || !transform_.oriented()) {
    pair_.open = false;  // [tum]: an interval only spans consecutive good frames
    return;
  }
  have_accepted_pose_ = true;
  last_accepted_camera_ = slam_from_camera.translation();
  const VisualOptions& vo = options_.visual;
  const double t = core.time;
  // The pair relates CAMERA displacements: x = the camera's displacement in the map (SLAM units, exact, needs no
  // scale), y = the body's metric displacement plus the camera's metric motion about the body from the change
  // of attitude (the 0.21 m lever turning with yaw). Body displacements in SLAM units would need lambda for
  // the lever, which is what is being estimated.
  const Eigen::Vector3d camera = slam_from_camera.translation();
  const Eigen::Vector3d lever =
      bodyRotationInSlam(slam_from_camera, options_.body_from_camera) * options_.body_from_camera.translation();
  if (!pair_.open || t < pair_.start_time || t - pair_.start_time > vo.pair_max_interval) {
    pair_.open = true;
    pair_.start_time = t;
    pair_.start_camera = camera;
    pair_.start_lever = lever;
    pair_.frames = 1;
    return;
  }
  ++pair_.frames;
  if (t - pair_.start_time < vo.pair_interval) return;

  if (pending_pair_.active) ++counters_.scale_pairs_rejected;  // never covered by navdata: superseded
  pending_pair_.active = true;
  pending_pair_.pair = ScalePair{};
  pending_pair_.pair.visual = transform_.directionToWorld(camera - pair_.start_camera);
  pending_pair_.pair.start_time = pair_.start_time;
  pending_pair_.pair.end_time = t;
  pending_pair_.lever_change = transform_.directionToWorld(lever - pair_.start_lever);
  pending_pair_.world_yaw = core.x[kYaw];
  pending_pair_.slam_from_camera = slam_from_camera;
  pending_pair_.world_body = core.x.head<3>();
  pair_.start_time = t;
  pair_.start_camera = camera;
  pair_.start_lever = lever;
  pair_.frames = 1;
}

void StateEstimator::completePendingPair(double now) {
  if (!pending_pair_.active) return;
  ScalePair& sp = pending_pair_.pair;
  if (now < sp.end_time + options_.visual.pair_completion_delay) return;
  if (odometry_history_.empty() || odometry_history_.back().time < sp.end_time) {
    // Navdata has not caught up with the video yet; give up when it stays behind for longer than the buffer.
    if (now - sp.end_time > options_.buffer_duration) {
      pending_pair_.active = false;
      ++counters_.scale_pairs_rejected;
    }
    return;
  }
  pending_pair_.active = false;
  DeadReckoningOutput at_end;
  if (!odometryAt(sp.end_time, at_end) ||
      !metricDisplacement(sp.start_time, sp.end_time, wrapAngle(pending_pair_.world_yaw - at_end.yaw), sp.metric,
                          sp.z_corrupted)) {
    ++counters_.scale_pairs_rejected;
    return;
  }
  sp.metric += pending_pair_.lever_change;
  if (scale_.add(sp) != ScalePairResult::Added) {
    ++counters_.scale_pairs_rejected;
    return;
  }
  ++counters_.scale_pairs_added;
  const ScaleEstimate& e = scale_.estimate();
  if (!e.valid || !std::isfinite(e.scale) || e.scale <= 0.0) {
    ++counters_.scale_rejected;
    return;
  }
  if (!transform_.placed()) {
    if (!placeAtMapOrigin(e.scale)) {
      transform_.placeBody(e.scale, pending_pair_.slam_from_camera, options_.body_from_camera,
                           pending_pair_.world_body);
      scale_anchor_ = pending_pair_.slam_from_camera.translation();
    }
  } else {
    scale_anchor_ = fixpoint_locked_ ? fixpoint_
                    : anchored_      ? origin_pose_.translation()
                                     : pending_pair_.slam_from_camera.translation();
    transform_.rescale(scaleInUse(), scale_anchor_);
  }
}

bool StateEstimator::placeAtMapOrigin(double scale) {
  Eigen::Vector3d world;
  double yaw = 0.0;
  if (!options_.visual.anchor_at_map_origin || !origin_valid_ || !filterPoseAt(origin_time_, world, yaw)) return false;
  transform_.placeBody(scale, origin_pose_, options_.body_from_camera, world);
  scale_anchor_ = origin_pose_.translation();
  anchored_ = true;
  position_unknown_ = true;
  origin_world_ = world;
  return true;
}

double StateEstimator::scaleFromTheClimb(const Eigen::Isometry3d& slam_from_camera, const FilterCore& core) const {
  const VisualOptions& vo = options_.visual;
  Eigen::Vector3d origin_world;
  double origin_yaw = 0.0;
  if (!(vo.climb_scale_min_height > 0.0) || !vo.anchor_at_map_origin || !origin_valid_ ||
      !filterPoseAt(origin_time_, origin_world, origin_yaw)) {
    return 0.0;
  }
  // The cameras' heights: the filter's body height plus the mount's lever turned by the attitude (the origin's
  // attitude taken level: on the ground or in a hover).
  const Eigen::Vector3d lever = options_.body_from_camera.translation();
  const double z1 = core.x[kZ] + (rotationFromRollPitchYaw(core.x[kRoll], core.x[kPitch], core.x[kYaw]) * lever).z();
  const double z0 = origin_world.z() + lever.z();
  const double dz_world = z1 - z0;
  const double dz_slam = slam_from_camera.translation().z() - origin_pose_.translation().z();
  if (std::fabs(dz_world) < vo.climb_scale_min_height || dz_slam * dz_world <= 0.0) return 0.0;
  const double scale = dz_world / dz_slam;
  return std::isfinite(scale) && scale > 1e-3 && scale < 1e3 ? scale : 0.0;
}

void StateEstimator::refineClimbScale(const Eigen::Isometry3d& slam_from_camera, const FilterCore& core) {
  const VisualOptions& vo = options_.visual;
  // The sonar's height (the dead reckoning's altitude), not the filter's: once the map is placed the filter's height
  // holds the visual heights that this very scale makes.
  DeadReckoningOutput now;
  if (!odometryAt(core.time, now)) return;
  const Eigen::Vector3d lever = options_.body_from_camera.translation();
  const double lever_z = (rotationFromRollPitchYaw(core.x[kRoll], core.x[kPitch], core.x[kYaw]) * lever).z();
  if (std::fabs(now.z - core.x[kZ]) > vo.climb_refine_max_disagreement) return;  // furniture under the sonar
  const double dh = (now.z + lever_z) - (origin_world_.z() + lever.z());
  const double dz = slam_from_camera.translation().z() - origin_pose_.translation().z();
  if (std::fabs(dh) < vo.climb_scale_min_height || dh * dz <= 0.0) return;
  if (vo.climb_scale_memory > 0) {
    const double keep = 1.0 - 1.0 / vo.climb_scale_memory;
    climb_hz_ *= keep;
    climb_zz_ *= keep;
  }
  climb_hz_ += dh * dz;
  climb_zz_ += dz * dz;
  const double scale = scaleInUse();
  if (!std::isfinite(scale) || scale <= 1e-3 || scale >= 1e3) return;
  if (std::fabs(scale / transform_.scale() - 1.0) < 1e-4) return;
  scale_anchor_ = origin_pose_.translation();
  transform_.rescale(scale, scale_anchor_);
  ++counters_.climb_scale_refinements;
}

double StateEstimator::scaleInUse() const {
  const VisualOptions& vo = options_.visual;
  const ScaleEstimate& pairs = scale_.estimate();
  const bool have_pairs = pairs.valid && std::isfinite(pairs.scale) && pairs.scale > 0.0;
  const double climb = placed_by_climb_ && climb_zz_ > 0.0 ? climb_hz_ / climb_zz_ : 0.0;
  const bool have_climb = std::isfinite(climb) && climb > 0.0;
  if (!have_climb) return have_pairs ? pairs.scale : 0.0;
  if (!have_pairs) return climb;
  const double var_climb = std::pow(vo.climb_scale_sigma * climb, 2);
  const double sigma_pairs = pairs.sigma > 0.0 ? pairs.sigma : vo.initial_scale_relative_sigma * pairs.scale;
  const double var_pairs = sigma_pairs * sigma_pairs + std::pow(vo.pair_scale_bias * pairs.scale, 2);
  return (climb / var_climb + pairs.scale / var_pairs) / (1.0 / var_climb + 1.0 / var_pairs);
}

bool StateEstimator::metricDisplacement(double t0, double t1, double world_from_nav_yaw, Eigen::Vector3d& d,
                                        bool& z_corrupted) const {
  DeadReckoningOutput a, b;
  if (!odometryAt(t0, a) || !odometryAt(t1, b)) return false;
  z_corrupted = false;
  auto it = std::upper_bound(odometry_history_.begin(), odometry_history_.end(), t0,
                             [](double t, const OdometrySample& s) { return t < s.time; });
  for (; it != odometry_history_.end() && it->time <= t1; ++it) {
    if (it->gap_before) return false;  // [tum]: a navdata gap spoils the whole pair
    if (it->altitude_jump) z_corrupted = true;
  }
  // Without a sonar reading after an end (a sonar that stopped updating, out of range), its held value.
  double z0 = a.z, z1 = b.z;
  altitudeAt(t0, z0);
  altitudeAt(t1, z1);
  const double c = std::cos(world_from_nav_yaw), s = std::sin(world_from_nav_yaw);
  const double dx = b.x - a.x, dy = b.y - a.y;
  d = Eigen::Vector3d(c * dx - s * dy, s * dx + c * dy, z1 - z0);
  return true;
}

bool StateEstimator::altitudeAt(double t, double& z) const {
  // The readings just before and after t.
  auto after = std::upper_bound(odometry_history_.begin(), odometry_history_.end(), t,
                                [](double v, const OdometrySample& s) { return v < s.time; });
  auto next = after;
  while (next != odometry_history_.end() && !next->altitude_reading) ++next;
  if (next == odometry_history_.end()) return false;
  auto prev = after;
  while (prev != odometry_history_.begin()) {
    --prev;
    if (prev->altitude_reading) {
      const double f = (t - prev->time) / (next->time - prev->time);
      z = interpolate(prev->out.z, next->out.z, f);
      return true;
    }
  }
  return false;
}

// ----- odometry-only path --------------------------------------------------------------------------------------

void StateEstimator::recordOdometry(const NavdataMeasurement& m, double time) {
  DeadReckoningInput in;
  in.stamp = time;
  in.roll = m.roll;
  in.pitch = m.pitch;
  in.yaw = m.yaw;
  in.vx = m.vx;
  in.vy = m.vy;
  in.vz = m.vz;
  in.altitude = m.altitude;
  const std::uint64_t rejected = dr_state_.rejected;
  const DeadReckoningOutput out = deadReckonNavdata(dr_state_, in, options_.dead_reckoning);
  if (dr_state_.rejected != rejected) return;  // older than the last sample (reordered navdata)
  OdometrySample sample;
  sample.time = time;
  sample.out = out;
  if (!have_odometry_) {
    sample.altitude_reading = true;
    // The odometry frame starts where the filter is, turned by the navdata yaw's offset.
    odom_alignment_yaw_ = wrapAngle(current_.x[kYaw] - m.yaw);
    odom_alignment_translation_ = Eigen::Vector3d(current_.x[kX], current_.x[kY], 0.0);
  } else if (!odometry_history_.empty()) {
    const OdometrySample& last = odometry_history_.back();
    sample.gap_before = time - last.time > options_.visual.pair_navdata_gap;
    sample.altitude_jump = std::fabs(out.z - last.out.z) > options_.visual.pair_altitude_jump;
    sample.altitude_reading = out.z != last.out.z;
  }
  odometry_history_.push_back(sample);
  while (!odometry_history_.empty() && odometry_history_.front().time < time - options_.dead_reckoning_history) {
    odometry_history_.pop_front();
  }
  odometry_ = out;
  odometry_time_ = time;
  have_odometry_ = true;
}

bool StateEstimator::odometryAt(double t, DeadReckoningOutput& out) const {
  if (odometry_history_.empty() || !(t >= odometry_history_.front().time) || !(t <= odometry_history_.back().time)) {
    return false;
  }
  auto hi = std::lower_bound(odometry_history_.begin(), odometry_history_.end(), t,
                             [](const OdometrySample& s, double v) { return s.time < v; });
  if (hi->time == t || hi == odometry_history_.begin()) {
    out = hi->out;
    return true;
  }
  const OdometrySample& b = *hi;
  const OdometrySample& a = *std::prev(hi);
  const double f = (t - a.time) / (b.time - a.time);
  out = b.out;
  out.x = interpolate(a.out.x, b.out.x, f);
  out.y = interpolate(a.out.y, b.out.y, f);
  out.z = interpolate(a.out.z, b.out.z, f);
  out.roll = interpolate(a.out.roll, b.out.roll, f);
  out.pitch = interpolate(a.out.pitch, b.out.pitch, f);
  out.yaw = wrapAngle(a.out.yaw + f * wrapAngle(b.out.yaw - a.out.yaw));
  out.vx = interpolate(a.out.vx, b.out.vx, f);
  out.vy = interpolate(a.out.vy, b.out.vy, f);
  out.vz = interpolate(a.out.vz, b.out.vz, f);
  out.vx_odom = interpolate(a.out.vx_odom, b.out.vx_odom, f);
  out.vy_odom = interpolate(a.out.vy_odom, b.out.vy_odom, f);
  return true;
}

// ----- outputs -------------------------------------------------------------------------------------------------

EstimateSnapshot StateEstimator::snapshot(const FilterCore& core) const {
  EstimateSnapshot s;
  s.valid = initialized_;
  s.time = core.time;
  s.x = core.x;
  s.P = core.P;
  s.vision_active = core.last_visual_position >= core.time - options_.visual.active_timeout;
  return s;
}

EstimateSnapshot StateEstimator::estimate() const { return snapshot(current_); }

EstimateSnapshot StateEstimator::predictTo(double time) const {
  if (!initialized_ || !std::isfinite(time)) return snapshot(current_);
  FilterCore core = current_;
  double target = std::max(time, core.time);
  if (target > core.time + options_.max_prediction) {
    target = core.time + options_.max_prediction;
    ++counters_.predictions_clamped;
  }
  predictTo(core, target);
  EstimateSnapshot s = snapshot(core);
  // Vision is active at the prediction's time as it was at the estimate's.
  s.vision_active = snapshot(current_).vision_active;
  return s;
}

EstimateSnapshot StateEstimator::predictAhead(double now) const { return predictTo(now + delays_.control); }

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
