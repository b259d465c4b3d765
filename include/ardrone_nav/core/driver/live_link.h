/**
 * @file live_link.h
 * @brief The Link to a real drone (or to the simulator): UDP sockets for AT commands and navdata, a TCP
 * connection for video, all on ephemeral local ports like the SDK's clients.
 */
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>

#include "ardrone_nav/core/driver/link.h"
#include "ardrone_nav/core/net/socket.h"

namespace ardrone_nav {
namespace core {

/// Local bindings of a LiveLink (0 = ephemeral, what the SDK does).
struct LiveLinkOptions {
  std::uint32_t local_address = 0;  ///< interface address to bind, host order (0 = any)
  std::uint16_t at_local_port = 0;
  std::uint16_t navdata_local_port = 0;
  int receive_buffer_bytes = 0;     ///< SO_RCVBUF of the navdata socket when > 0
};

/**
 * @brief Sockets to a drone at DroneEndpoints.
 *
 * Arrival times come from the stamp clock given at construction (ROS time in the nodelet, so that stamps follow
 * sim time under the simulator), read right after each receive returns.
 */
class LiveLink : public Link {
 public:
  using StampClock = std::function<double()>;

  /// Binds the AT and navdata sockets; the error names the socket that failed.
  static Result<std::unique_ptr<LiveLink>, NetError> open(const DroneEndpoints& drone, StampClock stamp_clock,
                                                          const LiveLinkOptions& options = {});

  const DroneEndpoints& drone() const override { return drone_; }
  NetStatus sendAt(const char* data, std::size_t size) override;
  NetStatus sendNavdataTrigger() override;
  Result<LinkDatagram, NetError> receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                Timeout timeout) override;
  NetStatus openVideo(Timeout timeout) override;
  Result<LinkChunk, NetError> readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) override;
  void closeVideo() override;
  Endpoint navdataLocalEndpoint() const override { return navdata_local_; }
  Endpoint videoLocalEndpoint() const override;

 private:
  LiveLink(const DroneEndpoints& drone, StampClock stamp_clock) : drone_(drone), stamp_clock_(std::move(stamp_clock)) {}

  DroneEndpoints drone_;
  StampClock stamp_clock_;
  UdpSocket at_socket_;
  UdpSocket navdata_socket_;
  Endpoint navdata_local_;
  TcpStream video_;            // used by the video thread only
  Endpoint video_peer_;
  mutable std::mutex video_local_mutex_;  // videoLocalEndpoint() is read by status snapshots on other threads
  Endpoint video_local_;
};

}  // namespace core
}  // namespace ardrone_nav
