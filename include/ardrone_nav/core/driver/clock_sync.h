/**
 * @file clock_sync.h
 * @brief The drone clock mapped to the stamp clock (ROS time), so that stamps carry the drone's own timing and
 * not the arrival jitter of the Wi-Fi link.
 *
 * Every navdata packet gives one observation d = arrival - drone_time = clock offset + this packet's delay. The
 * delay has a constant part and a jitter that is never negative, so the lower envelope of d over time is the
 * offset plus the smallest delay: ClockSync keeps the minimum of d in bins of drone time (0.5 s by default) over
 * a sliding window (30 s), estimates the drift as the median of the slopes between pairs of bin minima
 * (Theil-Sen: the high bins of a link stall cannot tilt it), puts the line with that slope through the lowest
 * bin minimum, and maps drone_time -> drone_time + offset + drift * (drone_time - ref).
 *
 * As docs/method.md §6 says, one-way traffic cannot separate the offset from the constant link delay: the
 * mapped stamp is "capture time + the smallest navdata delay". The driver publishes the measured round trip so
 * that the estimator can account for that delay; the stamps themselves no longer jitter.
 *
 * Robustness: a sample far below the envelope (> jump_threshold: impossible for a delay, so the drone clock
 * jumped forward or rebooted) or far above it (> late_jump_threshold: longer than any link stall) resets the
 * filter; out-of-order samples land in their own bin; the drift is bounded.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

namespace ardrone_nav {
namespace core {

/// Seconds in one turn of the navdata clock (11 bits of seconds).
constexpr double kNavdataClockPeriod = 2048.0;

/// A snapshot of the mapping, cheap to copy to another thread (the video thread maps PaVE timestamps with it).
struct ClockMapping {
  bool valid = false;
  double offset = 0.0;     ///< s, stamp - drone time at `reference`
  double drift = 0.0;      ///< d offset / d drone time (1e-6 = 1 ppm)
  double reference = 0.0;  ///< drone time (unwrapped) at which `offset` holds
  double latest_drone_time = 0.0;  ///< unwrapped drone time of the latest navdata observation

  /// The stamp-clock time of an (unwrapped) drone time.
  double map(double drone_time) const { return drone_time + offset + drift * (drone_time - reference); }

  /// An unwrapped drone time from a time known modulo kNavdataClockPeriod (e.g. a PaVE timestamp in ms / 1000):
  /// the candidate nearest to the latest navdata drone time.
  double unwrapNear(double seconds) const;
};

/// Settings of the offset filter.
struct ClockSyncOptions {
  double bin_duration = 0.5;         ///< s of drone time per minimum
  std::size_t window_bins = 60;      ///< bins kept (60 x 0.5 s = 30 s)
  std::size_t min_bin_samples = 3;   ///< a bin with fewer samples does not enter the line fit
  double min_drift_span = 10.0;      ///< s of drone time the bins must span before the drift is estimated
  double min_pair_separation = 2.0;  ///< s between two bins whose slope enters the drift median
  double max_drift = 1e-3;           ///< |drift| bound (1000 ppm; crystal clocks are within 100 ppm)
  double jump_threshold = 0.5;       ///< s below the envelope that means a clock jump
  double late_jump_threshold = 5.0;  ///< s above the envelope that means a clock jump
};

class ClockSync {
 public:
  explicit ClockSync(const ClockSyncOptions& options = {}) : options_(options) {}

  /**
   * @brief Adds one observation and returns the packet's stamp: the mapped drone time, never later than its
   * arrival.
   * @param drone_time unwrapped drone clock, s
   * @param arrival stamp-clock arrival time, s
   */
  double update(double drone_time, double arrival);

  const ClockMapping& mapping() const { return mapping_; }
  std::uint64_t resets() const { return resets_; }
  std::uint64_t observations() const { return observations_; }
  /// Forgets everything (the next observation starts a new mapping).
  void reset();

 private:
  struct Bin {
    std::int64_t index = 0;
    double min_d = 0.0;
    double time_at_min = 0.0;
    std::size_t count = 0;
  };

  void refit(double latest_drone_time);

  ClockSyncOptions options_;
  std::deque<Bin> bins_;
  std::vector<double> slopes_;  // scratch of refit(), kept to avoid allocating at 200 Hz
  ClockMapping mapping_;
  std::uint64_t resets_ = 0;
  std::uint64_t observations_ = 0;
};

/**
 * @brief Unwraps the navdata clock word (11 bits of seconds, 21 of microseconds) into continuous seconds.
 *
 * A step back of more than half a period is the 2048 s wrap; a smaller step back is passed through (an old
 * packet, or a drone that rebooted: ClockSync and the sequence check deal with those).
 */
class DroneClockUnwrapper {
 public:
  double unwrap(std::uint32_t time_word);
  void reset() {
    have_last_ = false;
    epoch_ = 0.0;
  }

 private:
  bool have_last_ = false;
  double last_ = 0.0;
  double epoch_ = 0.0;
};

}  // namespace core
}  // namespace ardrone_nav
