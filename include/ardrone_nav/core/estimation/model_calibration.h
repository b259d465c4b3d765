/**
 * @file model_calibration.h
 * @brief Fits the prediction model's constants c1..c8 (filter_model.h, method.md §6) to a recorded flight
 * (navdata and the commands sent), as a user calibrates a real drone from a bag, and scores a set of constants
 * by how well the model predicts the recorded motion over short open-loop horizons. ROS-free; the
 * calibrate_model tool reads the bag (docs/calibration.md).
 *
 * ## What is fitted
 *
 * Each pair of constants is one first-order response of filter_model.h, linear in two unknowns (a gain A and a
 * rate B), in REP 103 signs, with u the command acting at t (sent at t - control delay):
 * @code
 *   horizontal (c1, c2):  d v/dt     = A r - B v      v = world velocity (x and y rows), r = (R13, R23) of the
 *                                                      measured roll, pitch, yaw;            A = c1 c2, B = c1
 *   attitude   (c3, c4):  d roll/dt  = A s - B roll   s = -clamp(u.linear_y);
 *                         d pitch/dt = A s - B pitch  s = +clamp(u.linear_x);    A = c3 c4 (deg->rad), B = c3
 *   yaw        (c5, c6):  d r/dt     = A u.angular_z - B r      r = yaw rate;    A = c5 c6 (deg->rad), B = c5
 *   vertical   (c7, c8):  d vz/dt    = A g - B vz     g = u.linear_z (x descent_factor when < 0); A = c7 c8, B = c7
 * @endcode
 * clamp and descent_factor are CalibrationOptions::base's (they are choices, not fitted).
 *
 * ## How (and why this way)
 *
 * Navdata is noisy and partly held (the sonar refreshes at 25 Hz, navdata comes at 200 Hz), and the yaw rate and
 * the climb rate are not measured at all on a real drone (navdata vz is unreliable): differentiating sample by
 * sample would drown the fit in noise, or need second differences. So no derivative of the data is taken:
 *
 * 1. Every signal is resampled on a uniform grid (grid_step): navdata interpolated linearly, the sonar between
 *    its readings (where the held value changes, not the held staircase, which lags by half a reading period),
 *    the commands integrated exactly over each grid cell (a switch keeps its position inside the cell).
 * 2. Every signal of an equation, commands included, passes through the same linear smoothing filter (two moving
 *    averages of smoothing_width, a triangle kernel; vertical_smoothing_width for the sonar's vertical pair). A
 *    linear time-invariant filter commutes with a linear equation, so the smoothed signals obey it exactly.
 * 3. First-order responses (horizontal, attitude) are integrated over a window [t0, t1]:
 * @code
 *   y(t1) - y(t0) = A * integral(s) - B * integral(y)
 * @endcode
 *    the only difference is over a whole window, where the response has grown well above the noise, and the
 *    regressors are integrals, which average it.
 * 4. Second-order responses (the yaw rate from yaw, the climb rate from the altitude) are multiplied by a hat
 *    test function (zero at both ends of the window) and integrated by parts twice ("modulating functions"):
 * @code
 *   p(a) - 2 p(m) + p(b) = A [SS(a) - 2 SS(m) + SS(b)] - B [P(a) - 2 P(m) + P(b)]
 * @endcode
 *    (P the integral of p, SS the double integral of s, m the window's middle): no rate, no initial condition.
 *    The climb-rate window is long (1.5 s): the regressor's sonar noise grows as sqrt(window) and its signal as
 *    window^2, and with the two regressors strongly correlated (the climb rate follows the command) a short
 *    window biases the rate low (errors in variables: -6 % at 0.5 s, -1 % at 1.5 s with 1 cm sonar noise).
 * 5. (A, B) minimise the squared residuals over every valid window (a 2x2 least-squares problem per pair).
 *
 * Windows cross no gap, no take-off or landing, no sonar or yaw jump; the horizontal pair skips windows where the
 * bottom camera had no vision (the firmware's velocity is then its own drag model, which would be fitted instead
 * of the drone); the attitude pair skips windows in which the firmware hovered (no command or an all-zero one:
 * the firmware's position hold sets the tilt there, the model's target is zero).
 *
 * A pair is refused, with a message saying what to fly, when its command (or, for the horizontal pair, the tilt)
 * was large enough for less than min_excited_time, when its two regressors are too correlated to separate A
 * from B (a command that never changed), or when the fitted constants are outside ModelConstants' ranges.
 *
 * The control delay (how long after it is sent a command acts) can be searched over [delay_min, delay_max]: the
 * delay at which the excited command-driven pairs fit best together wins (maximum likelihood with each pair's own
 * residual variance: the sum of n log RMS, n the pair's independent windows), refined between the grid delays by
 * the vertex of a parabola.
 */
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "ardrone_nav/core/estimation/filter_model.h"
#include "ardrone_nav/core/estimation/state_estimator.h"

