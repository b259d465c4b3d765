/**
 * @file sensors.h
 * @brief The simulated AR.Drone 2.0's sensors and the firmware's own estimates, with error models anchored on
 * AR.Drone 2.0 figures, written into navdata option fields in wire units and signs.
 *
 * Every parameter below names the figure it comes from with the source key of docs/drone-figures.md (e.g.
 * [TUD]), or is labelled ASSUMPTION with what it is anchored on. The values were fixed from those figures before
 * the estimator was tuned and must not be changed to make it look better; docs/simulator-physics.md tabulates them.
 *
 * ## Wire signs (derived; checked by test_sim_sensors)
 *
 * The navdata body frame is x forward, y right, z down (the SDK's; ardrone_autonomy flips y and z to get a ROS
 * frame: rotX = phi, rotY = -theta, rotZ = -psi, vy = -vy, vz = -vz, ay = -ay, az = -az). With REP 103 roll,
 * pitch, yaw (sim_types.h) and REP 103 velocities:
 *
 * | field | wire value | example |
 * |---|---|---|
 * | demo.phi | +roll, mdeg | right side down: phi > 0 |
 * | demo.theta | -pitch, mdeg | nose down (pitch > 0, flying forward): theta < 0 |
 * | demo.psi | -yaw (+ offset, drift), mdeg, wrapped to +-180000 | turning clockwise: psi increases |
 * | demo.vx, vy, vz | +v_x, -v_y, -v_z of the heading-frame velocity, mm/s | forward vx > 0, left vy < 0, up vz < 0 |
 * | demo.altitude | + height above what is below, mm | |
 * | phys_accs | (+f_x, -f_y, -f_z) of the body specific force, mg | resting level: (0, 0, -1000) |
 * | phys_gyros | (+w_x, -w_y, -w_z) of the body angular velocity, deg/s | turning clockwise: gz > 0 |
 * | magneto_raw | (+m_x, -m_y, -m_z) of the body magnetic field, mG | |
 * | euler_angles theta_a, phi_a | as demo theta, phi (from the accelerometers alone) | |
 *
 * "Heading frame": the horizontal frame turned by the yaw (method.md §4: body velocities are the world
 * velocities rotated by -yaw), x forward, y left in REP 103 terms; the drone's vertical speed is along world z.
 *
 * ## Timing
 *
 * Call sample() every simulator tick (<= 5 ms, whatever the navdata mode: the firmware's estimate is needed by
 * the flight control each tick, and the drag model and the yaw integrate between calls). Each sensor refreshes
 * at its own rate and is held in between: optical flow 60 Hz, sonar 25 Hz, barometer 25 Hz, the rest every
 * call. White-noise figures are per sample at the 200 Hz navdata rate.
 */
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <random>

#include <Eigen/Core>

#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/sim/physics.h"
#include "ardrone_nav/core/sim/sim_types.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/// Texture quality (0 featureless .. 1 richly textured) of the surface below (x, y) at or under z_from, as the
/// bottom camera sees it (World::textureQualityBelow).
using TextureQualityFn = std::function<double(double x, double y, double z_from)>;

/// Bottom-camera optical-flow velocity (drone-figures §2.3: no published error figures; the model is that
/// section's suggestion, so its magnitudes are ASSUMPTIONS anchored there).
struct OpticalFlowParams {
  double rate_hz = 60.0;  ///< Hz, bottom camera 320x240 at 60 fps [SEED], [REV-b]; held to the navdata rate
  /// 1, standard deviation of the per-flight scale error s (v_meas = (1+s) v + b + n), per axis. §2.3
  /// suggestion "3-5 %": 4 %. ASSUMPTION.
  double scale_sigma = 0.04;
  double bias_sigma = 0.03;           ///< m/s, stationary sigma of the Gauss-Markov bias b. §2.3. ASSUMPTION.
  double bias_time_constant = 30.0;   ///< s, correlation time of b. §2.3 suggestion. ASSUMPTION.
  double noise_base = 0.02;           ///< m/s, white noise n at rest: sigma = base + per_speed |v|. §2.3. ASSUMPTION.
  double noise_per_speed = 0.05;      ///< (m/s)/(m/s), growth of n with the horizontal speed. §2.3. ASSUMPTION.
  /**
   * m: the noise figures hold up to this height and grow in proportion above it (the flow measures v / h, so a
   * fixed pixel error is a velocity error ~ h). ASSUMPTION (no figure vs height, drone-figures §6.1).
   */
  double reference_height = 1.0;
  /// Below this texture quality the vision is lost and the firmware falls back on its drag model; above it the
  /// noise scales by 1 / quality. ASSUMPTION ("precision highly depends on ... structure on the ground" [IS-e5]).
  double quality_threshold = 0.2;
  /// 1/s, the firmware's drag-model coefficient in the fallback (v' = g tan(tilt) - c v): tum's fitted c1 for
  /// the real drone [TA]. ASSUMPTION that Parrot's model has this value.
  double fallback_drag = 0.58;
  /// m/s/sqrt(s), random-walk growth of the fallback's bias (the model's unmodelled terms). ASSUMPTION: after
  /// 10 s without vision its sigma is 0.16 m/s, five times the vision bias.
  double fallback_bias_walk = 0.05;
  /// m/s, white noise of the firmware's vertical speed (sonar/barometer/accelerometer fusion). ASSUMPTION.
  double vertical_noise = 0.03;
};

