/**
 * @file link_model.h
 * @brief The Wi-Fi link between the simulated drone and the ground: one-way delays with jitter, UDP loss,
 * video stalls and scripted outages, per channel, in simulated time.
 *
 * Figures (docs/drone-figures.md §4): tum_ardrone's round-trip priors are 25-50 ms; the ranges assumed from them,
 * labelled there as assumptions, are 10-20 ms one-way navdata delay with ±5 ms jitter, video
 * capture-to-arrival 60-120 ms with 10-30 ms jitter, outages of 3 s and video stalls of 1 s. The defaults below
 * are those middle values; every one is a parameter that can change while the simulator runs (0 to 2 s).
 *
 * Delivery on a channel keeps its order (a later packet never overtakes an earlier one): the jitter is a
 * Gauss-Markov process (correlation time 50 ms, an assumption) with the given standard deviation, and the
 * delivery time is the later of send + delay + jitter and the previous delivery.
 */
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace sim {

enum class LinkChannel : unsigned {
  Navdata = 1u << 0,   ///< drone -> ground, UDP 5554
  Commands = 1u << 1,  ///< ground -> drone, UDP 5556 (AT commands) and the navdata trigger
  Video = 1u << 2,     ///< drone -> ground, TCP 5555
};
constexpr unsigned kAllLinkChannels = 7u;

/// A window of simulated time in which the channels in `channels` carry nothing (UDP lost, video frames dropped).
struct LinkOutage {
  double start = 0.0;     ///< s, simulated
  double duration = 0.0;  ///< s
  unsigned channels = kAllLinkChannels;
};

/// A window in which the video stream stops and then delivers what it held in a burst (TCP keeps the bytes).
struct VideoStall {
  double start = 0.0;
  double duration = 0.0;
};

struct LinkParams {
  double navdata_delay = 0.015;   ///< s, one-way, drone -> ground
  double navdata_jitter = 0.005;  ///< s, standard deviation
  double command_delay = 0.015;   ///< s, one-way, ground -> drone
  double command_jitter = 0.005;
  double video_delay = 0.090;     ///< s, capture -> arrival (encode and transmission)
  double video_jitter = 0.020;
  double navdata_loss = 0.0;      ///< probability that a navdata datagram is lost
  double command_loss = 0.0;      ///< probability that an AT datagram is lost
  std::vector<LinkOutage> outages;
  std::vector<VideoStall> video_stalls;
};

/// Why a link parameter is refused.
struct LinkParamError {
  std::string field;
  std::string message;
};

/// Checks ranges (delays and jitters 0..2 s, losses 0..1, windows with duration >= 0); names the bad field.
std::optional<LinkParamError> validateLinkParams(const LinkParams& params);

/**
 * @brief Parses scripted outages: "START:DURATION[:CHANNELS]" separated by commas, CHANNELS a '+'-joined
 * subset of navdata, commands, video (default all), e.g. "10:3,25.5:1:video".
 */
Result<std::vector<LinkOutage>, LinkParamError> parseLinkOutages(const std::string& text);
/// Parses video stalls: "START:DURATION" separated by commas.
Result<std::vector<VideoStall>, LinkParamError> parseVideoStalls(const std::string& text);

class LinkModel {
 public:
  explicit LinkModel(LinkParams params = LinkParams{}, std::uint64_t seed = 1);

  /// Replaces the parameters (already validated); packets in flight keep their delivery times.
  void setParams(const LinkParams& params) { params_ = params; }
  const LinkParams& params() const { return params_; }

  /// When a datagram sent on `channel` at time t arrives, or nothing when it is lost.
  std::optional<double> deliver(LinkChannel channel, double t);

  /// True when `channel` is cut at time t by a scripted outage.
  bool inOutage(LinkChannel channel, double t) const;

  /// Counters per channel (index: Navdata 0, Commands 1, Video 2).
  struct Counters {
    std::uint64_t sent = 0, lost = 0, outage_dropped = 0;
  };
  const Counters& counters(LinkChannel channel) const { return counters_[index(channel)]; }

 private:
  static unsigned index(LinkChannel c) { return c == LinkChannel::Navdata ? 0 : c == LinkChannel::Commands ? 1 : 2; }

  LinkParams params_;
  std::mt19937_64 rng_;
  double last_delivery_[3] = {0.0, 0.0, 0.0};
  double last_send_[3] = {0.0, 0.0, 0.0};
  double jitter_state_[3] = {0.0, 0.0, 0.0};  // unit-variance Gauss-Markov state per channel
  Counters counters_[3];
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
