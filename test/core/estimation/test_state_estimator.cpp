// The state estimator: delayed fusion through the buffer equals on-time fusion, the chi-square gate and the
// attitude check, the navdata baselines, the odometry-only path, and streams of random and adversarial input
// that must never make the state non-finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/estimation/state_estimator.h"
#include "synthetic_flight.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::estimation;
using namespace ardrone_nav::core::estimation::testing;

namespace {

EstimatorOptions testOptions() {
  EstimatorOptions o;
  o.delays.adapt_from_round_trip = false;
  o.delays.navdata = 0.0;
  o.delays.video = 0.0;
  o.delays.control = 0.0;  // the synthetic truth applies each command at its stamp
  o.noise.navdata_velocity = 0.05;
  o.noise.navdata_attitude = 0.5 * kDegToRad;
  o.noise.navdata_yaw = 0.2 * kDegToRad;
  o.noise.navdata_height = 0.02;
  o.noise.visual_xy = 0.02;
  o.noise.visual_z = 0.02;
  o.noise.visual_attitude = 0.5 * kDegToRad;
  o.noise.visual_yaw = 0.5 * kDegToRad;
  // The synthetic truth flies the filter's own model: little process noise is needed.
  o.noise.process.acceleration_xy = 0.05;
  o.noise.process.acceleration_z = 0.05;
  o.noise.process.attitude_rate = 0.002;
  o.noise.process.yaw_acceleration = 0.1;
  return o;
}

void expectSameEstimate(const StateEstimator& a, const StateEstimator& b, double tol) {
  const EstimateSnapshot ea = a.estimate(), eb = b.estimate();
  ASSERT_TRUE(ea.valid && eb.valid);
  EXPECT_DOUBLE_EQ(ea.time, eb.time);
  EXPECT_LT((ea.x - eb.x).cwiseAbs().maxCoeff(), tol) << (ea.x - eb.x).transpose();
  EXPECT_LT((ea.P - eb.P).cwiseAbs().maxCoeff(), tol);
  EXPECT_EQ(a.scale().valid, b.scale().valid);
  if (a.scale().valid) {
    EXPECT_NEAR(a.scale().scale, b.scale().scale, tol);
  }
}

bool finiteEstimate(const StateEstimator& est, double now) {
  const EstimateSnapshot e = est.estimate();
  const EstimateSnapshot p = est.predictAhead(now);
  return e.x.allFinite() && e.P.allFinite() && p.x.allFinite() && p.P.allFinite() && std::isfinite(e.time);
}

}  // namespace

// Each visual pose delivered 500 ms late (after the 100 navdata packets that follow it at 200 Hz) ends in the
// same estimate, covariance and scale as delivered on time: the buffer re-predicts over what came after.
TEST(StateEstimator, VisualPoseFusedLateEqualsFusedOnTime) {
  const EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator on_time(o), late(o);
  on_time.setTrackerStatus(TrackerStatus::Good, 0.0);
  late.setTrackerStatus(TrackerStatus::Good, 0.0);
  std::vector<const SyntheticInput*> pending;
  for (const SyntheticInput& in : stream) {
    feed(on_time, in);
    if (in.kind == SyntheticInput::Kind::Visual) {
      pending.push_back(&in);
    } else {
      feed(late, in);
    }
    while (!pending.empty() && in.stamp - pending.front()->stamp >= 0.5 - 1e-9) {
      feed(late, *pending.front());
      pending.erase(pending.begin());
    }
  }
  for (const SyntheticInput* in : pending) feed(late, *in);
  EXPECT_GT(on_time.counters().visual_fused, 100u);
  EXPECT_EQ(on_time.counters().visual_fused, late.counters().visual_fused);
  EXPECT_GT(late.counters().replays, 100u);
  EXPECT_TRUE(on_time.scale().valid);
  expectSameEstimate(on_time, late, 1e-9);
  // And the estimate is a good one: the scale and the position of the synthetic truth.
  EXPECT_NEAR(on_time.scale().scale, fo.slam_scale, 0.05 * fo.slam_scale);
  EXPECT_LT((on_time.estimate().x.head<3>() - stream.back().truth.head<3>()).norm(), 0.1);
}

