/**
 * @file state_estimator.h
 * @brief The delay-compensating state estimator (docs/method.md §3-§6): one joint 10-state EKF with a
 * full covariance, fed by navdata, by the commands sent and by the visual tracker's poses, each fused at the time
 * it was taken, with the metric scale of the visual map estimated alongside. ROS-free; the StateEstimator
 * nodelet wires it to topics. Not thread-safe: the owner serialises calls (the nodelet holds one mutex).
 *
 * ## Time
 * Every input carries its stamp (s, the ROS clock of the driver and tracker). The delay parameters say how much
 * older than its stamp a measurement really is, and how much later than its stamp a command acts: effective
 * times are navdata stamp - navdata delay, visual stamp - video delay, command stamp + control delay. Because the
 * driver stamps navdata and video at the source, those delays are only what its stamps do not account for: the
 * constant one-way link delay that a one-way clock mapping folds into the offset (method.md §6). With
 * DelayOptions::adapt_from_round_trip the link's measured round trip supplies it (share of it for navdata and
 * video, the rest for commands) on top of the fixed parts.
 *
 * ## Buffers and replay
 * Navdata and visual poses are kept in one time-sorted buffer of events, each with the filter's state after it;
 * commands in their own sorted buffer. A measurement is fused at its effective time: the filter restarts from
 * the state after the last earlier event and re-processes everything after (re-prediction), so a measurement
 * that arrives late ends in the same estimate as if it had arrived on time. Events older than the buffer
 * (options.buffer_duration behind the newest) are rejected and counted. The prediction between events splits at
 * command changes and runs in steps of at most options.max_step.
 *
 * ## Outputs
 * estimate(): the filter at the newest event; predictAhead(now): that state predicted with the buffered commands
 * to now + control delay (when the next command acts; the autopilot's input); scale(), slamToWorld(); the
 * odometry-only path (navdata dead reckoning with the driver's deadReckonNavdata(), so that ardrone/odometry and
 * the estimator's odometry-only path integrate the same way); counters of everything rejected.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/estimation/filter_model.h"
#include "ardrone_nav/core/estimation/scale_estimator.h"
#include "ardrone_nav/core/estimation/slam_transform.h"

namespace ardrone_nav {
namespace core {
namespace estimation {

/// One navdata packet as the filter takes it: SI units, REP 103 signs (units.h conversions of ardrone_autonomy's
/// fields).
struct NavdataMeasurement {
  double stamp = 0.0;     ///< s, the driver's stamp (mapped drone clock)
  double roll = 0.0;      ///< rad
  double pitch = 0.0;     ///< rad
  double yaw = 0.0;       ///< rad, with the firmware's arbitrary offset
  double vx = 0.0;        ///< m/s, heading frame forward
  double vy = 0.0;        ///< m/s, heading frame left
  double vz = 0.0;        ///< m/s, up (unreliable on real firmware: used only with NoiseOptions::use_navdata_vz)
  double altitude = 0.0;  ///< m, sonar (0 on the ground)
  /// The bottom camera's velocity comes from vision (navdata vision_defined); false: the firmware's drag model,
  /// whose bias grows, so it is trusted less (NoiseOptions::navdata_velocity_fallback_factor).
  bool velocity_from_vision = true;
};

/// A command sent to the drone (cmd_vel, REP 103 terms).
struct CommandSample {
  double stamp = 0.0;  ///< s, when it was sent
  ControlInput u;
};

/// A camera pose from the visual tracker, SLAM frame, unscaled.
struct VisualPose {
  double stamp = 0.0;                                            ///< s, capture time of the image
  Eigen::Vector3d position = Eigen::Vector3d::Zero();            ///< camera optical origin, SLAM units
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< SLAM <- camera optical
};

/// The tracker's state (msg/TrackerState.msg values).
enum class TrackerStatus : std::uint8_t { Initializing = 0, Good = 1, Dodgy = 2, Lost = 3 };

/// Measurement noise (standard deviations). Defaults tuned on the simulator; [tum]'s values in docs/estimator.md.
struct NoiseOptions {
  double navdata_velocity = 0.1;                ///< m/s per packet
  double navdata_velocity_vision_factor = 2.0;  ///< sigma multiplier while vision positions are fused ([tum] sqrt(50))
  double navdata_velocity_fallback_factor = 5.0;  ///< sigma multiplier when the bottom camera has no vision
  bool use_navdata_vz = false;                  ///< fuse navdata vz (real firmware reports 0)
  double navdata_vz = 0.1;                      ///< m/s
  double navdata_attitude = 1.0 * kDegToRad;    ///< rad, roll and pitch ([tum] 1 deg)
  double navdata_yaw = 1.0 * kDegToRad;         ///< rad, without vision ([tum] 1 deg)
  double navdata_yaw_vision = 2.0 * kDegToRad;  ///< rad, with vision ([tum] 2 deg)
  double navdata_height = 0.1;                  ///< m per sonar reading, without vision ([tum] 0.1)
  double navdata_height_vision = 0.25;          ///< m, with vision ([tum] 0.25)
  double visual_xy = 0.05;                      ///< m ([tum] 0.2)
  double visual_z = 0.05;                       ///< m ([tum] 0.08)
  double visual_attitude = 3.0 * kDegToRad;     ///< rad, roll and pitch ([tum] 3 deg)
  double visual_yaw = 3.0 * kDegToRad;          ///< rad ([tum] 3 deg)
  ProcessNoise process;
};

/// Delays (s, each 0..1 s) beyond what the stamps account for.
struct DelayOptions {
  double navdata = 0.0;  ///< measurement time = stamp - this
  double video = 0.0;    ///< capture time = stamp - this
  double control = 0.02; ///< a command acts this long after its stamp (the driver's 10 ms period and the firmware)
  /// Add the measured round trip: round_trip_navdata_share of it to the navdata and video delays, the rest to
  /// the control delay (the two one-way legs of the link).
  bool adapt_from_round_trip = true;
  double round_trip_navdata_share = 0.5;
};

/// The delays in use (fixed parts plus the round-trip share).
struct DelaysInUse {
  double navdata = 0.0, video = 0.0, control = 0.0;
  double round_trip = -1.0;  ///< s, the round trip they were adapted from (-1: none)
};

/// Visual outlier rejection and the scale pairs.
struct VisualOptions {
  double gate_probability = 0.999;  ///< chi-square Mahalanobis gate on the visual innovation
  /// A pose whose roll or pitch differs more than this from the filter's is wrong ([tum]: 20 deg).
  double attitude_consistency = 20.0 * kDegToRad;
  int good_frames_before_fusion = 3;  ///< consecutive consistent poses before fusion starts ([tum] isGoodCount >= 3)
  double active_timeout = 0.5;        ///< s: vision is active while a position was fused this recently
  /// After this many consecutive gate rejections (a map that jumped) the SLAM->world transform is re-aligned to
  /// the filter (the scale kept), counted as a resync.
  int resync_after_rejections = 30;
  /// s without a fused visual position, the tracker LOST in between, after which the next one re-acquires: the
  /// navdata drift of the gap (which
  /// the filter's covariance understates, as it trusts the optical-flow velocity) is added to the position's
  /// covariance as the innovation itself, so that the tracker's pose after a loss and relocalisation is taken
  /// instead of being gated into a resync. Counted as visual_reacquisitions.
  double reacquire_gap = 1.0;
  /// m per SLAM unit before any scale pair; 0: unknown, visual positions are not fused until the first pair.
  double initial_scale = 0.0;
  /// Anchor the SLAM frame at the map's first keyframe (setMapOrigin): its yaw and place come from the filter's
  /// state at that keyframe's capture time (kept in a history of `anchor_history` s), where only the navdata drift
  /// before it is in the estimate, instead of the state when the first pose or scale arrives seconds later; and
  /// scale changes keep that origin fixed in the world (unless lockScaleFP chose another point).
  bool anchor_at_map_origin = true;
  double anchor_history = 300.0;
  /// m: with the map's origin known, a first scale from the climb since it (the first keyframe on the ground or
  /// low, the map made higher up): the sonar's height change over the map's, once it exceeds this. It places the
  /// map at once, seconds before the first scale pair; pairs refine it (0: off).
  double climb_scale_min_height = 0.3;
  /// Poses whose climb ratios' median is that first scale (fresh poses, one per image: 15 is 0.5 s).
  int climb_scale_poses = 15;
  /// Until the scale pairs give a scale, every later pose refines the climb's scale: the least-squares ratio of the
  /// sonar's height change since the origin to the map's over all poses so far, so that the longest vertical
  /// baseline counts most (the first 15 poses at 0.3 m are good to a few %, a hover at 1 m to ~1 %). Samples where
  /// the sonar and the filter disagree by more than climb_refine_max_disagreement (furniture below) are left out.
  bool climb_scale_refine = true;
  double climb_refine_max_disagreement = 0.15;  ///< m
  /// Poses the refinement remembers: every accepted pose first discounts the sums by (1 - 1/this), so that the
  /// ratio follows the map as it is now and not as it was in its first seconds, when the mapper still moves the
  /// young map's structure by up to 8 % (docs/autopilot.md, "The visual closed loop"). 300 poses are 10 s of
  /// images; 0: never forget (the sums over the whole flight).
  int climb_scale_memory = 300;
  /// Relative accuracy of the refined climb's scale, and the per-flight scale error of the bottom camera's velocity
  /// that every pair shares (which the pairs' own scatter cannot show: drone-figures.md, "a few %"; the simulator
  /// draws 4 % per axis). The scale in use is the inverse-variance mean of the climb's and the pairs', the pairs'
  /// variance being their published sigma squared plus this bias squared: one early pair does not overrule a climb
  /// of 1 m, and many pairs still cannot beat the sonar by more than the flow's bias allows. ASSUMPTIONS.
  double climb_scale_sigma = 0.015;
  double pair_scale_bias = 0.03;
  /// sigma of initial_scale relative to it, until pairs give the scale's own accuracy.
  double initial_scale_relative_sigma = 0.1;
  double pair_interval = 2.0;       ///< s, a scale pair spans this ([tum] 2 s)
  double pair_max_interval = 3.0;   ///< s, an interval not closed by then is dropped ([tum] 3 s)
  double pair_navdata_gap = 0.08;   ///< s, a navdata gap longer than this spoils a pair ([tum] 80 ms)
  double pair_altitude_jump = 0.12; ///< m, a sonar step larger than this drops the pair's vertical part ([tum])
  /// s after a pair's end at which it is completed (by the first visual pose that late): the sonar reading after
  /// the end has arrived by then (25 Hz), and completing at a pose's time, not at an arrival, keeps a late pose's
  /// outcome identical to an on-time one's.
  double pair_completion_delay = 0.1;
  ScaleEstimatorOptions scale;
};

/// Navdata handling.
struct NavdataOptions {
  double altitude_jump = 0.11;         ///< m between sonar readings without vision: a floor edge ([tum] 110 mm)
  double altitude_jump_vision = 0.15;  ///< m, with vision ([tum] 150 mm)
  double yaw_jump = 10.0 * kDegToRad;  ///< rad between packets ([tum] 10 deg)
  double altitude_refresh = 0.2;       ///< s: an unchanged (held) sonar value is fused at most this often
  double max_tilt = 60.0 * kDegToRad;  ///< rad, |roll|, |pitch| beyond this is rejected
  double max_velocity = 10.0;          ///< m/s, per axis
  double max_altitude = 10.0;          ///< m
};

/// Everything the estimator is configured with.
struct EstimatorOptions {
  ModelConstants model;
  NoiseOptions noise;
  DelayOptions delays;
  VisualOptions visual;
  NavdataOptions navdata;
  /// body <- camera optical frame (E_DC), metric.
  Eigen::Isometry3d body_from_camera = ardroneFrontCameraMount();
  double buffer_duration = 1.5;     ///< s of events kept for late measurements (must exceed the delays)
  double max_step = 0.01;           ///< s, longest prediction step (method.md §6: 10 ms)
  double command_timeout = 0.2;     ///< s: a command older than this no longer acts in the model ([tum] 200 ms)
  double max_prediction = 2.0;      ///< s, longest predictAhead() horizon beyond the estimate
  /// s: navdata this far ahead of the newest event (or older than the buffer) is a clock jump: rejected, unless
  /// clock_jump_confirmations packets in a row agree on the new clock (a rebooted drone, a restarted bag), which
  /// restarts the filter there. One garbage stamp can neither stall the filter nor make it integrate for hours.
  double max_time_jump = 5.0;
  int clock_jump_confirmations = 20;
  // Initial standard deviations.
  double initial_velocity_sigma = 0.5;          ///< m/s
  double initial_attitude_sigma = 5.0 * kDegToRad;  ///< rad
  double initial_yaw_rate_sigma = 0.2;          ///< rad/s
  /// Caps on the variance of each state (a long outage must not overflow): m^2, (m/s)^2, rad^2, (rad/s)^2.
  double max_position_variance = 1e6;
  double max_velocity_variance = 1e2;
  double max_angle_variance = 10.0;
  double max_yaw_rate_variance = 1e2;
  DeadReckoningOptions dead_reckoning;
  double dead_reckoning_history = 5.0;  ///< s of odometry kept for scale pairs and map->odom

  /// Empty when valid, else every problem, one per line, naming the field.
  std::string validate() const;
};

/// What was done with an input.
enum class InputResult {
  Accepted,          ///< buffered and fused (or, for commands, buffered)
  Invalid,           ///< non-finite or out of range
  TooOld,            ///< older than the buffer
  NotInitialized,    ///< a visual pose before any navdata
  NotTracking,       ///< a visual pose while the tracker is lost or initialising
  TimeJump,          ///< stamped far ahead of everything else (see EstimatorOptions::max_time_jump)
};

/// Counters of every input and of every reason one was not used (monotonic since construction).
struct EstimatorCounters {
  std::uint64_t navdata_received = 0;
  std::uint64_t navdata_fused = 0;
  std::uint64_t navdata_invalid = 0;        ///< non-finite or out of range, rejected
  std::uint64_t navdata_too_old = 0;        ///< older than the buffer, rejected
  std::uint64_t time_jumps = 0;             ///< inputs stamped more than max_time_jump ahead, rejected
  std::uint64_t clock_resets = 0;           ///< confirmed clock jumps: the filter restarted on the new clock
  std::uint64_t commands_received = 0;
  std::uint64_t commands_invalid = 0;       ///< non-finite, or |u| > 1.01 ([tum])
  std::uint64_t commands_too_old = 0;       ///< acting before the buffer: used for what follows only
  std::uint64_t visual_received = 0;
  std::uint64_t visual_fused = 0;
  std::uint64_t visual_invalid = 0;
  std::uint64_t visual_too_old = 0;
  std::uint64_t visual_not_tracking = 0;    ///< arrived while the tracker was lost or initialising
  std::uint64_t visual_not_initialized = 0; ///< arrived before any navdata
  std::uint64_t visual_gated = 0;           ///< Mahalanobis gate
  std::uint64_t visual_reacquisitions = 0;  ///< positions fused after a gap of reacquire_gap (tracking loss)
  std::uint64_t climb_scale_refinements = 0;  ///< rescales by the climb's refinement (climb_scale_refine)
  std::uint64_t visual_attitude_rejected = 0;  ///< roll/pitch inconsistent with the filter
  std::uint64_t visual_warming_up = 0;      ///< consistent, but fewer than good_frames_before_fusion in a row
  std::uint64_t visual_resyncs = 0;
  std::uint64_t map_resets = 0;             ///< the tracker (re)initialised its map: transform and scale cleared
  std::uint64_t altitude_jumps = 0;
  std::uint64_t yaw_jumps = 0;
  std::uint64_t replays = 0;                ///< insertions that re-processed later events
  std::uint64_t replayed_events = 0;
  std::uint64_t scale_pairs_added = 0;
  std::uint64_t scale_pairs_rejected = 0;   ///< too short, corrupted by a navdata gap, or without navdata
  std::uint64_t scale_rejected = 0;         ///< scale estimates that were not finite or not positive
  std::uint64_t numerical_recoveries = 0;   ///< steps undone because the state would have become non-finite
  std::uint64_t predictions_clamped = 0;    ///< predictAhead() horizons cut to max_prediction
};

/// The filter's state at one time.
struct EstimateSnapshot {
  bool valid = false;     ///< false before the first navdata
  double time = 0.0;      ///< s
  StateVector x = StateVector::Zero();
  StateMatrix P = StateMatrix::Zero();
  bool vision_active = false;  ///< a visual position was fused within VisualOptions::active_timeout
};

class StateEstimator {
 public:
  /// Options must pass validate() (the nodelet checks them first; invalid ones here are replaced by defaults).
  explicit StateEstimator(const EstimatorOptions& options = EstimatorOptions{});

  /// New options (dynamic reconfigure). They apply to what is processed from now on, replays included; the
  /// scale pairs are kept unless the scale options changed. Invalid options are refused (false, nothing changes).
  bool setOptions(const EstimatorOptions& options);
  const EstimatorOptions& options() const { return options_; }

  InputResult addNavdata(const NavdataMeasurement& m);
  InputResult addCommand(const CommandSample& c);
  InputResult addVisualPose(const VisualPose& p);
  /// The tracker's state at `stamp`; a switch to Initializing after tracking means a new map.
  void setTrackerStatus(TrackerStatus status, double stamp);
  /**
   * @brief The current map's first keyframe: its image stamp and camera pose in the SLAM frame (the map's
   * origin). With VisualOptions::anchor_at_map_origin the SLAM frame is oriented and placed with the filter's
   * state at that time. A new origin (a new map) replaces the old one.
   */
  void setMapOrigin(double stamp, const Eigen::Isometry3d& slam_from_camera);
  /// The filter's position and yaw at time `t` (measurement time), from its history and buffer; false outside.
  bool filterPoseAt(double t, Eigen::Vector3d& position, double& yaw) const;
  /// Whether the transform was anchored at the map origin, and the filter's position there (map frame).
  bool anchoredAtMapOrigin() const { return anchored_; }
  const Eigen::Vector3d& mapOriginInWorld() const { return origin_world_; }
  /// The driver's measured link round trip (s); a negative value: none (the fixed delays alone).
  void setRoundTrip(double round_trip);

  /// Everything back to the start: the next navdata defines the world frame again (counters are kept).
  void reset();
  /**
   * @brief lockScaleFP: from now on, scale changes keep the map point where the latest accepted visual pose's
   * camera was fixed in the world (instead of the current camera position each time, which keeps the drone's
   * estimate from jumping but lets the rest of the map slide). False when no visual pose has been accepted yet.
   */
  bool lockScaleFixpoint();
  bool scaleFixpointLocked() const { return fixpoint_locked_; }
  /// The locked fixpoint (SLAM frame: the camera position of the pose it was taken from); meaningful when locked.
  const Eigen::Vector3d& scaleFixpoint() const { return fixpoint_; }

  EstimateSnapshot estimate() const;
  /// The estimate predicted with the buffered commands to `now` + the control delay (clamped to max_prediction).
  EstimateSnapshot predictAhead(double now) const;
  /// The estimate predicted to an absolute time (>= estimate().time, clamped to max_prediction).
  EstimateSnapshot predictTo(double time) const;

  const ScaleEstimate& scale() const { return scale_.estimate(); }
  const SlamToWorld& slamToWorld() const { return transform_; }
  DelaysInUse delays() const { return delays_; }
  TrackerStatus trackerStatus() const { return tracker_status_; }
  const EstimatorCounters& counters() const { return counters_; }

  /// The odometry-only path: the latest dead-reckoned output (odometry frame), valid after the first navdata.
  bool haveOdometry() const { return have_odometry_; }
  const DeadReckoningOutput& odometry() const { return odometry_; }
  double odometryTime() const { return odometry_time_; }
  /// The dead-reckoned pose at time t (interpolated in the history); false outside it.
  bool odometryAt(double t, DeadReckoningOutput& out) const;
  /// The odometry frame's pose in the world frame as it was when dead reckoning started (for drawing the
  /// odometry-only path in `map`): world = R(yaw) odom + translation.
  double odometryAlignmentYaw() const { return odom_alignment_yaw_; }
  const Eigen::Vector3d& odometryAlignmentTranslation() const { return odom_alignment_translation_; }

  /// Number of buffered events and commands (for diagnostics and tests).
  std::size_t bufferedEvents() const { return events_.size(); }
  std::size_t bufferedCommands() const { return commands_.size(); }

 private:
  // The filter and every piece of state that the replay must restore with it.
  struct FilterCore {
    double time = 0.0;
    StateVector x = StateVector::Zero();
    StateMatrix P = StateMatrix::Zero();
    bool have_altitude = false;
    double last_altitude = 0.0;
    double last_altitude_fused = -std::numeric_limits<double>::infinity();
    double z_base_filter = 0.0, z_base_sensor = 0.0;
    bool have_yaw = false;
    double last_nav_yaw = 0.0;
    double yaw_base_filter = 0.0, yaw_base_sensor = 0.0;
    double last_visual_position = -std::numeric_limits<double>::infinity();
    int good_streak = 0;
    int reject_streak = 0;
  };
  struct Event {
    enum class Kind : std::uint8_t { Navdata, Visual };
    Kind kind = Kind::Navdata;
    double time = 0.0;
    std::uint64_t sequence = 0;
    NavdataMeasurement navdata;
    VisualPose visual;
    bool after_tracking_loss = false;  // visual: the tracker was LOST since the last fused position
    FilterCore after;
  };
  struct Command {
    double time = 0.0;  // effective
    std::uint64_t sequence = 0;
    ControlInput u;
  };
  struct OdometrySample {
    double time = 0.0;
    DeadReckoningOutput out;
    bool gap_before = false;       // navdata gap > pair_navdata_gap before this sample
    bool altitude_jump = false;    // sonar step > pair_altitude_jump before this sample
    bool altitude_reading = false; // the sonar value changed here: a new reading (25 Hz, held in between)
  };
  // A scale-pair interval being measured.
  struct PairInterval {
    bool open = false;
    double start_time = 0.0;
    Eigen::Vector3d start_camera = Eigen::Vector3d::Zero();  // SLAM units
    Eigen::Vector3d start_lever = Eigen::Vector3d::Zero();   // m, body -> camera in SLAM axes
    int frames = 0;
  };
  // A closed interval waiting for the navdata that covers its end (video can be less delayed than navdata).
  struct PendingPair {
    bool active = false;
    ScalePair pair;                   // visual displacement, start and end times
    Eigen::Vector3d lever_change = Eigen::Vector3d::Zero();  // m, world axes: camera motion from rotation alone
    double world_yaw = 0.0;           // the filter's yaw at the end
    Eigen::Isometry3d slam_from_camera = Eigen::Isometry3d::Identity();  // the end pose
    Eigen::Vector3d world_body = Eigen::Vector3d::Zero();  // the filter's position at the end
  };
  enum class VisualOutcome { Fused, Gated, AttitudeRejected, WarmingUp, Unused };

  void initialize(double time);
  InputResult insert(Event&& event);
  void processFrom(std::deque<Event>::iterator first, const Event* fresh);
  void trim();
  void predictTo(FilterCore& core, double t) const;
  void integrate(FilterCore& core, const ControlInput& u, double dt) const;
  void applyNavdata(FilterCore& core, const NavdataMeasurement& m, bool fresh);
  VisualOutcome applyVisual(FilterCore& core, const VisualPose& p, bool after_tracking_loss, bool fresh);
  bool scalarUpdate(FilterCore& core, const int* idx, const double* h, int n, double innovation, double variance) const;
  void capVariances(StateMatrix& P) const;
  void recordOdometry(const NavdataMeasurement& m, double time);
  void buildScalePair(const FilterCore& core, const Eigen::Isometry3d& slam_from_camera,
                      bool accepted);
  void completePendingPair(double now);
  bool metricDisplacement(double t0, double t1, double world_from_nav_yaw, Eigen::Vector3d& d, bool& z_corrupted) const;
  /// The sonar height at t, interpolated between the readings around it (not the held value, which is up to a
  /// reading period old); false while no reading after t has arrived.
  bool altitudeAt(double t, double& z) const;
  void updateDelays();
  EstimateSnapshot snapshot(const FilterCore& core) const;

  EstimatorOptions options_;
  double gate6_ = 0.0, gate3_ = 0.0;  // chi-square thresholds for 6 and 3 components
  bool lost_since_fused_ = false;     // the tracker said LOST since the last fused visual position
  DelaysInUse delays_;
  double round_trip_ = -1.0;

  bool initialized_ = false;
  FilterCore base_;     // the state before the oldest buffered event
  FilterCore current_;  // after the newest
  std::deque<Event> events_;
  std::deque<Command> commands_;
  std::uint64_t sequence_ = 0;
  double jump_candidate_ = 0.0;  // navdata time of the last clock-jump candidate
  int jump_count_ = 0;           // consecutive candidates that agree with each other

  TrackerStatus tracker_status_ = TrackerStatus::Initializing;
  double tracker_status_stamp_ = -std::numeric_limits<double>::infinity();
  bool tracker_was_tracking_ = false;
  SlamToWorld transform_;
  ScaleEstimator scale_;
  PairInterval pair_;
  PendingPair pending_pair_;
  bool have_accepted_pose_ = false;
  Eigen::Vector3d last_accepted_camera_ = Eigen::Vector3d::Zero();  // SLAM frame
  // The SLAM point the transform was last pinned at (a camera position it was placed at or rescaled about): a
  // scale error moves a visual position by sigma_lambda times its distance from here, which the visual
  // covariance includes.
  Eigen::Vector3d scale_anchor_ = Eigen::Vector3d::Zero();
  bool fixpoint_locked_ = false;
  Eigen::Vector3d fixpoint_ = Eigen::Vector3d::Zero();
  // The map origin (setMapOrigin) and the filter's history it is looked up in (decimated, final states only).
  struct HistorySample {
    double time;
    Eigen::Vector3d position;
    double yaw;
  };
  std::deque<HistorySample> history_;
  /// Places the transform with `scale` so that the map origin's body is where the filter was then; false when
  /// there is no origin or no state at its time (the caller places it as before).
  bool placeAtMapOrigin(double scale);
  /// The scale from the climb since the map origin (climb_scale_min_height), or 0.
  double scaleFromTheClimb(const Eigen::Isometry3d& slam_from_camera, const FilterCore& core) const;
  bool origin_valid_ = false, anchored_ = false;
  bool position_unknown_ = false;
  std::vector<double> climb_ratios_;  // the climb's scale per pose until climb_scale_poses of them
  /// The refinement after a placement by the climb: sums of dh * dz and dz * dz (sonar against the map).
  void refineClimbScale(const Eigen::Isometry3d& slam_from_camera, const FilterCore& core);
  /// The scale to use: the pairs', the climb's, or their inverse-variance mean (climb_scale_sigma, pair_scale_bias);
  /// 0 when neither is known.
  double scaleInUse() const;
  bool placed_by_climb_ = false;
  double climb_hz_ = 0.0, climb_zz_ = 0.0;
  double origin_time_ = 0.0;  // measurement time (stamp - video delay)
  Eigen::Isometry3d origin_pose_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d origin_world_ = Eigen::Vector3d::Zero();

  DeadReckoningState dr_state_;
  DeadReckoningOutput odometry_;
  double odometry_time_ = 0.0;
  bool have_odometry_ = false;
  std::deque<OdometrySample> odometry_history_;
  double odom_alignment_yaw_ = 0.0;
  Eigen::Vector3d odom_alignment_translation_ = Eigen::Vector3d::Zero();

  mutable EstimatorCounters counters_;  // predictTo() counts clamped horizons
};

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
