/**
 * @file session_link.h
 * @brief Recorded sessions: RecordingLink writes what another Link carries to a pcap file, ReplayLink plays a
 * pcap back to the driver as if a drone were there.
 *
 * The recording format is the ordinary pcap of a drone's link (Wireshark and tcpdump read it): navdata and the
 * triggers as UDP datagrams, AT commands as UDP datagrams, video as a TCP stream per connection (SYN, data
 * segments, FIN), every record stamped with the stamp-clock time at which the driver saw it. ReplayLink reads the
 * same files and also real captures taken with `tcpdump -w` next to a drone (any link layer the net module
 * decodes; fragmented full-mode navdata is reassembled, video TCP streams are reassembled per connection).
 */
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "ardrone_nav/core/driver/link.h"
#include "ardrone_nav/core/net/pcap_writer.h"

namespace ardrone_nav {
namespace core {

class CaptureReader;

/// Options of a RecordingLink.
struct RecordingOptions {
  /// The laptop's address written into the records; 0 = the navdata socket's bound address, or when that is
  /// "any", 127.0.0.1 for a drone on loopback and 192.168.1.2 (the drone's first DHCP lease) otherwise.
  std::uint32_t client_address = 0;
  LinkType link_type = LinkType::kEthernet;
};

/**
 * @brief A Link that forwards to another Link and records every datagram and video chunk into a pcap.
 *
 * Records are written as they pass (the writer is shared by the driver's three threads under a mutex); a write
 * failure is counted and does not disturb the link.
 */
class RecordingLink : public Link {
 public:
  using StampClock = std::function<double()>;

  /// Records `inner` into the file at `path` (created or truncated).
  static Result<std::unique_ptr<RecordingLink>, NetError> open(std::unique_ptr<Link> inner, const std::string& path,
                                                               StampClock stamp_clock,
                                                               const RecordingOptions& options = {});
  /// Records `inner` into memory (see bytes()), for tests.
  static std::unique_ptr<RecordingLink> inMemory(std::unique_ptr<Link> inner, StampClock stamp_clock,
                                                 const RecordingOptions& options = {});
  ~RecordingLink() override;

  /// The pcap written so far (in-memory recordings only).
  std::vector<std::uint8_t> bytes() const;
  /// Records written and records that could not be written.
  std::uint64_t records() const;
  std::uint64_t writeErrors() const;
  /// Flushes the file.
  NetStatus flush();

  const DroneEndpoints& drone() const override { return inner_->drone(); }
  NetStatus sendAt(const char* data, std::size_t size) override;
  NetStatus sendNavdataTrigger() override;
  Result<LinkDatagram, NetError> receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                Timeout timeout) override;
  NetStatus openVideo(Timeout timeout) override;
  Result<LinkChunk, NetError> readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) override;
  void closeVideo() override;
  Endpoint navdataLocalEndpoint() const override { return inner_->navdataLocalEndpoint(); }
  Endpoint videoLocalEndpoint() const override { return inner_->videoLocalEndpoint(); }
  bool isReplay() const override { return inner_->isReplay(); }
  bool finished() const override { return inner_->finished(); }

 private:
  RecordingLink(std::unique_ptr<Link> inner, PcapWriter writer, StampClock stamp_clock,
                const RecordingOptions& options);
  Endpoint client(std::uint16_t port) const;
  void writeUdp(double t, const Endpoint& from, const Endpoint& to, const std::uint8_t* data, std::size_t size);
  void writeTcp(double t, std::uint8_t flags, const std::uint8_t* data, std::size_t size);
  void endVideoStream(double t);

  std::unique_ptr<Link> inner_;
  StampClock stamp_clock_;
  RecordingOptions options_;
  mutable std::mutex writer_mutex_;
  PcapWriter writer_;
  std::uint64_t write_errors_ = 0;
  std::uint16_t ip_id_ = 1;
  // The current video connection as recorded (video thread state, written under writer_mutex_).
  bool video_recording_ = false;
  Endpoint video_client_;
  std::uint32_t video_seq_ = 0;
};

