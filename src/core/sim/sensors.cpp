#include "ardrone_nav/core/sim/sensors.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ardrone_nav/core/protocol/units.h"

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

constexpr double kRadToMdeg = 180000.0 / kPi;
constexpr double kRadToDeg = 180.0 / kPi;

// One independent stream per sensor: splitmix64 decorrelates the seeds of neighbouring streams and seeds.
std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

void SensorModel::RandomStream::seed(std::uint64_t seed, std::uint64_t stream) {
  engine.seed(splitmix64(splitmix64(seed) ^ splitmix64(stream + 1)));
  normal.reset();
}

namespace {

// Always one draw per call, whatever sigma is, so that a zero parameter does not shift the stream.
double gauss(SensorModel::RandomStream& rng, double sigma) { return sigma * rng.normal(rng.engine); }

double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// Unwraps `angle` (rad) to be continuous with `previous` (rad, unwrapped).
double unwrapNear(double angle, double previous) { return previous + wrapAngle(angle - previous); }

// REP 103 body vector (x forward, y left, z up) <-> the navdata's body axes (x forward, y right, z down).
Eigen::Vector3d toNavdataAxes(const Eigen::Vector3d& v) { return Eigen::Vector3d(v.x(), -v.y(), -v.z()); }

template <typename Int>
Int clampToInt(double v) {
  const double lo = static_cast<double>(std::numeric_limits<Int>::min());
  const double hi = static_cast<double>(std::numeric_limits<Int>::max());
  return static_cast<Int>(std::lround(std::clamp(std::isfinite(v) ? v : 0.0, lo, hi)));
}

// ISA barometric formula, Pa at height h (m) above the reference pressure's level, and its inverse.
double pressureAtHeight(double reference, double h) { return reference * std::pow(1.0 - 2.25577e-5 * h, 5.25588); }
double heightAtPressure(double reference, double p) { return 44330.77 * (1.0 - std::pow(p / reference, 0.190263)); }

// The heading frame's horizontal velocity (REP 103: x forward, y left) of a world velocity.
Eigen::Vector2d headingVelocity(const Eigen::Vector3d& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return Eigen::Vector2d(c * v.x() + s * v.y(), -s * v.x() + c * v.y());
}

}  // namespace

SensorParams SensorParams::perfect() {
  SensorParams p;
  p.optical_flow.scale_sigma = 0.0;
  p.optical_flow.bias_sigma = 0.0;
  p.optical_flow.noise_base = 0.0;
  p.optical_flow.noise_per_speed = 0.0;
  p.optical_flow.fallback_bias_walk = 0.0;
  p.optical_flow.vertical_noise = 0.0;
  p.sonar.noise_sigma = 0.0;
  p.attitude.noise_sigma = 0.0;
  p.attitude.bias_sigma = 0.0;
  p.attitude.trim_residual_sigma = 0.0;
  p.yaw.offset_range = 0.0;
  p.gyro.noise_sigma = 0.0;
  p.gyro.bias_sigma = 0.0;
  p.gyro.bias_walk = 0.0;
  p.accel.noise_sigma = 0.0;
  p.accel.vibration_sigma = 0.0;
  p.accel.bias_sigma = 0.0;
  p.magnetometer.noise_sigma = 0.0;
  p.barometer.noise_sigma = 0.0;
  p.barometer.offset_sigma = 0.0;
  p.barometer.dynamic_pressure_factor = 0.0;
  p.clock.offset = 0.0;
  p.clock.drift_ppm = 0.0;
  p.wind_estimate.time_constant = 0.0;
  return p;
}

SampleContext makeSampleContext(const DronePhysics& physics, const ControlReference& reference,
                                const WindSample& wind) {
  SampleContext context;
  context.wind = wind;
  context.reference = reference;
  for (int i = 0; i < 4; ++i) {
    context.rotor_fraction[i] = std::clamp(physics.rotors().thrust[i] / physics.params().max_rotor_thrust, 0.0, 1.0);
  }
  return context;
}