// Navdata reordered by the link (each packet 30 ms late every tenth packet) and commands stamped late also end
// in the on-time estimate.
TEST(StateEstimator, LateNavdataAndCommandsEqualOnTime) {
  EstimatorOptions o = testOptions();
  o.delays.control = 0.0;  // commands act at their stamp, so a late one lands inside the predicted past
  SyntheticFlightOptions fo;
  fo.duration = 4.0;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator on_time(o), late(o);
  std::vector<const SyntheticInput*> held;
  int navdata = 0;
  for (const SyntheticInput& in : stream) {
    if (in.kind == SyntheticInput::Kind::Visual) continue;
    feed(on_time, in);
    const bool hold = (in.kind == SyntheticInput::Kind::Navdata && ++navdata % 10 == 5 && navdata > 20) ||
                      in.kind == SyntheticInput::Kind::Command;
    if (hold) {
      held.push_back(&in);
    } else {
      feed(late, in);
    }
    for (auto it = held.begin(); it != held.end();) {
      if (in.stamp - (*it)->stamp >= 0.03 - 1e-9) {
        feed(late, **it);
        it = held.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (const SyntheticInput* in : held) feed(late, *in);
  EXPECT_GT(late.counters().replays, 100u);
  expectSameEstimate(on_time, late, 1e-9);
}

TEST(StateEstimator, DataOlderThanTheBufferIsRejectedAndCounted) {
  EstimatorOptions o = testOptions();
  o.buffer_duration = 0.5;
  StateEstimator est(o);
  NavdataMeasurement m;
  m.altitude = 1.0;
  for (int i = 0; i <= 200; ++i) {
    m.stamp = 10.0 + i * 0.005;
    ASSERT_EQ(est.addNavdata(m), InputResult::Accepted);
  }
  EXPECT_LE(est.bufferedEvents(), 102u);
  m.stamp = 10.0 + 1.0 - 0.6;
  EXPECT_EQ(est.addNavdata(m), InputResult::TooOld);
  EXPECT_EQ(est.counters().navdata_too_old, 1u);
  VisualPose p;
  p.stamp = 10.2;
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  EXPECT_EQ(est.addVisualPose(p), InputResult::TooOld);
  EXPECT_EQ(est.counters().visual_too_old, 1u);
  p.stamp = 10.8;
  EXPECT_EQ(est.addVisualPose(p), InputResult::Accepted);
}

// The Mahalanobis gate: visual poses displaced by 0.5 m (10 sigma of the filter's position) are rejected, the
// consistent ones fused; a pose tilted 30 degrees fails the attitude check first.
// One garbage stamp far ahead is rejected; a clock that really jumped (20 packets agree) restarts the filter.
TEST(StateEstimator, ClockJumpsAreConfirmedBeforeTheFilterFollows) {
  StateEstimator est(testOptions());
  NavdataMeasurement m;
  m.altitude = 1.0;
  for (int i = 0; i < 100; ++i) {
    m.stamp = 10.0 + i * 0.005;
    est.addNavdata(m);
  }
  m.stamp = 1e9;
  EXPECT_EQ(est.addNavdata(m), InputResult::TimeJump);
  m.stamp = 10.5;
  EXPECT_EQ(est.addNavdata(m), InputResult::Accepted);
  EXPECT_EQ(est.counters().clock_resets, 0u);
  for (int i = 0; i < 20; ++i) {
    m.stamp = 500.0 + i * 0.005;
    est.addNavdata(m);
  }
  EXPECT_EQ(est.counters().clock_resets, 1u);
  EXPECT_NEAR(est.estimate().time, 500.0 + 19 * 0.005, 1e-9);
  EXPECT_EQ(est.counters().time_jumps, 20u);
}

TEST(StateEstimator, ChiSquareGateRejectsOutliersAndKeepsInliers) {
  EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  fo.duration = 12.0;
  // The scale known from the start and kept (no pairs): the gate is tested alone.
  o.visual.initial_scale = fo.slam_scale;
  o.visual.initial_scale_relative_sigma = 0.002;
  o.visual.pair_interval = 30.0;
  o.visual.pair_max_interval = 30.0;
  o.dead_reckoning_history = 31.0;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int outliers = 0, tilted = 0, inliers = 0, frames = 0;
  std::uint64_t fused_inliers = 0;
  for (const SyntheticInput& in : stream) {
    if (in.kind != SyntheticInput::Kind::Visual) {
      feed(est, in);
      continue;
    }
    ++frames;
    SyntheticInput v = in;
    const double r = uni(rng);
    if (frames > 30 && r < 0.1) {
      const double angle = 2.0 * kPiValue * uni(rng);
      v.visual.position += Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.3) * (0.5 / fo.slam_scale);
      const std::uint64_t fused = est.counters().visual_fused;
      const std::uint64_t gated = est.counters().visual_gated;
      const std::uint64_t warming = est.counters().visual_warming_up;
      feed(est, v);
      EXPECT_EQ(est.counters().visual_fused, fused) << "outlier fused at t = " << in.stamp;
      // Gated, unless it is one of the frames that warm up after an attitude rejection.
      EXPECT_EQ(est.counters().visual_gated + est.counters().visual_warming_up, gated + warming + 1);
      ++outliers;
    } else if (frames > 30 && r < 0.12) {
      v.visual.orientation = v.visual.orientation * Eigen::AngleAxisd(30.0 * kDegToRad, Eigen::Vector3d::UnitZ());
      const std::uint64_t rejected = est.counters().visual_attitude_rejected;
      feed(est, v);
      EXPECT_EQ(est.counters().visual_attitude_rejected, rejected + 1);
      ++tilted;
    } else {
      const std::uint64_t fused = est.counters().visual_fused;
      feed(est, v);
      if (frames > 30) {
        ++inliers;
        fused_inliers += est.counters().visual_fused - fused;
      }
    }
  }
  EXPECT_GT(outliers, 20);
  EXPECT_GT(tilted, 3);
  // After an attitude rejection the next 2 frames warm up again ([tum]'s 3 good frames): not gate rejections.
  const double kept = static_cast<double>(fused_inliers) / (inliers - 2 * tilted);
  EXPECT_GT(kept, 0.99) << fused_inliers << " of " << inliers;
  EXPECT_EQ(est.counters().visual_resyncs, 0u);
}

// A map that jumps (the tracker relocalised into a shifted frame) is first gated, then re-aligned.
TEST(StateEstimator, PersistentlyGatedMapIsResynchronised) {
  EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  fo.duration = 10.0;
  o.visual.initial_scale = fo.slam_scale;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  for (const SyntheticInput& in : stream) {
    SyntheticInput v = in;
    if (in.kind == SyntheticInput::Kind::Visual && in.stamp > 5.0) v.visual.position += Eigen::Vector3d(1.0, 0, 0);
    feed(est, v);
  }
  EXPECT_EQ(est.counters().visual_resyncs, 1u);
  EXPECT_GE(est.counters().visual_gated, 30u);
  EXPECT_LT((est.estimate().x.head<3>() - stream.back().truth.head<3>()).norm(), 0.15);
}

// Tracker LOST: poses are refused, the filter runs on navdata alone and says so (vision_active false).
TEST(StateEstimator, TrackerLostMeansNavdataOnly) {
  EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  o.visual.initial_scale = fo.slam_scale;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  bool lost = false;
  for (const SyntheticInput& in : stream) {
    if (!lost && in.stamp >= 4.0) {
      EXPECT_TRUE(est.estimate().vision_active);
      est.setTrackerStatus(TrackerStatus::Lost, in.stamp + 10.0);
      lost = true;
    }
    feed(est, in);
  }
  EXPECT_GT(est.counters().visual_not_tracking, 100u);
  EXPECT_FALSE(est.estimate().vision_active);
  EXPECT_EQ(est.trackerStatus(), TrackerStatus::Lost);
  // A new map (INITIALIZING after tracking) clears the transform and the scale.
  est.setTrackerStatus(TrackerStatus::Initializing, 100.0);
  EXPECT_EQ(est.counters().map_resets, 1u);
  EXPECT_FALSE(est.slamToWorld().oriented());
  EXPECT_FALSE(est.scale().valid);
}

// A tracking loss with drift: while the tracker is LOST the navdata velocity is biased (0.15 m/s), the filter
// drifts ~0.4 m, and its covariance says far less (it trusts the velocity). When the tracker is back, the first pose
// re-acquires (the gap's drift enters the covariance): the estimate is back on the truth within a second, and the
// map is not resynchronised onto the drifted filter. Without re-acquisition (reacquire_gap beyond the flight) the
// same poses are gated until the resync moves the map instead: what it buys.
TEST(StateEstimator, AfterTrackingLossTheFirstPosesReacquireInsteadOfResyncing) {
  const auto fly = [](double reacquire_gap, double* error_after, double* drift) {
    EstimatorOptions o = testOptions();
    o.visual.reacquire_gap = reacquire_gap;
    SyntheticFlightOptions fo;
    fo.duration = 12.0;
    o.visual.initial_scale = fo.slam_scale;
    const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
    StateEstimator est(o);
    est.setTrackerStatus(TrackerStatus::Good, 0.0);
    constexpr double kLost = 5.0, kBack = 8.0;
    bool lost = false, back = false;
    *error_after = NAN;
    for (const SyntheticInput& in : stream) {
      if (!lost && in.stamp >= kLost) {
        est.setTrackerStatus(TrackerStatus::Lost, in.stamp);
        lost = true;
      }
      if (!back && in.stamp >= kBack) {
        *drift = (est.estimate().x.head<3>() - in.truth.head<3>()).norm();
        est.setTrackerStatus(TrackerStatus::Good, in.stamp);
        back = true;
      }
      SyntheticInput v = in;
      if (in.kind == SyntheticInput::Kind::Visual && lost && !back) continue;  // nothing seen while lost
      if (in.kind == SyntheticInput::Kind::Navdata && lost && !back) v.navdata.vx += 0.15;
      feed(est, v);
      if (back && std::isnan(*error_after) && in.stamp >= kBack + 1.0) {
        *error_after = (est.estimate().x.head<3>() - in.truth.head<3>()).norm();
      }
    }
    return est.counters();
  };
  double error_after = 0.0, drift = 0.0;
  const EstimatorCounters with = fly(1.0, &error_after, &drift);
  EXPECT_GT(drift, 0.3) << "the loss must drift for the test to mean anything";
  EXPECT_EQ(with.visual_reacquisitions, 1u);
  EXPECT_EQ(with.visual_resyncs, 0u);
  EXPECT_LT(error_after, 0.05) << "1 s after the tracker is back (drift " << drift << " m)";

  double error_without = 0.0, drift_without = 0.0;
  const EstimatorCounters without = fly(1e6, &error_without, &drift_without);
  EXPECT_EQ(without.visual_reacquisitions, 0u);
  EXPECT_GE(without.visual_gated, 20u) << "the drifted filter gates the tracker's true poses";
  EXPECT_GT(error_without, 2.0 * error_after);
  std::printf("drift while lost %.3f m; 1 s after: %.3f m re-acquired, %.3f m without (%lu gated, %lu resyncs)\n",
              drift, error_after, error_without, static_cast<unsigned long>(without.visual_gated),
              static_cast<unsigned long>(without.visual_resyncs));
}

// Navdata alone: the yaw offset is removed by the baseline, the altitude follows the sonar and survives a
// floor edge, velocities and attitude track the truth.
TEST(StateEstimator, NavdataOnlyTracksTruthThroughYawOffsetAndFloorEdges) {
  EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  fo.yaw_offset = 3.0;  // the navdata yaw wraps through +-pi during the flight
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  double max_velocity_error = 0.0, max_attitude_error = 0.0, max_z_error = 0.0;
  double velocity_at = 0.0, attitude_at = 0.0;
  for (const SyntheticInput& in : stream) {
    if (in.kind == SyntheticInput::Kind::Visual) continue;
    SyntheticInput v = in;
    // A 0.7 m table under the drone between 3 and 5 s: the sonar reads 0.7 m less.
    if (in.kind == SyntheticInput::Kind::Navdata && in.stamp > 3.0 && in.stamp < 5.0) v.navdata.altitude -= 0.7;
    feed(est, v);
    if (in.kind != SyntheticInput::Kind::Navdata || in.stamp < 1.0) continue;
    const EstimateSnapshot e = est.estimate();
    const double ve = (e.x.segment<2>(kVx) - in.truth.segment<2>(kVx)).norm();
    const double ae = std::max(std::fabs(e.x[kRoll] - in.truth[kRoll]), std::fabs(e.x[kPitch] - in.truth[kPitch]));
    const double ye = std::fabs(wrapAngle(e.x[kYaw] - in.truth[kYaw]));
    if (ve > max_velocity_error) velocity_at = in.stamp;
    if (std::max(ae, ye) > max_attitude_error) attitude_at = in.stamp;
    max_velocity_error = std::max(max_velocity_error, ve);
    max_attitude_error = std::max({max_attitude_error, ae, ye});
    max_z_error = std::max(max_z_error, std::fabs(e.x[kZ] - in.truth[kZ]));
  }
  EXPECT_LT(max_velocity_error, 0.1) << "at " << velocity_at;
  EXPECT_LT(max_attitude_error, 1.0 * kDegToRad) << "at " << attitude_at;
  EXPECT_LT(max_z_error, 0.1);
  EXPECT_EQ(est.counters().altitude_jumps, 2u);  // onto the table and off it
  EXPECT_EQ(est.counters().yaw_jumps, 0u);       // the wrap of navdata yaw is not a jump
  EXPECT_FALSE(est.estimate().vision_active);
}

// The odometry-only path is the driver's dead reckoning of the same samples.
TEST(StateEstimator, OdometryOnlyPathIsTheDriversDeadReckoning) {
  EstimatorOptions o = testOptions();
  o.delays.navdata = 0.015;
  SyntheticFlightOptions fo;
  fo.duration = 3.0;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  DeadReckoningState state;
  DeadReckoningOutput expected;
  for (const SyntheticInput& in : stream) {
    if (in.kind != SyntheticInput::Kind::Navdata) continue;
    est.addNavdata(in.navdata);
    DeadReckoningInput d;
    d.stamp = in.navdata.stamp - 0.015;
    d.roll = in.navdata.roll;
    d.pitch = in.navdata.pitch;
    d.yaw = in.navdata.yaw;
    d.vx = in.navdata.vx;
    d.vy = in.navdata.vy;
    d.vz = in.navdata.vz;
    d.altitude = in.navdata.altitude;
    expected = deadReckonNavdata(state, d);
  }
  ASSERT_TRUE(est.haveOdometry());
  EXPECT_DOUBLE_EQ(est.odometry().x, expected.x);
  EXPECT_DOUBLE_EQ(est.odometry().y, expected.y);
  EXPECT_DOUBLE_EQ(est.odometry().z, expected.z);
  EXPECT_NEAR(est.odometryAlignmentYaw(), -fo.yaw_offset, 0.01);
  DeadReckoningOutput mid;
  EXPECT_TRUE(est.odometryAt(est.odometryTime() - 0.0025, mid));
  EXPECT_FALSE(est.odometryAt(est.odometryTime() + 1.0, mid));
}

TEST(StateEstimator, DelaysAreStampCorrectionsAdaptedFromTheRoundTrip) {
  EstimatorOptions o;
  o.delays.navdata = 0.01;
  o.delays.video = 0.02;
  o.delays.control = 0.03;
  o.delays.adapt_from_round_trip = true;
  o.delays.round_trip_navdata_share = 0.5;
  StateEstimator est(o);
  EXPECT_DOUBLE_EQ(est.delays().navdata, 0.01);
  EXPECT_DOUBLE_EQ(est.delays().round_trip, -1.0);
  est.setRoundTrip(0.06);
  EXPECT_NEAR(est.delays().navdata, 0.04, 1e-12);
  EXPECT_NEAR(est.delays().video, 0.05, 1e-12);
  EXPECT_NEAR(est.delays().control, 0.06, 1e-12);
  est.setRoundTrip(5.0);  // beyond reason: clamped, each delay stays within 1 s
  EXPECT_LE(est.delays().control, 1.0);
  NavdataMeasurement m;
  m.stamp = 3.0;
  est.setRoundTrip(0.06);
  est.addNavdata(m);
  EXPECT_NEAR(est.estimate().time, 3.0 - 0.04, 1e-12);
  // predictAhead: to now + control delay.
  EXPECT_NEAR(est.predictAhead(3.0).time, 3.06, 1e-12);
  EstimatorOptions bad = o;
  bad.delays.video = 1.5;
  EXPECT_FALSE(est.setOptions(bad));
  EXPECT_NE(bad.validate().find("delays.video"), std::string::npos);
}

// The prediction to now + control delay flies the buffered commands through the model.
TEST(StateEstimator, PredictionAheadUsesTheBufferedCommands) {
  EstimatorOptions o = testOptions();
  o.delays.control = 0.1;
  StateEstimator est(o);
  NavdataMeasurement m;
  m.altitude = 1.0;
  for (int i = 0; i <= 100; ++i) {
    m.stamp = i * 0.005;
    est.addNavdata(m);
  }
  CommandSample c;
  c.stamp = 0.45;
  c.u.linear_x = 1.0;
  c.u.linear_z = 1.0;
  est.addCommand(c);
  const EstimateSnapshot now = est.estimate();
  const EstimateSnapshot ahead = est.predictAhead(0.6);  // the command acts from 0.55 s, predicted to 0.7 s
  EXPECT_NEAR(ahead.time, 0.7, 1e-12);
  // 0.15 s of a full forward command: 12 (1 - exp(-7 * 0.15)) = 7.8 deg of pitch; climb 0.7 (1 - exp(-0.12)).
  EXPECT_NEAR(ahead.x[kPitch], 12.0 * kDegToRad * (1.0 - std::exp(-7.0 * 0.15)), 0.2 * kDegToRad);
  EXPECT_NEAR(ahead.x[kVz], 0.7 * (1.0 - std::exp(-0.8 * 0.15)), 0.005);
  EXPECT_GT(ahead.P(kX, kX), now.P(kX, kX));
  // Commands older than command_timeout (0.2 s) no longer act: the tilt decays again.
  const EstimateSnapshot far = est.predictTo(1.5);
  EXPECT_LT(far.x[kPitch], ahead.x[kPitch]);
  // An invalid command is refused.
  c.u.linear_x = 1.5;
  EXPECT_EQ(est.addCommand(c), InputResult::Invalid);
  c.u.linear_x = std::nan("");
  EXPECT_EQ(est.addCommand(c), InputResult::Invalid);
  EXPECT_EQ(est.counters().commands_invalid, 2u);
  EXPECT_EQ(est.predictTo(1e9).time, est.estimate().time + o.max_prediction);
  EXPECT_GE(est.counters().predictions_clamped, 1u);
}

TEST(StateEstimator, ScaleFixpointLocksTheChosenPoint) {
  EstimatorOptions o = testOptions();
  SyntheticFlightOptions fo;
  fo.duration = 10.0;
  const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  EXPECT_FALSE(est.lockScaleFixpoint());
  Eigen::Vector3d fixpoint_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_accepted = Eigen::Vector3d::Zero();
  bool locked = false;
  double scale_at_lock = 0.0;
  int scale_changes = 0;
  for (const SyntheticInput& in : stream) {
    const std::uint64_t fused = est.counters().visual_fused;
    feed(est, in);
    if (in.kind == SyntheticInput::Kind::Visual && est.counters().visual_fused > fused) {
      last_accepted = in.visual.position;
    }
    if (!locked && est.slamToWorld().placed()) {
      ASSERT_TRUE(est.lockScaleFixpoint());
      locked = true;
      // The locked point is where the latest accepted pose's camera was, a point of the map.
      EXPECT_LT((est.scaleFixpoint() - last_accepted).norm(), 1e-9);
      fixpoint_world = est.slamToWorld().pointToWorld(est.scaleFixpoint());
      scale_at_lock = est.slamToWorld().scale();
    } else if (locked && est.slamToWorld().scale() != scale_at_lock) {
      ++scale_changes;
      scale_at_lock = est.slamToWorld().scale();
      EXPECT_LT((est.slamToWorld().pointToWorld(est.scaleFixpoint()) - fixpoint_world).norm(), 1e-9);
    }
  }
  EXPECT_TRUE(est.scaleFixpointLocked());
  EXPECT_GE(scale_changes, 1);
  EXPECT_EQ(est.counters().visual_resyncs, 0u);
}

// Random values, garbage, out-of-order and repeated stamps, time jumps: every input is either used or counted,
// and neither the estimate nor the prediction ever becomes non-finite.
TEST(StateEstimator, RandomAndAdversarialStreamsNeverMakeTheStateNonFinite) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double specials[] = {nan, inf, -inf, 1e308, -1e308, 1e-308, 0.0, -0.0, 1e6, -1e6, 4.0, -4.0};
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    auto value = [&](double lo, double hi) {
      if (uni(rng) < 0.03) return specials[static_cast<std::size_t>(uni(rng) * 12) % 12];
      return lo + (hi - lo) * uni(rng);
    };
    EstimatorOptions o;
    o.visual.initial_scale = seed % 2 ? 1.5 : 0.0;
    StateEstimator est(o);
    double t = 100.0;
    std::uint64_t inputs = 0;
    for (int i = 0; i < 20000; ++i) {
      const double r = uni(rng);
      // Time mostly moves forward in 5 ms steps, sometimes backwards, sometimes jumps far.
      const double dt = r < 0.9 ? 0.005 : (r < 0.95 ? -value(0.0, 2.0) : (r < 0.97 ? value(0.0, 1e4) : 0.0));
      if (std::isfinite(dt) && std::fabs(dt) < 1e7) t += dt;
      const double kind = uni(rng);
      if (kind < 0.6) {
        NavdataMeasurement m;
        m.stamp = uni(rng) < 0.01 ? value(-1e9, 1e9) : t;
        m.roll = value(-1.2, 1.2);
        m.pitch = value(-1.2, 1.2);
        m.yaw = value(-7.0, 7.0);
        m.vx = value(-12.0, 12.0);
        m.vy = value(-12.0, 12.0);
        m.vz = value(-3.0, 3.0);
        m.altitude = uni(rng) < 0.1 ? 0.0 : value(-1.0, 11.0);
        m.velocity_from_vision = uni(rng) < 0.8;
        est.addNavdata(m);
      } else if (kind < 0.8) {
        CommandSample c;
        c.stamp = t + value(-0.5, 0.5);
        c.u.linear_x = value(-1.1, 1.1);
        c.u.linear_y = value(-1.1, 1.1);
        c.u.linear_z = value(-1.1, 1.1);
        c.u.angular_z = value(-1.1, 1.1);
        est.addCommand(c);
      } else if (kind < 0.97) {
        VisualPose p;
        p.stamp = t - value(0.0, 1.2);
        p.position = Eigen::Vector3d(value(-3, 3), value(-3, 3), value(-3, 3));
        p.orientation = Eigen::Quaterniond(value(-1, 1), value(-1, 1), value(-1, 1), value(-1, 1));
        est.addVisualPose(p);
      } else if (kind < 0.99) {
        est.setTrackerStatus(static_cast<TrackerStatus>(static_cast<int>(uni(rng) * 4) % 4), t + value(-1, 1));
      } else if (kind < 0.995) {
        est.setRoundTrip(value(-0.1, 3.0));
      } else if (kind < 0.997) {
        est.lockScaleFixpoint();
      } else {
        est.reset();
      }
      ++inputs;
      ASSERT_TRUE(finiteEstimate(est, t)) << "seed " << seed << " input " << i;
    }
    const EstimatorCounters& c = est.counters();
    EXPECT_GT(c.navdata_invalid, 0u);
    EXPECT_GT(c.navdata_fused, 100u);
    EXPECT_GT(c.time_jumps, 0u);
    EXPECT_GT(c.clock_resets, 0u);  // the far jumps of t were confirmed by what followed them
    EXPECT_GT(c.visual_invalid + c.visual_attitude_rejected + c.visual_gated, 0u);
    EXPECT_LE(est.bufferedEvents(), 2000u);
  }
}

