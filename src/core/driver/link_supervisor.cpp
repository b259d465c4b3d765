#include "ardrone_nav/core/driver/link_supervisor.h"

#include <algorithm>

namespace ardrone_nav {
namespace core {

namespace {

// Rate over the window: (count now - count at the window's start) / elapsed. The history keeps one sample at or
// before the window's start so that the rate covers the whole window.
double windowRate(std::deque<std::pair<double, std::uint64_t>>& history, double now, std::uint64_t count,
                  double window) {
  history.emplace_back(now, count);
  while (history.size() > 2 && history[1].first <= now - window) history.pop_front();
  const double elapsed = now - history.front().first;
  if (elapsed <= 0.0) return 0.0;
  return static_cast<double>(count - history.front().second) / elapsed;
}

}  // namespace

const char* toString(LinkState state) {
  switch (state) {
    case LinkState::Connecting: return "connecting";
    case LinkState::Connected: return "connected";
    case LinkState::Degraded: return "degraded";
    case LinkState::Lost: return "lost";
  }
  return "?";
}

LinkActions LinkSupervisor::update(const LinkObservation& o) {
  LinkActions a;
  const double now = o.now;
  navdata_rate_ = windowRate(navdata_history_, now, o.navdata_packets, options_.rate_window);
  video_rate_ = windowRate(video_history_, now, o.video_frames, options_.rate_window);

  const bool has_navdata = o.last_navdata >= 0.0;
  navdata_gap_ = has_navdata ? now - o.last_navdata : -1.0;
  if (has_navdata && !had_navdata_) {
    had_navdata_ = true;
    first_navdata_ = o.last_navdata;
  }

  LinkState next = LinkState::Connecting;
  if (has_navdata) {
    if (navdata_gap_ >= options_.lost_timeout) {
      next = LinkState::Lost;
    } else if (navdata_gap_ >= options_.degraded_gap) {
      next = LinkState::Degraded;
    } else {
      next = LinkState::Connected;
      // The rate means something only once a whole window of navdata has been seen since (re)connection.
      const bool window_full = now - std::max(first_navdata_, resumed_) >= options_.rate_window;
      if (window_full && navdata_rate_ < options_.min_rate_fraction * options_.expected_navdata_rate) {
        next = LinkState::Degraded;
      }
      const bool video_started = o.video_frames > 0;
      if (options_.expect_video && video_started &&
          (o.last_video_frame < 0.0 || now - o.last_video_frame >= options_.video_degraded_gap)) {
        next = LinkState::Degraded;
      }
    }
  }

  if ((state_ == LinkState::Connecting || state_ == LinkState::Lost) &&
      (next == LinkState::Connected || next == LinkState::Degraded)) {
    a.reconfigure = true;  // first contact, or the drone is back: it may have rebooted or lost our settings
    resumed_ = now;
  }
  if (next == LinkState::Lost && state_ != LinkState::Lost) ++losses_;
  a.state_changed = next != state_;
  state_ = next;

  if ((!has_navdata || navdata_gap_ >= options_.trigger_interval) &&
      now - last_trigger_ >= options_.trigger_interval) {
    a.send_trigger = true;
    last_trigger_ = now;
    ++triggers_;
  }

  if (o.video_connected && has_navdata && navdata_gap_ < options_.degraded_gap) {
    const double since = std::max(o.last_video_bytes, o.video_connected_since);
    if (since >= 0.0 && now - since >= options_.video_reconnect_gap &&
        now - last_video_reconnect_ >= options_.video_reconnect_gap) {
      a.reconnect_video = true;
      last_video_reconnect_ = now;
      ++video_reconnects_;
    }
  }
  return a;
}

}  // namespace core
}  // namespace ardrone_nav