SensorModel::SensorModel(const SensorParams& params)
    : params_(params), surface_(flatFloor()), quality_([](double, double, double) { return 1.0; }) {
  reset(params.seed);
}

void SensorModel::reset(std::uint64_t seed) {
  params_.seed = seed;
  rng_flow_.seed(seed, 0);
  rng_sonar_.seed(seed, 1);
  rng_attitude_.seed(seed, 2);
  rng_gyro_.seed(seed, 3);
  rng_accel_.seed(seed, 4);
  rng_magneto_.seed(seed, 5);
  rng_baro_.seed(seed, 6);
  rng_flight_.seed(seed, 7);

  // Per-flight errors, in a fixed order from their own stream.
  const OpticalFlowParams& of = params_.optical_flow;
  for (int i = 0; i < 2; ++i) flow_scale_[i] = gauss(rng_flight_, of.scale_sigma);
  for (int i = 0; i < 2; ++i) flow_bias_[i] = gauss(rng_flight_, of.bias_sigma);  // stationary start
  for (int i = 0; i < 2; ++i) attitude_bias_[i] = gauss(rng_flight_, params_.attitude.bias_sigma);
  for (int i = 0; i < 3; ++i) gyro_bias_[i] = gauss(rng_flight_, params_.gyro.bias_sigma);
  for (int i = 0; i < 3; ++i) accel_bias_[i] = gauss(rng_flight_, params_.accel.bias_sigma);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  yaw_offset_ = params_.yaw.offset_range * uniform(rng_flight_.engine);
  baro_offset_ = gauss(rng_flight_, params_.barometer.offset_sigma);

  started_ = false;
  last_t_ = 0.0;
  yaw_error_ = 0.0;
  flow_velocity_.setZero();
  fallback_bias_.setZero();
  vision_tick_ = -1;
  vision_time_ = 0.0;
  vision_truth_ = DroneTruth{};
  vision_yaw_ = vision_roll_ = vision_pitch_ = 0.0;
  sonar_tick_ = -1;
  sonar_offset_ = 0.0;
  baro_tick_ = -1;
  ground_pressure_ref_ = 0.0;
  baro_initialised_ = false;
  baro_vertical_speed_ = 0.0;
  heading_unwrapped_ = heading_gyro_unwrapped_ = 0.0;
  heading_started_ = false;
  wind_estimate_.setZero();
  readings_ = SensorReadings{};
}

void SensorModel::flatTrim() {
  for (int i = 0; i < 2; ++i) attitude_bias_[i] = gauss(rng_flight_, params_.attitude.trim_residual_sigma);
}

double SensorModel::droneClock(double t) const {
  return params_.clock.offset + t * (1.0 + params_.clock.drift_ppm * 1e-6);
}

std::uint32_t SensorModel::navdataTime(double t) const { return navdataTimeFromSeconds(droneClock(t)); }

FlightFeedback SensorModel::feedback() const {
  FlightFeedback f;
  f.horizontal_velocity = readings_.velocity.head<2>();
  f.altitude = readings_.altitude;
  return f;
}

double SensorModel::sonarRange(const DroneTruth& truth) const {
  // Nearest return inside the beam cone, sampled on the axis below and on rings of 8 points around it: the
  // reading jumps when a box or table edge enters the cone (before the drone is over it).
  const SonarParams& sp = params_.sonar;
  const Eigen::Vector3d& s = truth.position;
  const Eigen::Vector3d axis = -(truth.orientation * Eigen::Vector3d::UnitZ());
  const double below = surface_(s.x(), s.y(), s.z());
  if (!std::isfinite(below)) return -1.0;
  const double h0 = s.z() - below;
  if (h0 <= 0.0) return 0.0;
  const double tilt = std::acos(std::clamp(-axis.z(), -1.0, 1.0));
  const double half = std::max(0.0, sp.beam_half_angle);
  const double cos_half = std::cos(half);
  const double reach = h0 * std::tan(std::min(half + tilt, 1.4));
  const int rings = half > 0.0 ? std::max(0, sp.beam_rings) : 0;
  double best = std::numeric_limits<double>::infinity();
  for (int ring = 0; ring <= rings; ++ring) {
    const double radius = rings > 0 ? reach * ring / rings : 0.0;
    const int points = ring == 0 ? 1 : 8;
    for (int k = 0; k < points; ++k) {
      const double azimuth = k * (kPi / 4.0);
      const double dx = radius * std::cos(azimuth), dy = radius * std::sin(azimuth);
      const double zs = surface_(s.x() + dx, s.y() + dy, s.z());
      if (!std::isfinite(zs)) continue;
      const Eigen::Vector3d w(dx, dy, zs - s.z());
      const double d = w.norm();
      if (d <= 0.0) return 0.0;
      if (w.dot(axis) >= d * cos_half - 1e-12) best = std::min(best, d);
    }
  }
  // Tilted beyond the cone's half-angle with no sample inside: the axis ray on the surface below.
  if (!std::isfinite(best)) best = h0 / std::max(std::cos(tilt), 0.1);
  return best;
}