namespace ardrone_nav {
namespace core {
namespace estimation {

/// One recorded navdata packet.
struct RecordedNavdata {
  NavdataMeasurement m;  ///< SI units, REP 103 (units.h conversions); m.velocity_from_vision is used
  /// The drone flew under PCMD control (navdata state flying, hovering or go-to-fix-point): samples on the
  /// ground, in the take-off and the landing are not the model's and are left out.
  bool flying = true;
};

/// A recorded flight: navdata and the commands sent, each on the same clock (s).
struct FlightRecording {
  std::vector<RecordedNavdata> navdata;  ///< any order (sorted by stamp before use)
  std::vector<CommandSample> commands;   ///< stamp = when it was sent; any order
};

/// Where the vertical speed of the vertical pair and of the score comes from.
enum class VerticalSpeedSource {
  Altitude,   ///< the derivative of the (smoothed) sonar altitude: works on every firmware
  NavdataVz,  ///< navdata vz (real firmware often reports 0; the simulator reports it)
};

/// How a recording is turned into uniform, smoothed signals (shared by the fit and the score).
struct RecordingOptions {
  double grid_step = 0.005;        ///< s, resampling step (navdata's 200 Hz)
  double smoothing_width = 0.05;   ///< s, width of each of the two moving averages (a 0.1 s triangle)
  /// s, the same for the vertical pair (and the score's initial vertical speed) when the vertical speed comes
  /// from the altitude: the sonar's 25 Hz readings with their centimetre noise need a wider kernel.
  double vertical_smoothing_width = 0.15;
  /// s: a command acts until the next one or for this long, then the drone hovers (the driver's cmd_vel_timeout).
  double command_hold = 0.5;
  double max_navdata_gap = 0.08;   ///< s, a longer gap between packets splits the recording ([tum] 80 ms)
  double altitude_jump = 0.11;     ///< m between sonar readings: a floor edge splits the recording ([tum])
  double yaw_jump = 10.0 * kDegToRad;  ///< rad between packets: a firmware yaw jump splits the recording ([tum])
  VerticalSpeedSource vertical_source = VerticalSpeedSource::Altitude;

  /// Empty when valid, else every problem, one per line.
  std::string validate() const;
};

/// Options of calibrateModel().
struct CalibrationOptions {
  RecordingOptions recording;
  /// tilt_command_clamp and descent_factor are used as given; a refused pair keeps its constants from here.
  ModelConstants base;
  // Window lengths (s) of the integrated equations: about a time constant of each response.
  double window_horizontal = 1.0;
  double window_attitude = 0.25;
  double window_yaw = 0.25;
  double window_vertical = 1.5;
  double window_stride = 0.05;     ///< s between window starts (windows overlap)
  /// s, the control delay used when search_delay is false, and outside the search.
  double control_delay = 0.0;
  bool search_delay = true;
  double delay_min = 0.0, delay_max = 0.3, delay_step = 0.005;  ///< s, the searched delays
  /// |command| above this counts as excitation (tilt, yaw and gaz commands).
  double command_excitation = 0.05;
  /// rad, |R13|, |R23| above this counts as horizontal excitation (2 deg of tilt).
  double tilt_excitation = 2.0 * kDegToRad;
  /// s of excited grid samples a pair needs.
  double min_excited_time = 2.0;
  /// |correlation| of a pair's two regressors above this: A and B cannot be told apart.
  double max_regressor_correlation = 0.995;

