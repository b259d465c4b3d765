// The simulated AR.Drone 2.0's sensor error models: statistics against their parameters (deterministic seeds),
// rates, the sonar over a box edge, yaw drift, optical flow over poor texture, the clock, and the wire signs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/core/sim/physics.h"
#include "ardrone_nav/core/sim/sensors.h"

namespace ardrone_nav {
namespace core {
namespace sim {
namespace {

constexpr double kDeg = kPi / 180.0;

DroneTruth hovering(double z = 1.0) {
  DroneTruth t;
  t.position = Eigen::Vector3d(0, 0, z);
  t.motors_on = true;
  t.on_ground = false;
  t.specific_force = Eigen::Vector3d(0, 0, kStandardGravity);
  return t;
}

/// Running mean and standard deviation.
struct Stats {
  double n = 0, sum = 0, sum2 = 0;
  void add(double x) {
    n += 1;
    sum += x;
    sum2 += x * x;
  }
  double mean() const { return sum / n; }
  double sd() const { return std::sqrt(std::max(0.0, sum2 / n - mean() * mean()) * n / (n - 1)); }
};

/// Relative tolerance of a sample standard deviation from n independent samples (4 sigma: sd/sqrt(2n)).
double sdTolerance(double n) { return 4.0 / std::sqrt(2.0 * n); }

TEST(SensorModel, PerfectSensorsReportTheTruthWithTheWireSigns) {
  SensorModel sensors(SensorParams::perfect());
  DroneTruth t = hovering(1.2);
  // Nose down 0.1 rad (flying forward), right side down 0.05 rad, yaw 0.3 rad; moving forward, left and up.
  t.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX());
  const double yaw = 0.3;
  const Eigen::Vector3d v_heading(1.0, 0.5, 0.2);  // forward, left, up
  t.velocity = Eigen::Vector3d(std::cos(yaw) * v_heading.x() - std::sin(yaw) * v_heading.y(),
                               std::sin(yaw) * v_heading.x() + std::cos(yaw) * v_heading.y(), v_heading.z());
  t.angular_velocity = Eigen::Vector3d(0.01, 0.02, 0.5);  // turning counter-clockwise
  NavdataPacket packet;
  sensors.sample(t, 0.0, packet);
  sensors.sample(t, 0.05, packet);

  const NavdataDemo& d = packet.demo;
  EXPECT_NEAR(d.theta, -0.1 / kDeg * 1000, 1e-2) << "nose down (REP 103 pitch > 0): theta < 0";
  EXPECT_NEAR(d.phi, 0.05 / kDeg * 1000, 1e-2) << "right side down: phi > 0";
  EXPECT_NEAR(d.psi, -0.3 / kDeg * 1000, 1e-2) << "REP 103 yaw > 0 (counter-clockwise): psi < 0";
  EXPECT_NEAR(d.vx, 1000.0, 1e-2) << "forward: vx > 0";
  EXPECT_NEAR(d.vy, -500.0, 1e-2) << "left: vy < 0";
  EXPECT_NEAR(d.vz, -200.0, 1e-2) << "up: vz < 0";
  EXPECT_NEAR(d.altitude, 1200, 1);

  // ardrone_autonomy's conventions (units.h) give back the REP 103 values.
  const auto rot = autonomyRotationRadians(d);
  EXPECT_NEAR(rot[0], 0.05, 1e-6);
  EXPECT_NEAR(rot[1], 0.1, 1e-6);
  EXPECT_NEAR(rot[2], 0.3, 1e-6);
  const auto vel = autonomyVelocityMetresPerSecond(d);
  EXPECT_NEAR(vel[0], 1.0, 1e-6);
  EXPECT_NEAR(vel[1], 0.5, 1e-6);
  EXPECT_NEAR(vel[2], 0.2, 1e-6);

  // Gyros in the navdata axes: x, -y, -z; counter-clockwise turn reads gz < 0.
  EXPECT_NEAR(packet.phys_measures.phys_gyros[0], 0.01 / kDeg, 1e-4);
  EXPECT_NEAR(packet.phys_measures.phys_gyros[1], -0.02 / kDeg, 1e-4);
  EXPECT_NEAR(packet.phys_measures.phys_gyros[2], -0.5 / kDeg, 1e-4);
  const auto w = autonomyAngularVelocityRadiansPerSecond(packet.phys_measures);
  EXPECT_NEAR(w[2], 0.5, 1e-6);
  EXPECT_EQ(packet.raw_measures.raw_gyros[2], static_cast<std::int16_t>(std::lround(-0.5 / kDeg * 16.48)));