void SensorModel::updateVision(const DroneTruth& truth, double t) {
  const OpticalFlowParams& of = params_.optical_flow;
  const std::int64_t tick = static_cast<std::int64_t>(std::floor(t * of.rate_hz + 1e-9));
  if (tick <= vision_tick_) return;
  const double dt = vision_tick_ < 0 ? 0.0 : static_cast<double>(tick - vision_tick_) / of.rate_hz;
  vision_tick_ = tick;

  // Gauss-Markov bias, discretised exactly.
  if (of.bias_time_constant > 0.0) {
    const double decay = std::exp(-dt / of.bias_time_constant);
    const double spread = of.bias_sigma * std::sqrt(1.0 - decay * decay);
    for (int i = 0; i < 2; ++i) flow_bias_[i] = decay * flow_bias_[i] + gauss(rng_flow_, spread);
  }
  const Eigen::Vector3d& p = truth.position;
  const double below = surface_(p.x(), p.y(), p.z());
  const double height = std::isfinite(below) ? std::max(0.0, p.z() - below) : of.reference_height;
  const double quality = std::clamp(quality_(p.x(), p.y(), p.z()), 0.0, 1.0);
  readings_.texture_quality = quality;
  const Eigen::Vector2d n(gauss(rng_flow_, 1.0), gauss(rng_flow_, 1.0));

  const bool valid = truth.on_ground || quality >= of.quality_threshold;
  if (truth.on_ground) {
    flow_velocity_.setZero();  // landed: the firmware reports no motion
    fallback_bias_.setZero();
  } else if (valid) {
    const Eigen::Vector2d v = headingVelocity(truth.velocity, truth.rollPitchYaw().z());
    const double sigma = (of.noise_base + of.noise_per_speed * v.norm()) *
                         std::max(1.0, height / std::max(of.reference_height, 1e-3)) / std::max(quality, 1e-3);
    flow_velocity_ = (Eigen::Array2d::Ones() + flow_scale_.array()).matrix().cwiseProduct(v) + flow_bias_ + sigma * n;
    fallback_bias_.setZero();
  }
  // (Not valid: flow_velocity_ keeps the drag model's state, which updateFallback() advances every call.)
  readings_.vision_valid = valid;
  vision_time_ = t;
  vision_truth_ = truth;
  vision_roll_ = readings_.roll;
  vision_pitch_ = readings_.pitch;
  vision_yaw_ = readings_.yaw;
}

void SensorModel::updateFallback(double dt) {
  // The firmware's aerodynamic model alone (vision lost): horizontal thrust from the MEASURED tilt against a
  // linear drag, in the heading frame, with a slowly growing bias. Starts from the last vision velocity.
  const OpticalFlowParams& of = params_.optical_flow;
  const double g = kStandardGravity;
  const Eigen::Vector2d accel(g * std::tan(readings_.pitch),
                              -g * std::tan(readings_.roll) / std::max(std::cos(readings_.pitch), 0.1));
  flow_velocity_ += dt * (accel - of.fallback_drag * flow_velocity_);
  const double walk = of.fallback_bias_walk * std::sqrt(dt);
  for (int i = 0; i < 2; ++i) fallback_bias_[i] += gauss(rng_flow_, walk);
}