  std::string validate() const;
};

/// The four pairs of constants.
enum class ModelPair : int { Horizontal = 0, Attitude = 1, Yaw = 2, Vertical = 3 };
constexpr int kModelPairCount = 4;
/// "horizontal (c1, c2)", ...
const char* modelPairName(ModelPair pair);

/// The fit of one pair.
struct PairFit {
  bool fitted = false;
  std::string problem;        ///< why it was refused (empty when fitted)
  double rate = 0.0;          ///< c1, c3, c5 or c7 (1/s)
  double gain = 0.0;          ///< c2 (m/s), c4 (deg), c6 (deg/s) or c8 (m/s)
  std::size_t windows = 0;    ///< windows in the least-squares problem
  std::size_t excited_samples = 0;  ///< grid samples with enough excitation
  double excited_time = 0.0;  ///< s, excited_samples * grid_step
  /// RMS of the window residuals, in the unit of the equation's left-hand side (residual_unit): the change of
  /// the velocity (m/s, horizontal; vertical with navdata vz) or of the tilt (rad) over a window, the second
  /// difference of the yaw (rad) or of the altitude (m) over a hat window.
  double residual_rms = 0.0;
  const char* residual_unit = "";
  /// Residual sum of squares over the sum of squares of the responses' changes (1 - R^2; 0: perfect).
  double relative_residual = 0.0;
  double regressor_correlation = 0.0;
};

/// The outcome of calibrateModel().
struct CalibrationResult {
  /// A problem with the whole recording (no navdata, nothing flown, too short): nothing was fitted.
  std::string error;
  ModelConstants constants;  ///< the fitted pairs' constants, base's for the others
  std::array<PairFit, kModelPairCount> pairs;
  double control_delay = 0.0;  ///< s, the delay used (the searched optimum when search_delay)
  double flight_time = 0.0;    ///< s of usable flight (in segments long enough for the windows)
  std::size_t segments = 0;    ///< continuous pieces of usable flight
  std::size_t navdata_used = 0;
  std::size_t commands = 0;

  const PairFit& pair(ModelPair p) const { return pairs[static_cast<int>(p)]; }
  /// Every pair fitted.
  bool ok() const;
  /// Every refused pair's problem (and the recording's error), one per line.
  std::string problems() const;
};

/// Fits c1..c8 (see the file comment).
CalibrationResult calibrateModel(const FlightRecording& recording, const CalibrationOptions& options = {});

/// Options of scorePrediction().
struct PredictionScoreOptions {
  RecordingOptions recording;
  double horizon = 0.75;         ///< s of each open-loop prediction
  double start_interval = 0.25;  ///< s between prediction starts
  double control_delay = 0.0;    ///< s, commands act this long after they were sent
  double max_step = 0.01;        ///< s, longest model step (the filter's)
  /// Also score horizons during which the firmware hovered (no command, or an all-zero one): its position hold
  /// sets the tilt there, which no constants of the model can predict (its target is zero), so by default they
  /// are skipped and counted.
  bool include_hover = false;
  // The size of an error that matters, per channel: each channel's RMS error is divided by its scale.
  double attitude_scale = 1.0 * kDegToRad;  ///< rad, roll and pitch
  double yaw_scale = 1.0 * kDegToRad;       ///< rad
  double velocity_scale = 0.1;              ///< m/s, horizontal
  double position_scale = 0.05;             ///< m, horizontal
  double altitude_scale = 0.05;             ///< m

  std::string validate() const;
};

/// How well a set of constants predicts a recording.
struct PredictionScore {
  std::string error;          ///< nothing to score (no usable flight long enough for one horizon)
  std::size_t horizons = 0;   ///< open-loop predictions made
  std::size_t hover_skipped = 0;  ///< starts skipped because the firmware hovered within the horizon
  // RMS errors over every step of every horizon, against the recorded (interpolated, unsmoothed) navdata.
  double attitude_rms = 0.0;  ///< rad, roll and pitch
  double yaw_rms = 0.0;       ///< rad
  double velocity_rms = 0.0;  ///< m/s, world horizontal, per axis
  double position_rms = 0.0;  ///< m, horizontal per axis, against the integrated recorded velocity
  double altitude_rms = 0.0;  ///< m, against the sonar altitude
  /// The mean over the five channels of RMS / scale: lower is better; the ratio of two scores compares them.
  double score = 0.0;
};

/**
 * @brief Scores `constants` on `recording`: from every start (every start_interval of usable flight whose next
 * `horizon` seconds are usable too and, unless include_hover, under command), the state is taken from the
 * recording (smoothed roll, pitch, yaw, yaw rate, world velocity, vertical speed, altitude; position 0),
 * predicted open-loop with the recorded commands by predictStep() in steps of at most max_step, and compared at
 * every grid step with the recording.
 */
PredictionScore scorePrediction(const FlightRecording& recording, const ModelConstants& constants,
                                const PredictionScoreOptions& options = {});

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
