#include "ardrone_nav/core/sim/link_model.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

constexpr double kMaxDelay = 2.0;  // s: beyond the 1000 ms the experiments need, below anything absurd
constexpr double kJitterCorrelationTime = 0.05;  // s, assumption: a few packets at 200 Hz share a queueing state

std::optional<LinkParamError> checkRange(const char* field, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi) {
    std::ostringstream msg;
    msg << field << " = " << v << " is outside [" << lo << ", " << hi << "]";
    return LinkParamError{field, msg.str()};
  }
  return std::nullopt;
}

bool parseNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end != s.c_str() && *end == '\0' && std::isfinite(out);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(s);
  while (std::getline(in, part, sep)) parts.push_back(part);
  if (!s.empty() && s.back() == sep) parts.emplace_back();
  return parts;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

std::optional<LinkParamError> validateLinkParams(const LinkParams& p) {
  const std::pair<const char*, double> delays[] = {
      {"navdata_delay", p.navdata_delay}, {"navdata_jitter", p.navdata_jitter},
      {"command_delay", p.command_delay}, {"command_jitter", p.command_jitter},
      {"video_delay", p.video_delay},     {"video_jitter", p.video_jitter}};
  for (const auto& d : delays) {
    if (auto e = checkRange(d.first, d.second, 0.0, kMaxDelay)) return e;
  }
  if (auto e = checkRange("navdata_loss", p.navdata_loss, 0.0, 1.0)) return e;
  if (auto e = checkRange("command_loss", p.command_loss, 0.0, 1.0)) return e;
  for (const auto& o : p.outages) {
    if (auto e = checkRange("outages.start", o.start, 0.0, 1e9)) return e;
    if (auto e = checkRange("outages.duration", o.duration, 0.0, 1e9)) return e;
    if (o.channels == 0 || (o.channels & ~kAllLinkChannels) != 0) {
      return LinkParamError{"outages.channels", "an outage must cut at least one of navdata, commands, video"};
    }
  }
  for (const auto& s : p.video_stalls) {
    if (auto e = checkRange("video_stalls.start", s.start, 0.0, 1e9)) return e;
    if (auto e = checkRange("video_stalls.duration", s.duration, 0.0, 1e9)) return e;
  }
  return std::nullopt;
}

Result<std::vector<LinkOutage>, LinkParamError> parseLinkOutages(const std::string& text) {
  std::vector<LinkOutage> out;
  if (trim(text).empty()) return out;
  for (const auto& item_raw : split(text, ',')) {
    const std::string item = trim(item_raw);
    const auto fields = split(item, ':');
    LinkOutage o;
    if ((fields.size() != 2 && fields.size() != 3) || !parseNumber(trim(fields[0]), o.start) ||
        !parseNumber(trim(fields[1]), o.duration) || o.start < 0 || o.duration < 0) {
      return LinkParamError{"outages", "'" + item + "' is not START:DURATION[:CHANNELS] with non-negative seconds"};
    }
    if (fields.size() == 3) {
      o.channels = 0;
      for (const auto& ch_raw : split(fields[2], '+')) {
        const std::string ch = trim(ch_raw);
        if (ch == "navdata") {
          o.channels |= static_cast<unsigned>(LinkChannel::Navdata);
        } else if (ch == "commands") {
          o.channels |= static_cast<unsigned>(LinkChannel::Commands);
        } else if (ch == "video") {
          o.channels |= static_cast<unsigned>(LinkChannel::Video);
        } else if (ch == "all") {
          o.channels |= kAllLinkChannels;
        } else {
          return LinkParamError{"outages", "unknown channel '" + ch + "' in '" + item +
                                               "' (navdata, commands, video, all)"};
        }
      }
    }
    out.push_back(o);
  }
  return out;
}

Result<std::vector<VideoStall>, LinkParamError> parseVideoStalls(const std::string& text) {
  std::vector<VideoStall> out;
  if (trim(text).empty()) return out;
  for (const auto& item_raw : split(text, ',')) {
    const std::string item = trim(item_raw);
    const auto fields = split(item, ':');
    VideoStall s;
    if (fields.size() != 2 || !parseNumber(trim(fields[0]), s.start) || !parseNumber(trim(fields[1]), s.duration) ||
        s.start < 0 || s.duration < 0) {
      return LinkParamError{"video_stalls", "'" + item + "' is not START:DURATION with non-negative seconds"};
    }
    out.push_back(s);
  }
  return out;
}

LinkModel::LinkModel(LinkParams params, std::uint64_t seed) : params_(std::move(params)), rng_(seed) {}

bool LinkModel::inOutage(LinkChannel channel, double t) const {
  for (const auto& o : params_.outages) {
    if ((o.channels & static_cast<unsigned>(channel)) != 0 && t >= o.start && t < o.start + o.duration) return true;
  }
  return false;
}

std::optional<double> LinkModel::deliver(LinkChannel channel, double t) {
  const unsigned i = index(channel);
  Counters& c = counters_[i];
  ++c.sent;
  if (inOutage(channel, t)) {
    ++c.outage_dropped;
    return std::nullopt;
  }
  double delay = 0.0, jitter = 0.0, loss = 0.0;
  switch (channel) {
    case LinkChannel::Navdata:
      delay = params_.navdata_delay, jitter = params_.navdata_jitter, loss = params_.navdata_loss;
      break;
    case LinkChannel::Commands:
      delay = params_.command_delay, jitter = params_.command_jitter, loss = params_.command_loss;
      break;
    case LinkChannel::Video:
      delay = params_.video_delay, jitter = params_.video_jitter;
      break;
  }
  if (loss > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < loss) {
    ++c.lost;
    return std::nullopt;
  }
  // Jitter is a Gauss-Markov process, not white noise: on a real link consecutive packets queue behind the same
  // traffic, so their delays are correlated, and white jitter at 200 Hz would make order-keeping inflate the mean.
  const double dt = std::max(0.0, t - last_send_[i]);
  last_send_[i] = t;
  const double a = std::exp(-dt / kJitterCorrelationTime);
  jitter_state_[i] = a * jitter_state_[i] + std::sqrt(1.0 - a * a) * std::normal_distribution<double>(0.0, 1.0)(rng_);
  const double d = std::max(0.0, delay + jitter * jitter_state_[i]);
  double arrival = t + d;
  if (channel == LinkChannel::Video) {
    for (const auto& s : params_.video_stalls) {
      if (arrival >= s.start && arrival < s.start + s.duration) arrival = s.start + s.duration;  // held, then a burst
    }
  }
  arrival = std::max(arrival, last_delivery_[i]);  // a channel keeps its order
  last_delivery_[i] = arrival;
  return arrival;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