/// Options of a ReplayLink.
struct ReplayOptions {
  /// Playback speed relative to the recording: 1 = as recorded, 2 = twice as fast, 0 = as fast as the driver
  /// reads (channels then lose their relative timing).
  double speed = 1.0;
  /// Added to every recorded time to make the arrival times the driver sees.
  double time_shift = 0.0;
  /// When finite, replaces time_shift so that the first replayed item arrives at this time (e.g. ROS time now).
  double start_at = std::numeric_limits<double>::quiet_NaN();
};

/// What a ReplayLink found in its capture.
struct ReplayContents {
  std::size_t navdata_datagrams = 0;  ///< datagrams towards the client's navdata socket (any source)
  std::size_t video_connections = 0;
  std::uint64_t video_bytes = 0;
  std::size_t at_datagrams = 0;       ///< recorded commands (not replayed: there is no drone)
  double first_time = 0.0;            ///< recorded time of the first replayed item
  double last_time = 0.0;
  Endpoint client_navdata;            ///< the laptop's navdata endpoint found in the capture
};

/**
 * @brief Replays a recorded session: the navdata datagrams sent to the client's navdata socket (spoofed ones
 * included, so the driver's filter is exercised) and the video connections from the drone's video port, each at
 * its recorded time scaled by `speed`. Commands go nowhere (counted).
 *
 * The client's navdata endpoint is the source of the navdata triggers in the capture, or else the destination
 * of the first datagram from the drone's navdata port. Pacing starts at the first call of either channel.
 */
class ReplayLink : public Link {
 public:
  static Result<std::unique_ptr<ReplayLink>, NetError> open(const std::string& path, const DroneEndpoints& drone,
                                                            const ReplayOptions& options = {});
  static Result<std::unique_ptr<ReplayLink>, NetError> openMemory(std::vector<std::uint8_t> capture,
                                                                  const DroneEndpoints& drone,
                                                                  const ReplayOptions& options = {});

  const ReplayContents& contents() const { return contents_; }
  /// AT datagrams the driver tried to send during the replay.
  std::uint64_t commandsDiscarded() const;

  const DroneEndpoints& drone() const override { return drone_; }
  NetStatus sendAt(const char* data, std::size_t size) override;
  NetStatus sendNavdataTrigger() override;
  Result<LinkDatagram, NetError> receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                Timeout timeout) override;
  NetStatus openVideo(Timeout timeout) override;
  Result<LinkChunk, NetError> readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) override;
  void closeVideo() override;
  Endpoint navdataLocalEndpoint() const override { return contents_.client_navdata; }
  Endpoint videoLocalEndpoint() const override;
  bool isReplay() const override { return true; }
  bool finished() const override;

 private:
  struct Item {
    double time = 0.0;
    Endpoint source;
    std::vector<std::uint8_t> bytes;
  };
  struct Connection {
    Endpoint client;
    std::vector<Item> chunks;
  };

  ReplayLink(const DroneEndpoints& drone, const ReplayOptions& options) : drone_(drone), options_(options) {}
  static Result<std::unique_ptr<ReplayLink>, NetError> load(std::unique_ptr<ReplayLink> link,
                                                            CaptureReader& reader);
  /// Waits (up to timeout) until `time` is due; false on timeout.
  bool waitUntilDue(double time, Timeout timeout);
  double elapsedRecordedTime();

  DroneEndpoints drone_;
  ReplayOptions options_;
  ReplayContents contents_;
  std::vector<Item> navdata_;
  std::vector<Connection> connections_;

  mutable std::mutex mutex_;  // pacing origin, progress counters read by finished()
  bool started_ = false;
  double start_steady_ = 0.0;
  std::size_t next_navdata_ = 0;        // navdata thread
  std::size_t next_connection_ = 0;     // video thread: the connection openVideo() opens next
  bool connection_open_ = false;
  std::size_t current_connection_ = 0;
  std::size_t next_chunk_ = 0;
  std::size_t chunk_offset_ = 0;
  std::uint64_t commands_discarded_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