  // Hovering level: the accelerometers read -1 g on the navdata z axis (ardrone_autonomy: az = +1 g).
  SensorModel level(SensorParams::perfect());
  level.sample(hovering(), 0.0, packet);
  EXPECT_NEAR(packet.phys_measures.phys_accs[2], -1000.0, 1e-3);
  EXPECT_NEAR(autonomyAccelerationG(packet.phys_measures)[2], 1.0, 1e-6);
  EXPECT_EQ(packet.raw_measures.raw_accs[2], 2048 - 512);
  EXPECT_EQ(packet.raw_measures.raw_accs[0], 2048);
}

TEST(SensorModel, AccelerometerAnglesSeeGravityAtRestAndNothingInFlight) {
  SensorModel sensors(SensorParams::perfect());
  NavdataPacket packet;
  DroneTruth resting;  // on the ground, tilted 5 degrees nose down and 3 degrees right side down
  resting.orientation = Eigen::AngleAxisd(5 * kDeg, Eigen::Vector3d::UnitY()) *
                        Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitX());
  resting.specific_force = resting.orientation.conjugate() * Eigen::Vector3d(0, 0, kStandardGravity);
  sensors.sample(resting, 0.0, packet);
  EXPECT_NEAR(packet.euler_angles.theta_a, -5000.0, 1.0) << "same sign as demo theta";
  EXPECT_NEAR(packet.euler_angles.phi_a, 3000.0, 1.0);
  EXPECT_NEAR(packet.demo.theta, -5000.0, 1.0);
  EXPECT_EQ(packet.demo.altitude, 0) << "landed: the firmware reports 0";

  DroneTruth flying = hovering();
  flying.orientation = resting.orientation;  // tilted, thrust along body z
  sensors.sample(flying, 0.005, packet);
  EXPECT_NEAR(packet.euler_angles.theta_a, 0.0, 1e-3);
  EXPECT_NEAR(packet.euler_angles.phi_a, 0.0, 1e-3);
}

TEST(SensorModel, InertialNoiseMatchesItsParameters) {
  SensorParams params;
  params.seed = 7;
  SensorModel sensors(params);
  NavdataPacket packet;
  const DroneTruth truth = hovering();
  Stats gyro[3], accel[3], roll, mag;
  const int n = 20000;  // 100 s at 200 Hz
  for (int i = 0; i < n; ++i) {
    sensors.sample(truth, i * 0.005, packet);
    for (int k = 0; k < 3; ++k) {
      gyro[k].add(sensors.readings().gyro[k] - sensors.gyroBias()[k]);
      accel[k].add(packet.phys_measures.phys_accs[k]);
    }
    roll.add(sensors.readings().roll);
    mag.add(packet.magneto.magneto_raw[0]);
  }
  const double tol = sdTolerance(n);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(gyro[k].sd(), params.gyro.noise_sigma, tol * params.gyro.noise_sigma) << "gyro " << k;
    EXPECT_NEAR(gyro[k].mean(), 0.0, 4 * params.gyro.noise_sigma / std::sqrt(n));
    const double accel_sigma = std::hypot(params.accel.noise_sigma, params.accel.vibration_sigma);  // motors on
    EXPECT_NEAR(accel[k].sd(), accel_sigma, tol * accel_sigma) << "accel " << k;
  }
  EXPECT_NEAR(roll.sd(), params.attitude.noise_sigma, tol * params.attitude.noise_sigma);
  EXPECT_NEAR(roll.mean(), sensors.attitudeBias().x(), 4 * params.attitude.noise_sigma / std::sqrt(n));
  EXPECT_NEAR(mag.sd(), params.magnetometer.noise_sigma, tol * params.magnetometer.noise_sigma);
  EXPECT_NEAR(accel[2].mean(), -1000.0, 5 * params.accel.bias_sigma) << "gravity plus the per-flight bias";

