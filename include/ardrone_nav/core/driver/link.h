/**
 * @file link.h
 * @brief The driver's only way to the drone: a Link carries AT commands out and navdata and video in.
 *
 * Everything above the Link (command scheduling, configuration handshake, clock mapping, supervision, decoding)
 * is the same whether the bytes come from a drone's sockets (LiveLink), from a recorded session (ReplayLink), or
 * from a test's fake drone (MemoryLink); RecordingLink records what another Link carries. That is what makes every
 * layer above testable without hardware.
 *
 * Threading contract: the driver uses each channel from one thread only (AT and the navdata trigger from its
 * sender thread, navdata reception from its navdata thread, video from its video thread). Implementations must
 * allow those three threads to run at once; they need not allow two threads on the same channel.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/net_error.h"

namespace ardrone_nav {
namespace core {

/// Where the drone is: its IPv4 address and its three ports (defaults: a real AR.Drone 2.0).
struct DroneEndpoints {
  std::uint32_t address = 0xC0A80101u;  ///< 192.168.1.1, host byte order
  std::uint16_t at_port = 5556;         ///< UDP, AT commands (client -> drone)
  std::uint16_t navdata_port = 5554;    ///< UDP, navdata (drone -> client; the trigger goes client -> drone)
  std::uint16_t video_port = 5555;      ///< TCP, PaVE/H.264 (drone -> client)

  Endpoint at() const { return Endpoint(address, at_port); }
  Endpoint navdata() const { return Endpoint(address, navdata_port); }
  Endpoint video() const { return Endpoint(address, video_port); }
};

/// One navdata datagram received by a Link.
struct LinkDatagram {
  std::size_t size = 0;           ///< bytes stored in the caller's buffer
  std::size_t original_size = 0;  ///< the datagram's real length (> size when it did not fit the buffer)
  Endpoint source;                ///< who sent it: the driver drops what does not come from the drone
  double arrival = 0.0;           ///< arrival time on the stamp clock (ROS time in the nodelet), seconds

  bool truncated() const { return original_size > size; }
};

/// One chunk of the video byte stream received by a Link.
struct LinkChunk {
  std::size_t size = 0;  ///< bytes stored in the caller's buffer (> 0)
  Endpoint source;       ///< the stream's peer
  double arrival = 0.0;  ///< arrival time on the stamp clock, seconds
};

/**
 * @brief The channels between the driver and a drone.
 *
 * Operations that may wait take a Timeout (net_error.h: zero polls, negative waits without limit); the driver
 * always passes short timeouts so that its threads notice a stop request quickly. Errors are NetError values:
 * kTimeout when nothing came, kClosed when a video stream ended in order (or a replay ran out), anything else is
 * a failure the driver counts and recovers from.
 */
class Link {
 public:
  virtual ~Link() = default;

  /// The drone this link talks to (the driver accepts navdata and video from these endpoints only).
  virtual const DroneEndpoints& drone() const = 0;

  /// Sends one AT datagram to the drone's AT port. Never waits (a full send buffer is kWouldBlock).
  virtual NetStatus sendAt(const char* data, std::size_t size) = 0;

  /// Sends the navdata trigger from the navdata socket, so that the drone (re)starts navdata towards it.
  virtual NetStatus sendNavdataTrigger() = 0;

  /// Receives one navdata datagram into buffer[0, capacity), waiting up to timeout.
  virtual Result<LinkDatagram, NetError> receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                        Timeout timeout) = 0;

  /// Opens the video stream (TCP connect to the drone's video port), waiting up to timeout.
  virtual NetStatus openVideo(Timeout timeout) = 0;

  /// Reads what the video stream has, waiting up to timeout for the first byte (kClosed at the end of the stream).
  virtual Result<LinkChunk, NetError> readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) = 0;

  /// Closes the video stream (idempotent).
  virtual void closeVideo() = 0;

  /// The local end of the navdata socket (where the drone sends navdata), for status and tests.
  virtual Endpoint navdataLocalEndpoint() const = 0;

  /// The local end of the current video connection (port 0 when none).
  virtual Endpoint videoLocalEndpoint() const = 0;

  /// True when the link replays a recording: there is no drone to configure or command.
  virtual bool isReplay() const { return false; }

  /// True when a replay has delivered everything it holds (always false for a live link).
  virtual bool finished() const { return false; }
};

}  // namespace core
}  // namespace ardrone_nav