// Extreme but valid input: the largest tilts, speeds and altitudes, flipping every packet; yaw flipping by pi.
TEST(StateEstimator, ExtremeValidInputStaysFinite) {
  EstimatorOptions o;
  StateEstimator est(o);
  est.setTrackerStatus(TrackerStatus::Good, 0.0);
  for (int i = 0; i < 20000; ++i) {
    const double sign = i % 2 ? 1.0 : -1.0;
    NavdataMeasurement m;
    m.stamp = i * 0.005;
    m.roll = sign * o.navdata.max_tilt;
    m.pitch = -sign * o.navdata.max_tilt;
    m.yaw = sign * kPiValue;
    m.vx = sign * o.navdata.max_velocity;
    m.vy = -sign * o.navdata.max_velocity;
    m.altitude = i % 3 ? o.navdata.max_altitude : 0.0;
    est.addNavdata(m);
    CommandSample c;
    c.stamp = m.stamp;
    c.u.linear_x = sign;
    c.u.angular_z = -sign;
    c.u.linear_z = sign;
    est.addCommand(c);
    if (i % 7 == 0) {
      VisualPose p;
      p.stamp = m.stamp - 0.1;
      p.position = Eigen::Vector3d(sign * 1e5, 0, 0);
      est.addVisualPose(p);
    }
    ASSERT_TRUE(finiteEstimate(est, m.stamp)) << i;
  }
  // After 100 s without consistent input, variances hit their caps instead of overflowing.
  const EstimateSnapshot far = est.predictTo(est.estimate().time + 2.0);
  EXPECT_TRUE(far.P.allFinite());
  EXPECT_LE(far.P(kX, kX), o.max_position_variance * (1 + 1e-9));
}