  // Motors off: no vibration.
  DroneTruth landed;
  SensorModel quiet(params);
  Stats still;
  for (int i = 0; i < n; ++i) {
    quiet.sample(landed, i * 0.005, packet);
    still.add(packet.phys_measures.phys_accs[0]);
  }
  EXPECT_NEAR(still.sd(), params.accel.noise_sigma, tol * params.accel.noise_sigma);
}

TEST(SensorModel, PerFlightErrorsMatchTheirParametersAcrossFlights) {
  const SensorParams params;
  Stats scale, flow_bias, attitude_bias, gyro_bias, offset, baro;
  const int flights = 2000;
  for (int seed = 1; seed <= flights; ++seed) {
    SensorParams p = params;
    p.seed = static_cast<std::uint64_t>(seed);
    SensorModel s(p);
    scale.add(s.flowScaleError(0));
    attitude_bias.add(s.attitudeBias().y());
    gyro_bias.add(s.gyroBias().z());
    offset.add(s.yawOffset());
    baro.add(s.barometerOffset());
  }
  const double tol = sdTolerance(flights);
  EXPECT_NEAR(scale.sd(), params.optical_flow.scale_sigma, tol * params.optical_flow.scale_sigma);
  EXPECT_NEAR(attitude_bias.sd(), params.attitude.bias_sigma, tol * params.attitude.bias_sigma);
  EXPECT_NEAR(gyro_bias.sd(), params.gyro.bias_sigma, tol * params.gyro.bias_sigma);
  EXPECT_NEAR(baro.sd(), params.barometer.offset_sigma, tol * params.barometer.offset_sigma);
  const double uniform_sd = params.yaw.offset_range / std::sqrt(3.0);
  EXPECT_NEAR(offset.sd(), uniform_sd, 0.05 * uniform_sd) << "yaw offset uniform in +-180 degrees";
  EXPECT_NEAR(scale.mean(), 0.0, 4 * params.optical_flow.scale_sigma / std::sqrt(flights));
}

TEST(SensorModel, DeterministicForASeed) {
  SensorParams params;
  params.seed = 99;
  SensorModel a(params), b(params);
  params.seed = 100;
  SensorModel c(params);
  NavdataPacket pa, pb, pc;
  bool differs = false;
  DroneTruth t = hovering();
  t.velocity.x() = 0.5;
  for (int i = 0; i < 400; ++i) {
    a.sample(t, i * 0.005, pa);
    b.sample(t, i * 0.005, pb);
    c.sample(t, i * 0.005, pc);
    EXPECT_EQ(pa.demo.vx, pb.demo.vx);
    EXPECT_EQ(pa.demo.psi, pb.demo.psi);
    EXPECT_EQ(pa.phys_measures.phys_accs, pb.phys_measures.phys_accs);
    differs = differs || pa.demo.vx != pc.demo.vx;
  }
  EXPECT_TRUE(differs);
  a.reset(99);
  a.sample(t, 0.0, pa);
  SensorParams again;
  again.seed = 99;
  SensorModel d(again);
  d.sample(t, 0.0, pb);
  EXPECT_EQ(pa.demo.vx, pb.demo.vx) << "reset(seed) is a fresh model";
}

TEST(SensorModel, OpticalFlowNoiseGrowsWithSpeedHeightAndPoorTexture) {
  // White noise from successive 60 Hz frames: the difference of two frames has variance 2 sigma^2 (the
  // 30 s Gauss-Markov bias moves by ~0.4 mm/s per frame, negligible).
  auto frameNoise = [](double speed, double height, double quality) {
    SensorParams params;
    params.seed = 3;
    SensorModel sensors(params);
    sensors.setTextureQuality([quality](double, double, double) { return quality; });
    DroneTruth t = hovering(height);
    t.velocity.x() = speed;
    NavdataPacket packet;
    Stats diff;
    double previous = 0;
    bool have = false;
    std::int64_t frame = -1;
    for (int i = 0; i < 60000; ++i) {  // 300 s
      const double time = i * 0.005;
      t.position.x() = speed * time;
      sensors.sample(t, time, packet);
      const auto f = static_cast<std::int64_t>(std::floor(time * 60 + 1e-9));
      if (f == frame) continue;
      frame = f;
      const double v = sensors.readings().velocity.x();
      if (have) diff.add(v - previous);
      previous = v;
      have = true;
    }
    return std::make_pair(diff.sd() / std::sqrt(2.0), diff.n);
  };
  const OpticalFlowParams of;
  const auto [rest, n_rest] = frameNoise(0.0, 1.0, 1.0);
  EXPECT_NEAR(rest, of.noise_base, sdTolerance(n_rest) * of.noise_base);
  const auto [fast, n_fast] = frameNoise(2.0, 1.0, 1.0);
  const double expected_fast = of.noise_base + 2.0 * of.noise_per_speed;
  // At speed the per-flight scale error also multiplies the signal, not the noise; the frame difference of a
  // constant speed removes it.
  EXPECT_NEAR(fast, expected_fast, sdTolerance(n_fast) * expected_fast);
  const auto [high, n_high] = frameNoise(0.0, 2.0, 1.0);
  EXPECT_NEAR(high, 2.0 * of.noise_base, sdTolerance(n_high) * 2.0 * of.noise_base) << "twice as noisy at 2 m";
  const auto [poor, n_poor] = frameNoise(0.0, 1.0, 0.5);
  EXPECT_NEAR(poor, 2.0 * of.noise_base, sdTolerance(n_poor) * 2.0 * of.noise_base) << "quality 0.5: twice as noisy";
  std::printf("[figures] flow noise: rest %.4f, 2 m/s %.4f, 2 m %.4f, quality 0.5 %.4f m/s\n", rest, fast, high, poor);
}

TEST(SensorModel, OpticalFlowFallsBackOnTheDragModelOverFeaturelessGround) {
  // Over a featureless floor (quality 0.1 < threshold) the velocity is the drag model's, whose error grows; it
  // recovers over texture. RMS error across flights at 1 s and 10 s without vision.
  const int flights = 200;
  Stats err1, err10, err_vision;
  int invalid = 0, recovered = 0;
  for (int seed = 1; seed <= flights; ++seed) {
    SensorParams params;
    params.seed = static_cast<std::uint64_t>(seed);
    SensorModel sensors(params);
    bool poor = false;
    sensors.setTextureQuality([&poor](double, double, double) { return poor ? 0.1 : 0.9; });
    DroneTruth t = hovering();
    NavdataPacket packet;
    double time = 0;
    auto run = [&](double duration) {
      for (int i = 0; i < static_cast<int>(duration / 0.005 + 0.5); ++i) {
        time += 0.005;
        sensors.sample(t, time, packet);
      }
    };
    run(2.0);
    err_vision.add(sensors.readings().velocity.x());
    poor = true;
    run(1.0);
    invalid += sensors.readings().vision_valid ? 0 : 1;
    err1.add(sensors.readings().velocity.x());
    run(9.0);
    err10.add(sensors.readings().velocity.x());
    poor = false;
    run(0.1);
    recovered += sensors.readings().vision_valid ? 1 : 0;
  }
  const auto rms = [](const Stats& s) { return std::sqrt(s.sum2 / s.n); };
  std::printf("[figures] velocity error RMS: vision %.3f, 1 s without %.3f, 10 s without %.3f m/s\n", rms(err_vision),
              rms(err1), rms(err10));
  EXPECT_EQ(invalid, flights);
  EXPECT_EQ(recovered, flights);
  EXPECT_GT(rms(err10), 2.0 * rms(err_vision)) << "the drag model drifts";
  EXPECT_GT(rms(err10), rms(err1)) << "and its error grows";
}

TEST(SensorModel, SonarUpdatesAt25Hz) {
  SensorParams params;
  params.seed = 5;
  SensorModel sensors(params);
  DroneTruth t = hovering(1.0);
  t.velocity.z() = 0.5;
  NavdataPacket packet;
  double previous = -1;
  std::int32_t previous_mm = -1;
  int changes = 0;
  for (int i = 0; i < 200; ++i) {  // 1 s at 200 Hz
    const double time = i * 0.005;
    t.position.z() = 1.0 + 0.5 * time;
    sensors.sample(t, time, packet);
    const double sonar = sensors.readings().sonar;
    if (i > 0 && sonar != previous) {
      ++changes;
      EXPECT_EQ(i % 8, 0) << "the sonar changes only every 40 ms (8 packets), at t = " << time;
    }
    if (i > 0 && packet.demo.altitude != previous_mm) {
      EXPECT_EQ(i % 8, 0) << "so does the demo altitude, at t = " << time;
    }
    previous = sonar;
    previous_mm = packet.demo.altitude;
  }
  EXPECT_EQ(changes, 24) << "25 readings in 1 s";
}

TEST(SensorModel, SonarNoiseAndRange) {
  SensorParams params;
  params.seed = 11;
  SensorModel sensors(params);
  NavdataPacket packet;
  Stats sonar;
  for (int i = 0; i < 25 * 400; ++i) {  // 400 s, one sample per sonar reading
    sensors.sample(hovering(1.5), i * 0.04, packet);
    sonar.add(sensors.readings().sonar);
  }
  EXPECT_NEAR(sonar.sd(), params.sonar.noise_sigma, sdTolerance(sonar.n) * params.sonar.noise_sigma);
  EXPECT_NEAR(sonar.mean(), 1.5, 4 * params.sonar.noise_sigma / std::sqrt(sonar.n));

  SensorModel perfect(SensorParams::perfect());
  perfect.sample(hovering(0.1), 0.0, packet);
  EXPECT_EQ(packet.demo.altitude, 240) << "closer than the 0.24 m minimum range";
  // Climb out of sonar range: the altitude continues on the barometer.
  DroneTruth t = hovering(4.0);
  double time = 0.04;
  for (; time < 8.0; time += 0.005) perfect.sample(t, time, packet);
  EXPECT_TRUE(perfect.readings().sonar_valid);
  EXPECT_NEAR(perfect.readings().altitude, 4.0, 1e-9);
  for (; time < 16.0; time += 0.005) {
    t.position.z() = std::min(6.0, 4.0 + 0.5 * (time - 8.0));
    t.velocity.z() = t.position.z() < 6.0 ? 0.5 : 0.0;
    perfect.sample(t, time, packet);
  }
  EXPECT_FALSE(perfect.readings().sonar_valid);
  EXPECT_EQ(packet.kalman_pressure.flag_rejet_us, 1);
  EXPECT_NEAR(perfect.readings().altitude, 6.0, 0.1) << "barometric altitude, continuous with the sonar";
}

TEST(SensorModel, SonarJumpsByTheBoxHeightAtItsEdge) {
  // Floor at 0, a 0.5 m box for x >= 2 m; the drone flies along x at 1.5 m.
  const SurfaceHeightFn box = [](double x, double, double z_from) { return (x >= 2.0 && z_from >= 0.5) ? 0.5 : 0.0; };
  SensorModel sensors(SensorParams::perfect());
  sensors.setSurfaceHeight(box);
  DroneTruth t = hovering(1.5);
  t.velocity.x() = 1.0;
  NavdataPacket packet;
  std::vector<double> altitude;
  std::vector<double> x;
  for (int i = 0; i <= 800; ++i) {  // x from 0 to 4 m at 1 m/s
    const double time = i * 0.005;
    t.position.x() = time;
    sensors.sample(t, time, packet);
    if (i % 8 == 0) {
      altitude.push_back(packet.demo.altitude / 1000.0);
      x.push_back(t.position.x());
    }
  }
  EXPECT_NEAR(altitude.front(), 1.5, 1e-3);
  EXPECT_NEAR(altitude.back(), 1.0, 1e-3);
  EXPECT_NEAR(altitude.front() - altitude.back(), 0.5, 1e-3) << "the box height";
  double largest = 0, at = 0;
  for (size_t i = 1; i < altitude.size(); ++i) {
    if (altitude[i - 1] - altitude[i] > largest) {
      largest = altitude[i - 1] - altitude[i];
      at = x[i];
    }
  }
  std::printf("[figures] sonar jump %.3f m at x = %.2f m (edge at 2.0 m, 40 degree beam)\n", largest, at);
  EXPECT_GT(largest, 0.4) << "a jump within one 40 ms reading, not a ramp";
  EXPECT_GT(at, 2.0 - 1.0 * std::tan(20 * kDeg) - 0.05) << "when the edge enters the beam";
  EXPECT_LE(at, 2.0);
}

TEST(SensorModel, YawDriftRateStatistics) {
  const SensorParams base;
  const int flights = 400;
  const double duration = 60.0;
  constexpr double kStep = 0.05;  // the drift integrates exactly at any step; 20 Hz keeps the test fast
  Stats rate;
  for (int seed = 1; seed <= flights; ++seed) {
    SensorParams params = base;
    params.seed = static_cast<std::uint64_t>(seed);
    SensorModel sensors(params);
    NavdataPacket packet;
    const DroneTruth t = hovering();
    sensors.sample(t, 0.0, packet);
    const double start = sensors.readings().yaw;
    for (int i = 1; i <= static_cast<int>(duration / kStep + 0.5); ++i) sensors.sample(t, i * kStep, packet);
    rate.add(std::remainder(sensors.readings().yaw - start, 2 * kPi) / duration);
  }
  // Drift rate over T: b0 + the mean of its random walk, variance sigma_b^2 + walk^2 T / 3, plus the angle random
  // walk of the per-sample white noise, sigma^2 dt / T (0.4 % of the total here).
  const GyroParams& g = base.gyro;
  const double expected = std::sqrt(g.bias_sigma * g.bias_sigma + g.bias_walk * g.bias_walk * duration / 3.0 +
                                    g.noise_sigma * g.noise_sigma * kStep / duration);
  std::printf("[figures] yaw drift rate: sd %.3f deg/min (expected %.3f), mean %.3f deg/min\n",
              rate.sd() / kDeg * 60, expected / kDeg * 60, rate.mean() / kDeg * 60);
  EXPECT_NEAR(rate.sd(), expected, sdTolerance(flights) * expected);
  EXPECT_NEAR(rate.mean(), 0.0, 4 * expected / std::sqrt(flights));
  EXPECT_GT(rate.sd() / kDeg * 60, 0.5) << "drone-figures §2.5 assumption 0.5-2 deg/min";
  EXPECT_LT(rate.sd() / kDeg * 60, 2.0);
}

TEST(SensorModel, ClockOffsetAndDriftInTheTimeOption) {
  SensorParams params = SensorParams::perfect();
  params.clock.offset = 100.0;
  params.clock.drift_ppm = 50.0;
  SensorModel sensors(params);
  NavdataPacket packet;
  sensors.sample(hovering(), 1000.0, packet);
  EXPECT_NEAR(navdataTimeToSeconds(packet.time.time), 100.0 + 1000.0 * (1 + 50e-6), 1.5e-6);
  EXPECT_NEAR(sensors.readings().drone_time, 1100.05, 1e-9);
  sensors.sample(hovering(), 2000.0, packet);
  EXPECT_NEAR(navdataTimeToSeconds(packet.time.time), 2100.1 - 2048.0, 1.5e-6) << "the 11-bit seconds wrap";
  EXPECT_EQ(navdataTimeMicroseconds(packet.time.time), 100000u);

  SensorModel defaults;  // offset 20 s, +20 ppm
  defaults.sample(hovering(), 500.0, packet);
  EXPECT_NEAR(navdataTimeToSeconds(packet.time.time), 20.0 + 500.0 * (1 + 20e-6), 1.5e-6);
}

TEST(SensorModel, BarometerAltitudeMagnetometerHeadingAndWind) {
  SensorParams params = SensorParams::perfect();
  params.magnetometer.x_axis_bearing = 30 * kDeg;  // the world's x axis points 30 degrees east of north
  SensorModel sensors(params);
  NavdataPacket packet;
  DroneTruth t;  // on the ground: the barometer takes its reference
  double time = 0;
  for (; time < 2.0; time += 0.005) sensors.sample(t, time, packet);
  EXPECT_NEAR(packet.pressure_raw.pression_meas, 101325, 1);
  t = hovering(10.0);
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(50 * kDeg, Eigen::Vector3d::UnitZ()));
  SampleContext context;
  context.wind.velocity = Eigen::Vector3d(0, -3.0, 0);  // blowing towards -y: 30 + 90 = 120 degrees
  for (; time < 12.0; time += 0.005) sensors.sample(t, time, context, packet);
  EXPECT_NEAR(packet.pressure_raw.pression_meas, 101325 - 120, 3) << "~12 Pa per metre near sea level";
  EXPECT_NEAR(sensors.readings().baro_altitude, 10.0, 0.05);
  EXPECT_NEAR(packet.kalman_pressure.est_z, 10.0, 0.05);
  // Nose bearing = 30 - 50 = -20 degrees.
  EXPECT_NEAR(std::remainder(packet.magneto.heading_unwrapped + 20.0, 360.0), 0.0, 0.01);
  EXPECT_NEAR(packet.magneto.magneto_radius, params.magnetometer.field_strength, 1e-3);
  EXPECT_NEAR(packet.wind_speed.wind_speed, 3.0, 1e-3);
  EXPECT_NEAR(packet.wind_speed.wind_angle, 120 * kDeg, 1e-3);
}