/// Ultrasonic altimeter (drone-figures §2.4).
struct SonarParams {
  double rate_hz = 25.0;      ///< Hz, pic:ultrasound_freq 8 = 25 Hz [SDK]; altd changes every ~8 packets [TA]
  double min_range = 0.24;    ///< m, AR.Drone 1 empirical range 0.24-4.23 m [BLOG1a]; closer reads this value
  double max_range = 4.23;    ///< m, same source; Parrot's "up to 6 m" is [U]. Beyond: no echo (invalid)
  double noise_sigma = 0.01;  ///< m, white noise per reading. ASSUMPTION (no AR.Drone figure; 1 cm)
  /// rad, half-angle of the beam, nearest return inside it: the 40 degree cone of tum_simulator/hector [TS], [HQ]
  double beam_half_angle = 0.3491;
  int beam_rings = 3;  ///< rings of 8 rays sampling the cone (plus the axis) for the nearest return
};

/// Navdata roll and pitch (the firmware's attitude estimate). No AR.Drone accuracy figure (drone-figures §2.1:
/// ardrone_autonomy's covariances are placeholders).
struct AttitudeParams {
  /// rad, white noise per sample: 0.1 degree. ASSUMPTION (a filtered estimate; well above the integrated gyro
  /// noise of 0.039 deg/s [TUD], below tum's filter variance 1 deg^2 [TA], which is a tuning value).
  double noise_sigma = 1.745e-3;
  /// rad, per-flight bias per axis: 0.5 degree, the flat-trim error of a floor that is not quite level.
  /// ASSUMPTION. A flat trim (flatTrim()) redraws it with trim_residual_sigma.
  double bias_sigma = 8.727e-3;
  double trim_residual_sigma = 1.745e-3;  ///< rad, bias left after AT*FTRIM on a level floor: 0.1 deg. ASSUMPTION.
};

/// Navdata yaw: the integrated z gyro plus an arbitrary offset (drone-figures §2.5).
struct YawParams {
  /// rad, the initial yaw offset is uniform in [-offset_range, offset_range): navdata yaw has an arbitrary
  /// origin (method.md §4, [TA] uses yaw only as differences). ASSUMPTION on the distribution.
  double offset_range = 3.14159265358979;
};

/// Gyroscopes, InvenSense IMU-3000 (±2000 deg/s) per the teardown [BLOG1b] (drone-figures §2.2).
struct GyroParams {
  /// rad/s, white noise per 200 Hz sample: 6.7e-4 rad/s measured on an AR.Drone 2 [TUD] (x axis; all axes).
  double noise_sigma = 6.7e-4;
  /**
   * rad/s, per-flight residual bias per axis after the firmware's offset calibration. The z bias is what makes
   * navdata yaw drift: 1 deg/min = 2.909e-4 rad/s, inside the 0.5-2 deg/min of drone-figures §2.5 (a gap:
   * ASSUMPTION).
   */
  double bias_sigma = 2.909e-4;
  /// rad/s/sqrt(s), random walk of that bias: its sigma grows by 1 deg/min over 10 min. ASSUMPTION.
  double bias_walk = 1.19e-5;
  /// LSB per deg/s of raw_gyros: 1 / 1.059e-3 rad/s per count = 16.48, an AR.Drone 2 config.ini (drone-figures
  /// §2.2: one drone's factory gyros_gains), matching a ±2000 deg/s part.
  double lsb_per_deg_per_s = 16.48;
};

