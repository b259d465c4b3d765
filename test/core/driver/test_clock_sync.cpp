// The drone-clock -> stamp-clock mapping on a synthetic drone clock with offset, drift and arrival jitter: the
// mapped stamps' error is much smaller than the jitter; clock jumps and reboots reset the filter; the 11-bit
// navdata clock unwraps; PaVE-style times unwrap near the navdata clock.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "ardrone_nav/core/driver/clock_sync.h"
#include "ardrone_nav/core/protocol/units.h"

using namespace ardrone_nav::core;

namespace {

struct Stats {
  double rms = 0.0;
  double max_abs = 0.0;
  double jitter_std = 0.0;
};

// A drone clock t_d = t_true * (1 + drift) + offset_d; the packet built at t_true arrives at
// t_true + base_delay + jitter (stamp clock = true time). The ideal stamp is t_true + base_delay: what one-way
// traffic can know (method.md §6). Errors are measured after `warmup` seconds.
Stats simulate(double drift, double base_delay, double jitter_mean, double spike_probability, double duration,
               double warmup, std::uint64_t seed, ClockSync& sync) {
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> jitter(1.0 / jitter_mean);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double offset_d = 734.25, t0 = 10000.0;
  Stats s;
  double sum_sq = 0.0, sum_j = 0.0, sum_j2 = 0.0;
  std::size_t n = 0, nj = 0;
  for (double t = 0.0; t < duration; t += 0.005) {
    const double t_true = t0 + t;
    const double drone = (t_true - t0) * (1.0 + drift) + offset_d;
    double j = jitter(rng);
    if (u(rng) < spike_probability) j += 0.1 + 0.2 * u(rng);  // a Wi-Fi retry burst
    const double arrival = t_true + base_delay + j;
    const double stamp = sync.update(drone, arrival);
    EXPECT_LE(stamp, arrival);
    sum_j += j;
    sum_j2 += j * j;
    ++nj;
    if (t < warmup) continue;
    const double err = stamp - (t_true + base_delay);
    sum_sq += err * err;
    s.max_abs = std::max(s.max_abs, std::fabs(err));
    ++n;
  }
  s.rms = std::sqrt(sum_sq / static_cast<double>(n));
  const double mean = sum_j / static_cast<double>(nj);
  s.jitter_std = std::sqrt(sum_j2 / static_cast<double>(nj) - mean * mean);
  return s;
}

}  // namespace

TEST(ClockSync, StampsCarryMuchLessThanTheArrivalJitter) {
  ClockSync sync;
  // 100 ppm drift (a poor crystal), 15 ms link delay, exponential jitter of mean 5 ms, 1 % retry spikes.
  const Stats s = simulate(100e-6, 0.015, 0.005, 0.01, 60.0, 3.0, 1, sync);
  EXPECT_GT(s.jitter_std, 0.005);
  std::printf("clock sync: arrival jitter std %.2f ms, stamp error rms %.3f ms, max %.3f ms, drift %.1f ppm\n",
              s.jitter_std * 1e3, s.rms * 1e3, s.max_abs * 1e3, sync.mapping().drift * 1e6);
  EXPECT_LT(s.rms, s.jitter_std / 10.0) << "rms " << s.rms << " jitter " << s.jitter_std;
  EXPECT_LT(s.max_abs, 0.002);
  EXPECT_NEAR(sync.mapping().drift, 100e-6 / (1.0 + 100e-6) * -1.0, 20e-6);  // offset falls as the drone runs fast
  EXPECT_EQ(sync.resets(), 0u);
}

TEST(ClockSync, WorksWithoutDriftAndWithNegativeDrift) {
  for (double drift : {0.0, -50e-6}) {
    ClockSync sync;
    const Stats s = simulate(drift, 0.030, 0.010, 0.0, 40.0, 3.0, 7, sync);
    EXPECT_LT(s.rms, s.jitter_std / 10.0) << "drift " << drift;
  }
}