// Options under which no scale pair completes within a synthetic flight of `duration` s: the climb alone scales
// the map.
EstimatorOptions climbAloneOptions(double duration) {
  EstimatorOptions o = testOptions();
  o.visual.pair_interval = duration + 8.0;
  o.visual.pair_max_interval = duration + 18.0;
  o.dead_reckoning_history = duration + 19.0;
  return o;
}

// Feeds the flight with its map made at map_time, the map's first keyframe (its origin) the visual pose at
// origin_time. edit(input, origin) may change each input before it is fed (the sonar, a map that moves).
template <typename Edit>
void feedWithTheMapMadeAt(StateEstimator& est, const std::vector<SyntheticInput>& stream, double origin_time,
                          double map_time, Edit edit) {
  est.setTrackerStatus(TrackerStatus::Initializing, 0.0);
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
  bool have_origin = false;
  for (const SyntheticInput& in : stream) {
    if (in.kind == SyntheticInput::Kind::Visual) {
      if (!have_origin && in.stamp >= origin_time) {
        origin.linear() = in.visual.orientation.toRotationMatrix();
        origin.translation() = in.visual.position;
        have_origin = true;
      }
      if (in.stamp < map_time) continue;
      est.setTrackerStatus(TrackerStatus::Good, in.stamp);
      est.setMapOrigin(origin_time, origin);
    }
    SyntheticInput v = in;
    edit(v, origin);
    feed(est, v);
  }
}

