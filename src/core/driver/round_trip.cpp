#include "ardrone_nav/core/driver/round_trip.h"

#include <algorithm>
#include <vector>

namespace ardrone_nav {
namespace core {

void RoundTripEstimator::add(double raw_round_trip, double stamp, double navdata_period) {
  const double correction = navdata_period > 0.0 && navdata_period < 1.0 ? 0.5 * navdata_period : 0.0;
  const double corrected = std::max(0.0, raw_round_trip - correction);
  samples_.push_back(corrected);
  while (samples_.size() > window_) samples_.pop_front();

  std::vector<double> sorted(samples_.begin(), samples_.end());
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size();
  estimate_.valid = true;
  estimate_.median = n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  estimate_.min = sorted.front();
  estimate_.max = sorted.back();
  estimate_.last = corrected;
  estimate_.last_raw = raw_round_trip;
  estimate_.stamp = stamp;
  estimate_.window_samples = n;
  ++estimate_.samples;
}

void RoundTripEstimator::reset() {
  samples_.clear();
  estimate_ = RoundTripEstimate{};
}

}  // namespace core
}  // namespace ardrone_nav