/// Accelerometers, Bosch BMA150 per the teardown [BLOG1b] (drone-figures §2.2).
struct AccelParams {
  /// mg, white noise per 200 Hz sample: BMA150 ~0.5 mg/sqrt(Hz) over the 100 Hz Nyquist band = 5 mg. Datasheet
  /// figure recalled, not re-read ([U], drone-figures §6.6).
  double noise_sigma = 5.0;
  /// mg, extra white noise while the motors turn (propeller vibration). ASSUMPTION anchored on the 0.35 m/s^2
  /// (36 mg) IMU noise of tum_simulator / hector [TS], [HQ] (simulator choices, not AR.Drone measurements).
  double vibration_sigma = 35.0;
  /// mg, per-flight residual bias per axis after the factory calibration. ASSUMPTION: a third of the BMA150's
  /// +-60 mg zero-g offset [U].
  double bias_sigma = 20.0;
  double lsb_per_g = 512.0;   ///< raw_accs scale, 512 LSB/g [PPZ-I]
  double raw_neutral = 2048;  ///< raw_accs at 0 g (12-bit) [PPZ-I]
};

/// Magnetometer (AKM 3-axis, AK8975 class [BLOG1b], [U]); no noise figure (drone-figures §6.2).
struct MagnetometerParams {
  /// mG, Earth field magnitude: 480 mG (48 uT, central Europe). ASSUMPTION (the world has no location).
  double field_strength = 480.0;
  double inclination = 1.117;  ///< rad, dip below horizontal: 64 deg (central Europe). ASSUMPTION.
  /// rad, compass bearing of the world x axis (clockwise from magnetic north). ASSUMPTION: 0, x points north.
  double x_axis_bearing = 0.0;
  double noise_sigma = 5.0;  ///< mG per sample. ASSUMPTION: ~1.5 LSB of an AK8975's 3 mG (0.3 uT) [U].
  double lsb_per_mg = 1.0 / 3.0;  ///< mx, my, mz raw counts per mG: AK8975 0.3 uT/LSB [U]
};

/// Barometer, Bosch BMP180 [PPZ-N] (drone-figures §2.4).
struct BarometerParams {
  double rate_hz = 25.0;  ///< Hz. ASSUMPTION (BMP180 conversions of 4.5-25.5 ms allow 40-200 Hz; no AR.Drone figure)
  /// Pa, white noise per reading: 0.06 hPa RMS, ~0.5 m (BMP180 ultra-low-power mode; drone-figures §2.4) [C].
  double noise_sigma = 6.0;
  /// Pa, per-power-up offset: absolute accuracy +-1 hPa read as 2 sigma (drone-figures §2.4). ASSUMPTION on 2 sigma.
  double offset_sigma = 50.0;
  double ground_pressure = 101325.0;  ///< Pa at the world's z = 0. ASSUMPTION (sea level, ISA)
  double temperature = 20.0;          ///< degC of the air and sensor. ASSUMPTION (indoors)
  /**
   * 1, fraction of the dynamic pressure 1/2 rho |v_air|^2 that lowers the static reading: the AR.Drone 2's
   * baro "over-reads at high tilt and speed" [IS-765] (qualitative). ASSUMPTION: the full dynamic pressure
   * (0.65 m of false climb at 3.6 m/s).
   */
  double dynamic_pressure_factor = 1.0;
  double air_density = 1.2;  ///< kg/m^3, as PhysicsParams::air_density. ASSUMPTION
  /// s, time constant with which the firmware's barometric altitude (kalman_pressure est_z; a complementary
  /// filter on its vertical speed) follows the barometer. ASSUMPTION.
  double filter_time_constant = 1.0;
};

/// The drone's clock, as carried by the time option (11 bits s, 21 bits us) [SDK].
struct ClockParams {
  /// s, drone time at simulated time 0: the drone booted before the simulation. ASSUMPTION.
  double offset = 20.0;
  /// parts per million the drone's crystal runs fast (negative: slow). ASSUMPTION: a +-20 ppm crystal class.
  double drift_ppm = 20.0;
};

/// Battery voltage for raw_measures.vbat_raw, linear in the charge fraction. ASSUMPTION on the linear shape.
struct BatteryVoltageParams {
  double full = 12.4;   ///< V at full charge, paparazzi's "full" [PPZ-A]
  double empty = 9.0;   ///< V at zero charge, Parrot's vbat_min 9000 mV [CAT] (20 % charge is then 9.68 V,
                        ///< paparazzi's "low" 9.7 V [PPZ-A])
};