// The map's origin (its first keyframe) anchors the SLAM frame where the filter was then: the navdata drift of the
// seconds before the map is made does not enter the placement, and the first scale comes from the climb since it.
// The climb's refinement: with no scale pair in the flight (pairs need 20 s here), the placement's scale (15 poses
// 0.3 m up) is refined by every later pose, the sonar's height change against the map's; with the refinement off it
// stays what those first poses made it.
TEST(StateEstimator, TheClimbsScaleIsRefinedByEveryLaterPose) {
  SyntheticFlightOptions fo;
  fo.duration = 12.0;
  const double origin_time = 0.3, map_time = 2.0;
  const auto run = [&](bool refine, double* at_placement, std::uint64_t* refinements) {
    EstimatorOptions o = climbAloneOptions(fo.duration);
    o.visual.climb_scale_refine = refine;
    EXPECT_EQ(o.validate(), "");  // an invalid set would fall back to the defaults
    StateEstimator est(o);
    feedWithTheMapMadeAt(est, syntheticFlight(fo, o.model), origin_time, map_time,
                         [&](SyntheticInput& v, const Eigen::Isometry3d&) {
                           if (v.kind == SyntheticInput::Kind::Navdata) {
                             v.navdata.altitude += 0.01 * std::sin(7.0 * v.stamp);  // sonar
                           }
                           // The scale as placed: the estimator before this input is fed.
                           if (*at_placement == 0.0 && est.slamToWorld().placed()) {
                             *at_placement = est.slamToWorld().scale();
                           }
                         });
    EXPECT_FALSE(est.scale().valid) << "a pair completed: the test means the climb alone";
    *refinements = est.counters().climb_scale_refinements;
    return est.slamToWorld().scale();
  };
  double placed_on = 0.0, placed_off = 0.0;
  std::uint64_t refinements_on = 0, refinements_off = 0;
  const double refined = run(true, &placed_on, &refinements_on);
  const double unrefined = run(false, &placed_off, &refinements_off);
  const double truth = fo.slam_scale;
  std::printf("the climb's scale: placed %.4f, refined %.4f (%lu rescales), unrefined %.4f; true %.4f\n", placed_on,
              refined, static_cast<unsigned long>(refinements_on), unrefined, truth);
  EXPECT_GT(refinements_on, 10u);
  EXPECT_EQ(refinements_off, 0u);
  EXPECT_DOUBLE_EQ(unrefined, placed_off);
  // This synthetic flight's climb ratio is itself 2.3 % low (placed and refined alike: its vertical motion is a
  // few steps of 0.3-0.6 m with the attitude changing under the camera's lever), so the refinement is checked for
  // running and staying on it, not for beating it; in the simulator it took the hover's scale from -2.2 %..-2.8 %
  // to -0.8 %..-1.5 % (docs/estimator.md, "Anchoring").
  EXPECT_LT(std::fabs(refined / truth - 1.0), 0.03);
  EXPECT_LT(std::fabs(refined / placed_on - 1.0), 0.01);
}

