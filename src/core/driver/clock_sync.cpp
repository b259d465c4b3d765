#include "ardrone_nav/core/driver/clock_sync.h"

#include <algorithm>
#include <cmath>

#include "ardrone_nav/core/protocol/units.h"

namespace ardrone_nav {
namespace core {

double ClockMapping::unwrapNear(double seconds) const {
  const double wrapped = std::fmod(std::fmod(seconds, kNavdataClockPeriod) + kNavdataClockPeriod, kNavdataClockPeriod);
  const double turns = std::round((latest_drone_time - wrapped) / kNavdataClockPeriod);
  return wrapped + turns * kNavdataClockPeriod;
}

void ClockSync::reset() {
  bins_.clear();
  mapping_ = ClockMapping{};
}

double ClockSync::update(double drone_time, double arrival) {
  const double d = arrival - drone_time;
  if (mapping_.valid) {
    const double envelope = mapping_.map(drone_time) - drone_time;
    if (d < envelope - options_.jump_threshold || d > envelope + options_.late_jump_threshold) {
      reset();
      ++resets_;
    }
  }
  ++observations_;
  const auto index = static_cast<std::int64_t>(std::floor(drone_time / options_.bin_duration));
  bool changed = false;
  if (bins_.empty() || index > bins_.back().index) {
    bins_.push_back(Bin{index, d, drone_time, 1});
    changed = true;
    while (bins_.back().index - bins_.front().index >= static_cast<std::int64_t>(options_.window_bins)) {
      bins_.pop_front();
    }
  } else {
    // Usually the newest bin; an out-of-order packet finds its older bin (or is too old to matter).
    for (auto it = bins_.rbegin(); it != bins_.rend(); ++it) {
      if (it->index == index) {
        ++it->count;
        if (d < it->min_d) {
          it->min_d = d;
          it->time_at_min = drone_time;
          changed = true;
        }
        break;
      }
      if (it->index < index) break;
    }
  }
  if (changed || !mapping_.valid) refit(std::max(drone_time, mapping_.latest_drone_time));
  mapping_.latest_drone_time = mapping_.valid ? std::max(mapping_.latest_drone_time, drone_time) : drone_time;
  mapping_.valid = true;
  // The arrival is a hard upper bound on when the packet's data existed.
  return std::min(mapping_.map(drone_time), arrival);
}

void ClockSync::refit(double latest_drone_time) {
  // The drift: Theil-Sen (the median of the slopes between pairs of well-filled bins at least
  // min_pair_separation apart). A median and not least squares, because the bins of a link stall sit high above
  // the envelope and would tilt a least-squares line; bins above the envelope cannot pull a median far.
  double drift = 0.0;
  double t_min = INFINITY, t_max = -INFINITY;
  for (const Bin& b : bins_) {
    if (b.count < options_.min_bin_samples) continue;
    t_min = std::min(t_min, b.time_at_min);
    t_max = std::max(t_max, b.time_at_min);
  }
  if (t_max - t_min >= options_.min_drift_span) {
    slopes_.clear();
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      if (bins_[i].count < options_.min_bin_samples) continue;
      for (std::size_t j = i + 1; j < bins_.size(); ++j) {
        if (bins_[j].count < options_.min_bin_samples) continue;
        const double dt = bins_[j].time_at_min - bins_[i].time_at_min;
        if (dt >= options_.min_pair_separation) slopes_.push_back((bins_[j].min_d - bins_[i].min_d) / dt);
      }
    }
    if (!slopes_.empty()) {
      auto mid = slopes_.begin() + static_cast<std::ptrdiff_t>(slopes_.size() / 2);
      std::nth_element(slopes_.begin(), mid, slopes_.end());
      drift = std::clamp(*mid, -options_.max_drift, options_.max_drift);
    }
  }
  // The offset: the line with that slope through the lowest bin minimum (a lower envelope).
  const double reference = latest_drone_time;
  double offset = INFINITY;
  for (const Bin& b : bins_) offset = std::min(offset, b.min_d - drift * (b.time_at_min - reference));
  mapping_.offset = offset;
  mapping_.drift = drift;
  mapping_.reference = reference;
}

double DroneClockUnwrapper::unwrap(std::uint32_t time_word) {
  const double s = navdataTimeToSeconds(time_word);
  if (have_last_ && s < last_ - 0.5 * kNavdataClockPeriod) epoch_ += kNavdataClockPeriod;
  have_last_ = true;
  last_ = s;
  return epoch_ + s;
}

}  // namespace core
}  // namespace ardrone_nav