/// The firmware's wind estimate (wind_speed option). No figure: the true wind at the drone, low-passed.
struct WindEstimateParams {
  double time_constant = 5.0;  ///< s, low-pass of the estimate. ASSUMPTION.
};

/// Every sensor's parameters and the seed of all their random draws.
struct SensorParams {
  OpticalFlowParams optical_flow;
  SonarParams sonar;
  AttitudeParams attitude;
  YawParams yaw;
  GyroParams gyro;
  AccelParams accel;
  MagnetometerParams magnetometer;
  BarometerParams barometer;
  ClockParams clock;
  BatteryVoltageParams battery;
  WindEstimateParams wind_estimate;
  std::uint64_t seed = 1;  ///< every random draw is a deterministic function of the seed and the call sequence

  /// Every noise, bias, scale error, offset and clock error zero (ranges, rates and the sonar beam kept).
  static SensorParams perfect();
};

/// Extra inputs for the fields that are not sensors (wind estimate, references, motor PWM).
struct SampleContext {
  WindSample wind;              ///< air at the drone: barometer's dynamic pressure, wind_speed option
  ControlReference reference;   ///< what the inner loops were asked: references option
  std::array<double, 4> rotor_fraction{};  ///< thrust / max thrust per rotor (RotorState order): pwm option
};

/// The SampleContext of a physics state: its rotors, the reference it was driven with, the wind.
SampleContext makeSampleContext(const DronePhysics& physics, const ControlReference& reference,
                                const WindSample& wind);

/// The sensors' and the firmware's estimates after the last sample(), in SI units and REP 103 signs.
struct SensorReadings {
  double time = 0.0;        ///< s, simulated time of the sample
  double drone_time = 0.0;  ///< s, the drone clock (before the 11-bit wrap)
  double roll = 0.0;        ///< rad, navdata roll (REP 103)
  double pitch = 0.0;       ///< rad, navdata pitch (REP 103)
  double yaw = 0.0;         ///< rad, navdata yaw (REP 103), unwrapped, with offset and drift
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s, heading-frame x, y and vertical z (REP 103)
  bool vision_valid = true;   ///< the bottom camera tracks (else velocity is the drag model's)
  double texture_quality = 1.0;  ///< quality of the ground under the drone at the last vision frame
  double altitude = 0.0;      ///< m, the firmware's altitude (demo altitude): sonar, barometer when out of range
  double sonar = 0.0;         ///< m, last sonar reading (held; the last valid one when out of range)
  bool sonar_valid = true;    ///< the last sonar reading had an echo within max_range
  double baro_altitude = 0.0; ///< m, the firmware's filtered barometric altitude above its ground reference
  double pressure = 0.0;      ///< Pa, last barometer reading
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();     ///< m/s^2, measured specific force, body (REP 103)
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();      ///< rad/s, measured angular velocity, body (REP 103)
  Eigen::Vector3d magnetic = Eigen::Vector3d::Zero();  ///< mG, measured field, body (REP 103)
};

/**
 * @brief The AR.Drone 2.0's sensors with their error models, and the navdata fields they fill.
 *
 * Per-flight errors (scale, biases, yaw offset, barometer offset) are drawn at construction and by reset().
 * Deterministic: one std::mt19937_64 stream per sensor, seeded from SensorParams::seed, so that the statistics
 * of one sensor do not change when another is sampled differently.
 */
class SensorModel {
 public:
  explicit SensorModel(const SensorParams& params = SensorParams{});

  /**
   * @brief Samples the sensors at simulated time t (non-decreasing) and writes the sensor fields of `out`:
   * demo (theta, phi, psi, altitude, vx, vy, vz), time, raw_measures, phys_measures, euler_angles, altitude,
   * vision (capture angles, altitude, time, body_v), pressure_raw, magneto, kalman_pressure, wind_speed,
   * references and pwm (from the context). The firmware writes the header, state bits, ctrl_state,
   * vbat_flying_percentage and the option mask. Fields the SDK leaves undocumented are left as they are.
   */
  void sample(const DroneTruth& truth, double t, const SampleContext& context, NavdataPacket& out);
  /// sample() with a default context (still air, no references, motors idle in the pwm option).
  void sample(const DroneTruth& truth, double t, NavdataPacket& out) { sample(truth, t, SampleContext{}, out); }