void SensorModel::updateSonar(const DroneTruth& truth, double t) {
  const SonarParams& sp = params_.sonar;
  const std::int64_t tick = static_cast<std::int64_t>(std::floor(t * sp.rate_hz + 1e-9));
  if (tick <= sonar_tick_) return;
  sonar_tick_ = tick;
  const double range = sonarRange(truth);
  const double noise = gauss(rng_sonar_, sp.noise_sigma);
  if (range < 0.0 || range > sp.max_range) {
    readings_.sonar_valid = false;  // no echo: keep the last reading; the altitude comes from the barometer
    return;
  }
  readings_.sonar_valid = true;
  readings_.sonar = std::max(sp.min_range, range + noise);
  sonar_offset_ = readings_.sonar - readings_.baro_altitude;
}

void SensorModel::updateBarometer(const DroneTruth& truth, double t, const WindSample& wind) {
  const BarometerParams& bp = params_.barometer;
  const std::int64_t tick = static_cast<std::int64_t>(std::floor(t * bp.rate_hz + 1e-9));
  if (tick <= baro_tick_) return;
  const double dt = baro_tick_ < 0 ? 0.0 : static_cast<double>(tick - baro_tick_) / bp.rate_hz;
  baro_tick_ = tick;

  const Eigen::Vector3d air = truth.velocity - wind.velocity;
  const double dynamic = 0.5 * bp.air_density * air.squaredNorm();
  const double p = pressureAtHeight(bp.ground_pressure, truth.position.z()) - bp.dynamic_pressure_factor * dynamic +
                   baro_offset_ + gauss(rng_baro_, bp.noise_sigma);
  readings_.pressure = p;

  // The firmware's barometric altitude above a pressure reference it takes on the ground: a complementary
  // filter, predicted with its vertical speed and pulled towards the barometer with the filter's time constant
  // (so it does not lag a climb, and the barometer's noise is smoothed).
  const double alpha = bp.filter_time_constant > 0.0 ? 1.0 - std::exp(-dt / bp.filter_time_constant) : 1.0;
  if (!baro_initialised_) {
    ground_pressure_ref_ = p;
    readings_.baro_altitude = 0.0;
    baro_initialised_ = true;
  } else if (truth.on_ground) {
    ground_pressure_ref_ += alpha * (p - ground_pressure_ref_);
  }
  const double raw_altitude = heightAtPressure(ground_pressure_ref_, p);
  const double predicted = readings_.baro_altitude + dt * readings_.velocity.z();
  readings_.baro_altitude = predicted + alpha * (raw_altitude - predicted);
  baro_vertical_speed_ = readings_.velocity.z();
}