// The young map moves: the mapper refines its first seconds' structure by several % (docs/autopilot.md, "The
// visual closed loop"). Here the map grows by 15 % between 9 and 10 s (its positions about the origin shrink in SLAM
// units, so the metric scale per unit rises), long after the climb placed it: with the refinement's memory (60
// poses, 2 s of images) the scale follows the map as it now is; remembering every pose, it stays between the two.
TEST(StateEstimator, TheClimbsRefinementFollowsAMapThatMoves) {
  SyntheticFlightOptions fo;
  fo.duration = 16.0;
  const double origin_time = 0.3, map_time = 2.0;
  const auto run = [&](int memory, double grow) {
    EstimatorOptions o = climbAloneOptions(fo.duration);
    o.visual.climb_scale_memory = memory;
    EXPECT_EQ(o.validate(), "");
    StateEstimator est(o);
    feedWithTheMapMadeAt(est, syntheticFlight(fo, o.model), origin_time, map_time,
                         [&](SyntheticInput& v, const Eigen::Isometry3d& origin) {
                           if (v.kind != SyntheticInput::Kind::Visual) return;
                           const double f = 1.0 + (grow - 1.0) * std::clamp(v.stamp - 9.0, 0.0, 1.0);
                           v.visual.position = origin.translation() + (v.visual.position - origin.translation()) / f;
                         });
    EXPECT_FALSE(est.scale().valid) << "a pair completed: the test means the climb alone";
    EXPECT_EQ(est.counters().visual_resyncs, 0u);
    return est.slamToWorld().scale();
  };
  // Each against the same flight with a map that holds still, since this synthetic climb's ratio is itself ~2 %
  // low (TheClimbsScaleIsRefinedByEveryLaterPose): what is compared is how much of the 15 % each followed.
  const double forgetting = run(60, 1.15) / run(60, 1.0), remembering = run(0, 1.15) / run(0, 1.0);
  std::printf("a map grown by 15 %%: the climb's scale followed it by %+.1f %% with a memory of 60 poses, %+.1f %% "
              "remembering all\n", 100.0 * (forgetting - 1.0), 100.0 * (remembering - 1.0));
  // Measured: +12.1 % and +10.2 % (the poses' own ratios scatter by ±3 % here as the attitude turns the lever).
  EXPECT_GT(forgetting, 1.11);
  EXPECT_GT(forgetting - remembering, 0.015);
}