  /// The estimates after the last sample().
  const SensorReadings& readings() const { return readings_; }
  /// What the firmware's flight control holds itself with: measured heading-frame velocity and altitude.
  FlightFeedback feedback() const;

  /// The surface the sonar sees and the optical flow runs over (default: flatFloor()).
  void setSurfaceHeight(SurfaceHeightFn surface) { surface_ = std::move(surface); }
  /// Texture quality under the drone (default: 1 everywhere).
  void setTextureQuality(TextureQualityFn quality) { quality_ = std::move(quality); }

  /// AT*FTRIM on the ground: the roll/pitch bias becomes the trim residual (redrawn).
  void flatTrim();
  /// New flight: redraws every per-flight error from `seed` and forgets the held readings.
  void reset(std::uint64_t seed);

  /// The drone clock at simulated time t: offset + (1 + drift) t, in seconds.
  double droneClock(double t) const;
  /// The time option's word for simulated time t (units.h navdataTimeFromSeconds of droneClock(t)).
  std::uint32_t navdataTime(double t) const;

  /// Per-flight errors, for tests and for the ground-truth logs.
  double flowScaleError(int axis) const { return flow_scale_[axis]; }
  double yawOffset() const { return yaw_offset_; }
  const Eigen::Vector3d& gyroBias() const { return gyro_bias_; }
  const Eigen::Vector2d& attitudeBias() const { return attitude_bias_; }
  double barometerOffset() const { return baro_offset_; }

  const SensorParams& params() const { return params_; }

  /// One sensor's random stream: an engine and its standard normal distribution (which keeps its spare draw).
  struct RandomStream {
    std::mt19937_64 engine;
    std::normal_distribution<double> normal{0.0, 1.0};
    /// Seeds stream number `stream` of `seed` (splitmix64-mixed, so neighbouring seeds and streams decorrelate).
    void seed(std::uint64_t seed, std::uint64_t stream);
  };

 private:
  /// The sonar's nearest return (m) from `truth`, or a negative value when nothing is within the beam.
  double sonarRange(const DroneTruth& truth) const;
  void updateVision(const DroneTruth& truth, double t);
  void updateFallback(double dt);
  void updateSonar(const DroneTruth& truth, double t);
  void updateBarometer(const DroneTruth& truth, double t, const WindSample& wind);
  void writePacket(const DroneTruth& truth, double t, const SampleContext& context, NavdataPacket& out);

  SensorParams params_;
  SurfaceHeightFn surface_;
  TextureQualityFn quality_;

  // One stream per sensor (see the class comment).
  RandomStream rng_flow_, rng_sonar_, rng_attitude_, rng_gyro_, rng_accel_, rng_magneto_, rng_baro_, rng_flight_;

  // Per-flight errors.
  Eigen::Vector2d flow_scale_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d attitude_bias_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();  // mg, navdata axes
  double yaw_offset_ = 0.0;
  double baro_offset_ = 0.0;

  // State between samples.
  bool started_ = false;
  double last_t_ = 0.0;
  double yaw_error_ = 0.0;  // rad: integrated gyro z bias and noise
  Eigen::Vector2d flow_bias_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d flow_velocity_ = Eigen::Vector2d::Zero();  // last vision (or fallback) measurement
  Eigen::Vector2d fallback_bias_ = Eigen::Vector2d::Zero();
  std::int64_t vision_tick_ = -1;
  double vision_time_ = 0.0;
  DroneTruth vision_truth_;  // state at the last vision frame (capture fields)
  double vision_yaw_ = 0.0, vision_roll_ = 0.0, vision_pitch_ = 0.0;
  std::int64_t sonar_tick_ = -1;
  double sonar_offset_ = 0.0;  // m: altitude minus barometric altitude at the last valid sonar reading
  std::int64_t baro_tick_ = -1;
  double ground_pressure_ref_ = 0.0;  // Pa: the firmware's pressure reference, taken on the ground
  bool baro_initialised_ = false;
  double baro_vertical_speed_ = 0.0;
  double heading_unwrapped_ = 0.0, heading_gyro_unwrapped_ = 0.0;
  bool heading_started_ = false;
  Eigen::Vector2d wind_estimate_ = Eigen::Vector2d::Zero();
  SensorReadings readings_;
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