TEST(SensorModel, ReferencesPwmAndBatteryVoltage) {
  DronePhysics physics;
  DroneTruth start;
  start.position.z() = 1.0;
  start.motors_on = true;
  start.on_ground = false;
  start.battery_fraction = 0.2;
  physics.reset(start);
  ControlReference ref;
  ref.mode = ControlReference::Mode::Attitude;
  ref.pitch = 0.1;  // nose down
  ref.roll = -0.05;
  physics.step(0.005, ref);
  SensorModel sensors(SensorParams::perfect());
  NavdataPacket packet;
  sensors.sample(physics.truth(), 0.005, makeSampleContext(physics, ref, WindSample{}), packet);
  EXPECT_EQ(packet.references.ref_theta, static_cast<std::int32_t>(std::lround(-0.1 / kDeg * 1000)));
  EXPECT_EQ(packet.references.ref_phi, static_cast<std::int32_t>(std::lround(-0.05 / kDeg * 1000)));
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(packet.pwm.motor[i], 150);  // ~sqrt(1.03 / 1.56) of full scale in hover
    EXPECT_LT(packet.pwm.motor[i], 255);
  }
  EXPECT_NEAR(packet.raw_measures.vbat_raw, 9680, 5) << "20 % charge: 9.68 V";
}

TEST(SensorModel, FirmwareHoverOnTheOpticalFlowDriftsLikeTheRealDrone) {
  // The whole loop: physics, sensors, the firmware's hover on its measured velocity, 60 s.
  auto fly = [](const SensorParams& params) {
    DronePhysics physics;
    DroneTruth start;
    start.position.z() = 1.0;
    start.motors_on = true;
    start.on_ground = false;
    physics.reset(start);
    SensorModel sensors(params);
    FirmwareFlightControl control;
    FlightCommand hover;
    hover.mode = FlightMode::Hover;
    NavdataPacket packet;
    double worst_altitude = 0;
    for (int i = 0; i < 12000; ++i) {
      const double t = i * 0.005;
      sensors.sample(physics.truth(), t, packet);
      physics.step(0.005, control.update(0.005, hover, sensors.feedback()));
      worst_altitude = std::max(worst_altitude, std::abs(physics.truth().position.z() - 1.0));
    }
    return std::make_pair(physics.truth().position.head<2>().norm(), worst_altitude);
  };
  const auto [perfect_drift, perfect_alt] = fly(SensorParams::perfect());
  EXPECT_LT(perfect_drift, 1e-3);
  EXPECT_LT(perfect_alt, 1e-3);
  Stats drift;
  for (int seed = 1; seed <= 10; ++seed) {
    SensorParams params;
    params.seed = static_cast<std::uint64_t>(seed);
    const auto [d, alt] = fly(params);
    drift.add(d);
    EXPECT_LT(alt, 0.05) << "seed " << seed;
  }
  std::printf("[figures] firmware hover, 60 s on the optical flow: mean drift %.3f m (sd %.3f)\n", drift.mean(),
              drift.sd());
  EXPECT_GT(drift.mean(), 0.05) << "drifts";
  EXPECT_LT(drift.mean(), 3.0) << "but holds roughly (tum: odometry-only hold drifted 6 m)";
}

}  // namespace
}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
