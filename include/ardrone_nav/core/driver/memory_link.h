/**
 * @file memory_link.h
 * @brief An in-memory Link: the driver on one side, a test's (or a benchmark's) fake drone on the other, no
 * sockets, no ports, deterministic.
 *
 * The drone side pushes navdata datagrams and video bytes with the source endpoint and arrival time of its
 * choice (spoofed sources included) and sees every AT datagram and trigger the driver sends, synchronously on the
 * driver's sender thread.
 */
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "ardrone_nav/core/driver/link.h"

namespace ardrone_nav {
namespace core {

class MemoryLink : public Link {
 public:
  using StampClock = std::function<double()>;
  using AtHandler = std::function<void(const std::string& datagram)>;
  using TriggerHandler = std::function<void()>;

  /// A link to `drone`; arrivals pushed without a time get the stamp clock's time when they are received.
  explicit MemoryLink(const DroneEndpoints& drone, StampClock stamp_clock,
                      Endpoint navdata_local = Endpoint::loopback(49554));

  // ---- drone side ------------------------------------------------------------------------------------------
  /// Called (on the driver's sender thread) with every AT datagram the driver sends.
  void setAtHandler(AtHandler handler);
  /// Called with every navdata trigger.
  void setTriggerHandler(TriggerHandler handler);
  /// Queues a navdata datagram from `source` (NaN arrival: stamped when received).
  void pushNavdata(std::vector<std::uint8_t> datagram, const Endpoint& source,
                   double arrival = std::numeric_limits<double>::quiet_NaN());
  /// Queues navdata from the drone's own navdata endpoint.
  void pushNavdata(std::vector<std::uint8_t> datagram, double arrival = std::numeric_limits<double>::quiet_NaN()) {
    pushNavdata(std::move(datagram), drone_.navdata(), arrival);
  }
  /// Queues video bytes on the current connection (dropped when no connection is open, as TCP would refuse).
  void pushVideo(const std::uint8_t* data, std::size_t size, double arrival = std::numeric_limits<double>::quiet_NaN());
  /// Ends the current video connection from the drone side (the driver then reads kClosed and reconnects).
  void closeVideoFromDrone();
  /// Whether openVideo() succeeds (false: connection refused).
  void setVideoAvailable(bool available);
  /// Number of video connections the driver has opened so far.
  std::uint64_t videoConnections() const;
  /// True while the driver holds a video connection.
  bool videoConnected() const;

  // ---- Link -------------------------------------------------------------------------------------------------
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
  struct Datagram {
    std::vector<std::uint8_t> bytes;
    Endpoint source;
    double arrival;
  };
  struct Chunk {
    std::vector<std::uint8_t> bytes;
    std::size_t consumed = 0;
    double arrival;
    bool end_of_stream = false;
  };

  DroneEndpoints drone_;
  StampClock stamp_clock_;
  Endpoint navdata_local_;

  std::mutex handler_mutex_;
  AtHandler at_handler_;
  TriggerHandler trigger_handler_;

  std::mutex navdata_mutex_;
  std::condition_variable navdata_cv_;
  std::deque<Datagram> navdata_;

  mutable std::mutex video_mutex_;
  std::condition_variable video_cv_;
  std::deque<Chunk> video_;
  bool video_available_ = true;
  bool video_open_ = false;
  std::uint64_t video_connections_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
