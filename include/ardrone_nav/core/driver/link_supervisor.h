/**
 * @file link_supervisor.h
 * @brief Link supervision: connecting / connected / degraded / lost, from the navdata and video arrivals, and
 * what to do about it (resend the navdata trigger, reconfigure after a loss, reconnect a silent video stream).
 *
 * A pure function of the observations it is given once per sender tick (steady clock), so its transitions are
 * tested with synthetic times.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <utility>

namespace ardrone_nav {
namespace core {

/// The link's state (the values are those of ardrone_nav/LinkStatus).
enum class LinkState : std::uint8_t {
  Connecting = 0,  ///< no navdata yet since the start
  Connected = 1,   ///< navdata at the expected rate without gaps, video flowing (when expected)
  Degraded = 2,    ///< navdata late or thin, or video silent: usable with care
  Lost = 3,        ///< no navdata for lost_timeout: the drone is out of reach (it hovers, then lands)
};

/// A printable name ("connecting", "connected", "degraded", "lost").
const char* toString(LinkState state);

/// Thresholds of the supervision (seconds of the steady clock).
struct LinkSupervisorOptions {
  double expected_navdata_rate = 200.0;  ///< Hz: 200 in full mode, 15 in demo mode
  double min_rate_fraction = 0.5;        ///< below this share of the expected rate the link is degraded
  double rate_window = 1.0;              ///< s over which rates are measured
  double degraded_gap = 0.25;            ///< s without navdata: degraded
  double lost_timeout = 1.0;             ///< s without navdata: lost
  double trigger_interval = 0.25;        ///< s between navdata triggers while no navdata comes
  bool expect_video = true;              ///< video silence degrades the link
  double video_degraded_gap = 1.0;       ///< s without a decoded frame: degraded (once video has started)
  double video_reconnect_gap = 2.0;      ///< s without video bytes while navdata flows: reconnect the stream
};

/// What the supervisor is told every tick.
struct LinkObservation {
  double now = 0.0;                 ///< steady
  std::uint64_t navdata_packets = 0;  ///< accepted so far
  double last_navdata = -1.0;       ///< steady arrival of the latest accepted packet (< 0: none yet)
  std::uint64_t video_frames = 0;   ///< decoded so far
  double last_video_frame = -1.0;   ///< steady time of the latest decoded frame (< 0: none yet)
  double last_video_bytes = -1.0;   ///< steady time of the latest video bytes (< 0: none on this connection)
  bool video_connected = false;     ///< a video connection is open
  double video_connected_since = -1.0;  ///< steady time it opened
};

/// What the supervisor asks for after a tick.
struct LinkActions {
  bool send_trigger = false;     ///< send the navdata trigger now
  bool reconfigure = false;      ///< navdata (re)appeared: run the configuration handshake
  bool reconnect_video = false;  ///< the video connection is silent while the drone is reachable
  bool state_changed = false;
};

class LinkSupervisor {
 public:
  explicit LinkSupervisor(const LinkSupervisorOptions& options = {}) : options_(options) {}

  LinkActions update(const LinkObservation& observation);

  LinkState state() const { return state_; }
  double navdataRate() const { return navdata_rate_; }  ///< Hz over the rate window
  double videoRate() const { return video_rate_; }      ///< Hz over the rate window
  double navdataGap() const { return navdata_gap_; }    ///< s since the latest navdata (-1: none yet)
  std::uint64_t losses() const { return losses_; }      ///< times the link went Lost
  std::uint64_t triggers() const { return triggers_; }
  std::uint64_t videoReconnects() const { return video_reconnects_; }
  void setExpectedNavdataRate(double hz) { options_.expected_navdata_rate = hz; }
  const LinkSupervisorOptions& options() const { return options_; }

 private:
  LinkSupervisorOptions options_;
  LinkState state_ = LinkState::Connecting;
  std::deque<std::pair<double, std::uint64_t>> navdata_history_;  // (time, count) over the rate window
  std::deque<std::pair<double, std::uint64_t>> video_history_;
  double navdata_rate_ = 0.0;
  double video_rate_ = 0.0;
  double navdata_gap_ = -1.0;
  double last_trigger_ = -1e300;
  double last_video_reconnect_ = -1e300;
  bool had_navdata_ = false;
  double first_navdata_ = 0.0;  // steady time of the first navdata
  double resumed_ = -1e300;     // steady time the link last came back (Connecting/Lost -> up)
  std::uint64_t losses_ = 0;
  std::uint64_t triggers_ = 0;
  std::uint64_t video_reconnects_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