void SensorModel::sample(const DroneTruth& truth, double t, const SampleContext& context, NavdataPacket& out) {
  const double dt = started_ ? std::max(0.0, t - last_t_) : 0.0;
  started_ = true;
  last_t_ = t;
  readings_.time = t;
  readings_.drone_time = droneClock(t);

  const Eigen::Vector3d rpy = truth.rollPitchYaw();

  // Gyros: truth + per-flight bias (random walk) + white noise. The firmware's yaw integrates the z error.
  const GyroParams& gp = params_.gyro;
  const double walk = gp.bias_walk * std::sqrt(dt);
  for (int i = 0; i < 3; ++i) gyro_bias_[i] += gauss(rng_gyro_, walk);
  Eigen::Vector3d gyro_noise;
  for (int i = 0; i < 3; ++i) gyro_noise[i] = gauss(rng_gyro_, gp.noise_sigma);
  readings_.gyro = truth.angular_velocity + gyro_bias_ + gyro_noise;
  yaw_error_ += dt * (gyro_bias_.z() + gyro_noise.z());

  // Attitude estimate: roll/pitch with a per-flight bias and white noise; yaw with its offset and drift.
  const AttitudeParams& ap = params_.attitude;
  readings_.roll = rpy.x() + attitude_bias_.x() + gauss(rng_attitude_, ap.noise_sigma);
  readings_.pitch = rpy.y() + attitude_bias_.y() + gauss(rng_attitude_, ap.noise_sigma);
  readings_.yaw = wrapAngle(rpy.z() + yaw_offset_ + yaw_error_);

  // Accelerometers, in the navdata's axes and mg.
  const AccelParams& acp = params_.accel;
  const Eigen::Vector3d f_mg = toNavdataAxes(truth.specific_force) * (1000.0 / kStandardGravity);
  Eigen::Vector3d accel_mg;
  for (int i = 0; i < 3; ++i) {
    const double vibration = gauss(rng_accel_, acp.vibration_sigma);
    accel_mg[i] = f_mg[i] + accel_bias_[i] + gauss(rng_accel_, acp.noise_sigma) + (truth.motors_on ? vibration : 0.0);
  }
  readings_.accel = toNavdataAxes(accel_mg) * (kStandardGravity / 1000.0);

  // Magnetometer: the Earth field (north along the world direction of bearing 0, dipping down), body axes.
  const MagnetometerParams& mp = params_.magnetometer;
  const Eigen::Vector3d north(std::cos(mp.x_axis_bearing), std::sin(mp.x_axis_bearing), 0.0);
  const Eigen::Vector3d field_world =
      mp.field_strength * (std::cos(mp.inclination) * north - std::sin(mp.inclination) * Eigen::Vector3d::UnitZ());
  Eigen::Vector3d field_body = truth.orientation.conjugate() * field_world;
  for (int i = 0; i < 3; ++i) field_body[i] += gauss(rng_magneto_, mp.noise_sigma);
  readings_.magnetic = field_body;

  // Optical flow at 60 Hz (or the drag model between and without vision frames), vertical speed every call.
  updateVision(truth, t);
  if (!readings_.vision_valid && !truth.on_ground) updateFallback(dt);
  const double vz = truth.on_ground ? 0.0 : truth.velocity.z() + gauss(rng_flow_, params_.optical_flow.vertical_noise);
  const Eigen::Vector2d horizontal = flow_velocity_ + fallback_bias_;
  readings_.velocity = Eigen::Vector3d(horizontal.x(), horizontal.y(), vz);

  // Altitude: barometer, sonar; the firmware's altitude is the sonar's, the barometer's out of sonar range.
  updateBarometer(truth, t, context.wind);
  updateSonar(truth, t);
  if (truth.on_ground) {
    readings_.altitude = 0.0;
  } else if (readings_.sonar_valid) {
    readings_.altitude = readings_.sonar;
  } else {
    readings_.altitude = readings_.baro_altitude + sonar_offset_;
  }

  // The firmware's wind estimate: the true horizontal wind, low-passed.
  const double tau = params_.wind_estimate.time_constant;
  const double alpha = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
  wind_estimate_ += alpha * (context.wind.velocity.head<2>() - wind_estimate_);

  writePacket(truth, t, context, out);
}