TEST(ClockSync, FirstSampleMapsToItsArrival) {
  ClockSync sync;
  EXPECT_DOUBLE_EQ(sync.update(100.0, 5000.0), 5000.0);
  EXPECT_TRUE(sync.mapping().valid);
  // A later packet that was faster lowers the envelope: the mapping follows the smaller delay.
  sync.update(100.005, 5000.002);
  EXPECT_NEAR(sync.mapping().map(100.005), 5000.002, 1e-9);
}

TEST(ClockSync, ClockJumpResetsTheMapping) {
  ClockSync sync;
  for (int i = 0; i < 400; ++i) sync.update(100.0 + i * 0.005, 5000.0 + i * 0.005 + 0.01);
  EXPECT_EQ(sync.resets(), 0u);
  // The drone rebooted: its clock restarted near zero, so arrival - drone jumped by ~100 s.
  const double stamp = sync.update(3.0, 5002.01);
  EXPECT_EQ(sync.resets(), 1u);
  EXPECT_DOUBLE_EQ(stamp, 5002.01);
  // A clock jumping forward (impossible as a delay) resets too.
  for (int i = 1; i < 100; ++i) sync.update(3.0 + i * 0.005, 5002.01 + i * 0.005);
  sync.update(10.0, 5002.6);
  EXPECT_EQ(sync.resets(), 2u);
}

TEST(ClockSync, LongStallDoesNotReset) {
  ClockSync sync;
  double t = 0.0;
  for (; t < 20.0; t += 0.005) sync.update(200.0 + t, 1000.0 + t + 0.01);
  const double offset_before = sync.mapping().map(215.0) - 215.0;
  // 1.5 s of packets held by the link and delivered late: delays, not a new clock, and no drift either.
  for (; t < 21.5; t += 0.005) {
    const double stamp = sync.update(200.0 + t, 1000.0 + t + 0.01 + 1.5);
    EXPECT_NEAR(stamp, 1000.0 + t + 0.01, 1e-6);  // stamped at capture + the usual delay, not at arrival
  }
  EXPECT_EQ(sync.resets(), 0u);
  EXPECT_NEAR(sync.mapping().map(215.0) - 215.0, offset_before, 1e-6);
  EXPECT_NEAR(sync.mapping().drift, 0.0, 1e-9);
}

TEST(DroneClockUnwrapper, UnwrapsTheElevenBitSeconds) {
  DroneClockUnwrapper u;
  EXPECT_NEAR(u.unwrap(makeNavdataTime(2047, 990000)), 2047.99, 1e-9);
  EXPECT_NEAR(u.unwrap(makeNavdataTime(0, 5000)), 2048.005, 1e-9);
  EXPECT_NEAR(u.unwrap(makeNavdataTime(1, 0)), 2049.0, 1e-9);
  EXPECT_NEAR(u.unwrap(makeNavdataTime(2047, 0)), 4095.0, 1e-9);
  EXPECT_NEAR(u.unwrap(makeNavdataTime(0, 0)), 4096.0, 1e-9);
  // A small step back (an old packet) is not a wrap.
  EXPECT_NEAR(u.unwrap(makeNavdataTime(0, 0) - 0), 4096.0, 1e-9);
}

TEST(ClockMapping, UnwrapNearPicksTheClosestTurn) {
  ClockMapping m;
  m.latest_drone_time = 2048.0 * 3 + 10.0;
  EXPECT_NEAR(m.unwrapNear(9.95), 2048.0 * 3 + 9.95, 1e-9);
  // A PaVE timestamp that does not wrap at 2048 s lands on the same turn.
  EXPECT_NEAR(m.unwrapNear(2048.0 * 3 + 9.95), 2048.0 * 3 + 9.95, 1e-6);
  m.latest_drone_time = 2048.0 * 2 + 0.01;
  EXPECT_NEAR(m.unwrapNear(2047.99), 2048.0 * 2 - 0.01, 1e-9);  // just before the wrap
}
