#include "ardrone_nav/ros/driver_link.h"

#include "ardrone_nav/core/driver/live_link.h"
#include "ardrone_nav/core/driver/session_link.h"

namespace ardrone_nav {

std::unique_ptr<core::Link> openDriverLink(const DriverParameters& params, const std::function<double()>& stamp_clock) {
  std::unique_ptr<core::Link> link;
  if (!params.replay_file.empty()) {
    core::ReplayOptions options;
    options.speed = params.replay_speed;
    options.start_at = stamp_clock();  // the recording plays as if it happened now
    auto replay = core::ReplayLink::open(params.replay_file, params.drone, options);
    if (!replay.ok()) {
      throw DriverParameterError("parameter ~replay_file = '" + params.replay_file + "': " + replay.error().message);
    }
    link = std::move(replay).value();
  } else {
    core::LiveLinkOptions options;
    options.navdata_local_port = params.navdata_local_port;
    options.at_local_port = params.at_local_port;
    auto live = core::LiveLink::open(params.drone, stamp_clock, options);
    if (!live.ok()) {
      throw DriverParameterError("cannot open the sockets to the drone (~navdata_local_port, ~at_local_port): " +
                                 live.error().message);
    }
    link = std::move(live).value();
  }
  if (!params.record_file.empty()) {
    auto recording = core::RecordingLink::open(std::move(link), params.record_file, stamp_clock);
    if (!recording.ok()) {
      throw DriverParameterError("parameter ~record_file = '" + params.record_file + "': " +
                                 recording.error().message);
    }
    link = std::move(recording).value();
  }
  return link;
}

}  // namespace ardrone_nav
