/**
 * @file round_trip.h
 * @brief The link round trip from CONFIG -> ACK handshakes: a robust summary of the last samples.
 *
 * A raw sample (config_sequencer.h) is command delay + the wait for the drone's next navdata packet + navdata
 * delay. The wait is uniform over one navdata period (5 ms in full mode), so the estimator subtracts half the
 * measured navdata period from each sample: what remains is the link's two one-way delays, the figure the
 * estimator needs (docs/method.md §6). The median of a window resists the odd sample that waited behind a
 * retransmission or a busy sender tick.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>

namespace ardrone_nav {
namespace core {

/// The estimate published on the link status.
struct RoundTripEstimate {
  bool valid = false;
  double median = 0.0;  ///< s, over the window (corrected)
  double min = 0.0;     ///< s, smallest in the window (corrected)
  double max = 0.0;     ///< s, largest in the window (corrected)
  double last = 0.0;    ///< s, the latest sample (corrected)
  double last_raw = 0.0;  ///< s, the latest sample as measured
  double stamp = 0.0;   ///< stamp-clock time of the latest sample
  std::size_t window_samples = 0;
  std::uint64_t samples = 0;  ///< total since start
};

class RoundTripEstimator {
 public:
  explicit RoundTripEstimator(std::size_t window = 15) : window_(window == 0 ? 1 : window) {}

  /**
   * @brief Adds one raw handshake round trip.
   * @param navdata_period the mean navdata inter-arrival time now (s); half of it is subtracted (0: none)
   */
  void add(double raw_round_trip, double stamp, double navdata_period);

  const RoundTripEstimate& estimate() const { return estimate_; }
  void reset();

 private:
  std::size_t window_;
  std::deque<double> samples_;
  RoundTripEstimate estimate_;
};

}  // namespace core
}  // namespace ardrone_nav