TEST(StateEstimator, TheMapIsAnchoredAtItsFirstKeyframeAndScaledByTheClimb) {
  SyntheticFlightOptions fo;
  fo.duration = 9.0;
  const double origin_time = 0.3, map_time = 6.0;
  const auto run = [&](bool anchor, double* placed_scale) {
    EstimatorOptions o = testOptions();
    o.visual.anchor_at_map_origin = anchor;
    o.dead_reckoning_history = 10.0;
    const std::vector<SyntheticInput> stream = syntheticFlight(fo, o.model);
    StateEstimator est(o);
    est.setTrackerStatus(TrackerStatus::Initializing, 0.0);
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    bool have_origin = false;
    double climb = 0.0, z0 = 0.0;
    for (const SyntheticInput& in : stream) {
      SyntheticInput v = in;
      if (in.kind == SyntheticInput::Kind::Navdata) v.navdata.vx += 0.06;  // a bottom-camera bias: ~0.35 m by 6 s
      if (in.kind == SyntheticInput::Kind::Visual) {
        if (!have_origin && in.stamp >= origin_time) {
          origin.linear() = in.visual.orientation.toRotationMatrix();
          origin.translation() = in.visual.position;
          have_origin = true;
          z0 = in.truth[kZ];
        }
        if (in.stamp < map_time) continue;  // the map is being made: no poses yet
        if (!est.slamToWorld().placed()) climb = in.truth[kZ] - z0;
        est.setTrackerStatus(TrackerStatus::Good, in.stamp);
        est.setMapOrigin(origin_time, origin);
      }
      feed(est, v);
      if (placed_scale && *placed_scale == 0.0 && est.slamToWorld().placed()) *placed_scale = est.slamToWorld().scale();
    }
    EXPECT_TRUE(est.slamToWorld().placed());
    EXPECT_EQ(est.anchoredAtMapOrigin(), anchor);
    if (anchor) {
      EXPECT_GT(std::fabs(climb), 0.3) << "the flight must climb for the climb's scale";
    }
    return (est.estimate().x.head<3>() - stream.back().truth.head<3>()).norm();
  };
  double scale_at_placement = 0.0;
  const double anchored = run(true, &scale_at_placement);
  const double unanchored = run(false, nullptr);
  std::printf("anchored at the map's origin: final error %.3f m (placed when the first pair came: %.3f m); the "
              "first scale, from the climb, %.3f (true %.3f)\n",
              anchored, unanchored, scale_at_placement, fo.slam_scale);
  EXPECT_LT(anchored, 0.12);  // measured 0.088 m: the scale from the climb is 1.6 % off, pairs carry the bias
  EXPECT_LT(anchored, 0.3 * unanchored);
  EXPECT_NEAR(scale_at_placement, fo.slam_scale, 0.05 * fo.slam_scale);
}