void SensorModel::writePacket(const DroneTruth& truth, double t, const SampleContext& context, NavdataPacket& out) {
  const SensorReadings& r = readings_;
  const Eigen::Vector3d v_wire = toNavdataAxes(r.velocity) * 1000.0;  // mm/s: vx, -vy, -vz

  // Demo (tag 0): the sensor fields only; ctrl_state, battery and num_frames are the firmware's.
  NavdataDemo& demo = out.demo;
  demo.phi = static_cast<float>(r.roll * kRadToMdeg);
  demo.theta = static_cast<float>(-r.pitch * kRadToMdeg);
  demo.psi = static_cast<float>(wrapAngle(-r.yaw) * kRadToMdeg);
  demo.altitude = clampToInt<std::int32_t>(r.altitude * 1000.0);
  demo.vx = static_cast<float>(v_wire.x());
  demo.vy = static_cast<float>(v_wire.y());
  demo.vz = static_cast<float>(v_wire.z());

  // Time (tag 1).
  out.time.time = navdataTime(t);

  // Raw measures (tag 2): accelerometer and gyro counts, battery voltage, raw sonar. The 110 deg/s gyro channel
  // is an AR.Drone 1 part (IDG-500) the AR.Drone 2's IMU-3000 does not have: left as it is.
  const Eigen::Vector3d accel_mg = toNavdataAxes(r.accel) * (1000.0 / kStandardGravity);
  const Eigen::Vector3d gyro_dps = toNavdataAxes(r.gyro) * kRadToDeg;
  for (int i = 0; i < 3; ++i) {
    const double counts = params_.accel.raw_neutral + accel_mg[i] * 1e-3 * params_.accel.lsb_per_g;
    out.raw_measures.raw_accs[i] = static_cast<std::uint16_t>(std::lround(std::clamp(counts, 0.0, 4095.0)));
    out.raw_measures.raw_gyros[i] = clampToInt<std::int16_t>(gyro_dps[i] * params_.gyro.lsb_per_deg_per_s);
  }
  const BatteryVoltageParams& bv = params_.battery;
  const double volts = bv.empty + (bv.full - bv.empty) * std::clamp(truth.battery_fraction, 0.0, 1.0);
  out.raw_measures.vbat_raw = static_cast<std::uint32_t>(std::lround(volts * 1000.0));
  out.raw_measures.alt_temp_raw = clampToInt<std::int32_t>(r.sonar * 1000.0);

  // Phys measures (tag 3).
  for (int i = 0; i < 3; ++i) {
    out.phys_measures.phys_accs[i] = static_cast<float>(accel_mg[i]);
    out.phys_measures.phys_gyros[i] = static_cast<float>(gyro_dps[i]);
  }

  // Euler angles from the accelerometers alone (tag 5): in flight the specific force is mostly along the thrust,
  // so these read near zero whatever the tilt, as on the real drone (Bristeau et al.: tilt from the gyros, the
  // accelerometers see the drag).
  const double fx = accel_mg.x(), fy = accel_mg.y(), fz = accel_mg.z();
  out.euler_angles.theta_a = static_cast<float>(std::atan2(fx, std::hypot(fy, fz)) * kRadToMdeg);
  out.euler_angles.phi_a = static_cast<float>(std::atan2(-fy, -fz) * kRadToMdeg);

  // References (tag 6): the attitude references, with the wire signs of theta and phi.
  out.references.ref_theta = clampToInt<std::int32_t>(-context.reference.pitch * kRadToMdeg);
  out.references.ref_phi = clampToInt<std::int32_t>(context.reference.roll * kRadToMdeg);

  // PWM (tag 9): PWM ~ rotor speed ~ sqrt(thrust), full scale 255. ASSUMPTION on the mapping.
  for (int i = 0; i < 4; ++i) {
    const auto pwm =
        static_cast<std::uint8_t>(std::lround(255.0 * std::sqrt(std::clamp(context.rotor_fraction[i], 0.0, 1.0))));
    out.pwm.motor[i] = pwm;
    out.pwm.sat_motor[i] = pwm;
  }

  // Altitude (tag 10): the firmware's altitude and vertical speed (> 0 up, ASSUMPTION on the sign), raw sonar.
  out.altitude.altitude_vision = clampToInt<std::int32_t>(r.altitude * 1000.0);
  out.altitude.altitude_vz = static_cast<float>(r.velocity.z() * 1000.0);
  out.altitude.altitude_raw = clampToInt<std::int32_t>(r.sonar * 1000.0);

  // Vision (tag 13): the last bottom-camera frame's capture state and velocity.
  out.vision.theta_capture = static_cast<float>(-vision_pitch_ * kRadToMdeg);
  out.vision.phi_capture = static_cast<float>(vision_roll_ * kRadToMdeg);
  out.vision.psi_capture = static_cast<float>(wrapAngle(-vision_yaw_) * kRadToMdeg);
  out.vision.altitude_capture = clampToInt<std::int32_t>(r.altitude * 1000.0);
  out.vision.time_capture = navdataTime(vision_time_);
  out.vision.body_v = {static_cast<float>(v_wire.x()), static_cast<float>(v_wire.y()), static_cast<float>(v_wire.z())};

  // Pressure (tag 21): compensated pressure and temperature. up/ut (uncompensated) need the navboard's BMP180
  // calibration words, which navdata does not carry: left as they are.
  out.pressure_raw.pression_meas = clampToInt<std::int32_t>(r.pressure);
  out.pressure_raw.temperature_meas = clampToInt<std::int32_t>(params_.barometer.temperature * 10.0);

  // Magnetometer (tag 22): raw counts and mG in the navdata axes; headings in compass degrees (clockwise from
  // north), unwrapped. The gyro heading is navdata yaw as a compass heading; no fusion is modelled (fusion =
  // gyro heading, ASSUMPTION).
  const MagnetometerParams& mp = params_.magnetometer;
  const Eigen::Vector3d m_wire = toNavdataAxes(r.magnetic);
  out.magneto.mx = clampToInt<std::int16_t>(m_wire.x() * mp.lsb_per_mg);
  out.magneto.my = clampToInt<std::int16_t>(m_wire.y() * mp.lsb_per_mg);
  out.magneto.mz = clampToInt<std::int16_t>(m_wire.z() * mp.lsb_per_mg);
  for (int i = 0; i < 3; ++i) {
    out.magneto.magneto_raw[i] = static_cast<float>(m_wire[i]);
    out.magneto.magneto_rectified[i] = static_cast<float>(m_wire[i]);
    out.magneto.magneto_offset[i] = 0.0f;
  }
  // Tilt-compensate with the measured roll and pitch: the field in the heading frame; north's direction there
  // (counter-clockwise from the nose) is the drone's compass heading (clockwise from north).
  const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(r.pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(r.roll, Eigen::Vector3d::UnitX())).toRotationMatrix();
  const Eigen::Vector3d horizontal = tilt * r.magnetic;
  const double heading = std::atan2(horizontal.y(), horizontal.x());
  const double gyro_heading = -r.yaw;
  if (!heading_started_) {
    heading_unwrapped_ = wrapAngle(heading);
    heading_gyro_unwrapped_ = wrapAngle(gyro_heading);
    heading_started_ = true;
  } else {
    heading_unwrapped_ = unwrapNear(heading, heading_unwrapped_);
    heading_gyro_unwrapped_ = unwrapNear(gyro_heading, heading_gyro_unwrapped_);
  }
  out.magneto.heading_unwrapped = static_cast<float>(heading_unwrapped_ * kRadToDeg);
  out.magneto.heading_gyro_unwrapped = static_cast<float>(heading_gyro_unwrapped_ * kRadToDeg);
  out.magneto.heading_fusion_unwrapped = static_cast<float>(heading_gyro_unwrapped_ * kRadToDeg);
  out.magneto.magneto_calibration_ok = 1;
  out.magneto.magneto_radius = static_cast<float>(r.magnetic.norm());

  // Wind (tag 23): speed and the direction it blows towards, as an angle in the North-East frame
  // (atan2(east, north)). ASSUMPTION on the angle convention.
  const Eigen::Vector2d north(std::cos(mp.x_axis_bearing), std::sin(mp.x_axis_bearing));
  const Eigen::Vector2d east(std::sin(mp.x_axis_bearing), -std::cos(mp.x_axis_bearing));
  out.wind_speed.wind_speed = static_cast<float>(wind_estimate_.norm());
  out.wind_speed.wind_angle = static_cast<float>(std::atan2(wind_estimate_.dot(east), wind_estimate_.dot(north)));

  // Barometric altitude filter (tag 24): ground reference (Pa), altitude (m) and its rate (m/s) above it
  // (ASSUMPTION on the units, undocumented in the SDK), and whether the sonar is rejected (no echo).
  out.kalman_pressure.offset_pressure = static_cast<float>(ground_pressure_ref_);
  out.kalman_pressure.est_z = static_cast<float>(r.baro_altitude);
  out.kalman_pressure.est_zdot = static_cast<float>(baro_vertical_speed_);
  out.kalman_pressure.flag_rejet_us = r.sonar_valid ? 0 : 1;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
