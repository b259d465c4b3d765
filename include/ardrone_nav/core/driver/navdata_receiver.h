/**
 * @file navdata_receiver.h
 * @brief From a received navdata datagram to a stamped, decoded sample: the source check (security), decoding,
 * the sequence rule, the drone-clock mapping.
 *
 * Drops, each counted: datagrams from anyone but the drone's navdata endpoint (spoofing from the drone's open
 * Wi-Fi or another local process), truncated datagrams, undecodable ones (bad magic, checksum, layout), and
 * packets whose sequence number does not increase (duplicates, reordering). A sequence that restarts after a
 * silence longer than sequence_reset_gap is a drone that rebooted: accepted, and the clock mapping restarts.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "ardrone_nav/core/driver/clock_sync.h"
#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/protocol/navdata.h"

namespace ardrone_nav {
namespace core {

/// Settings of the receiver.
struct NavdataReceiverOptions {
  Endpoint expected_source;          ///< the drone's navdata endpoint; everything else is dropped
  NavdataDecodeOptions decode;       ///< defaults: checksum verified and required
  double sequence_reset_gap = 1.0;   ///< s (stamp clock) of silence after which a lower sequence is a restart
  ClockSyncOptions clock;
};

/// What the receiver counted.
struct NavdataCounters {
  std::uint64_t datagrams = 0;      ///< everything that arrived on the navdata socket
  std::uint64_t accepted = 0;       ///< samples produced
  std::uint64_t spoofed = 0;        ///< from another address or port than the drone's navdata endpoint
  std::uint64_t truncated = 0;      ///< longer than the receive buffer
  std::uint64_t malformed = 0;      ///< not decodable (see last_error)
  std::uint64_t checksum_errors = 0;  ///< of the malformed, those with a checksum mismatch
  std::uint64_t out_of_order = 0;   ///< sequence not increasing (dropped)
  std::uint64_t sequence_restarts = 0;
  std::uint64_t lost = 0;           ///< sequence numbers skipped (packets the link lost)
  std::uint64_t without_time = 0;   ///< accepted without the time option: stamped at arrival
  std::uint64_t bootstrap = 0;      ///< accepted in bootstrap mode (header only)
  std::string last_error;           ///< the latest decoder message
};

/// One accepted packet.
struct NavdataSample {
  const NavdataPacket* packet = nullptr;  ///< valid until the next process() call
  double stamp = 0.0;       ///< s, stamp clock: the mapped drone time (or the arrival without a time option)
  double arrival = 0.0;     ///< s, stamp clock
  double drone_time = -1.0; ///< s, unwrapped drone clock (< 0 without a time option)
  bool stamped_from_drone_clock = false;
};

class NavdataReceiver {
 public:
  explicit NavdataReceiver(const NavdataReceiverOptions& options);
  // The sample points into the receiver: a copy would point into the original.
  NavdataReceiver(const NavdataReceiver&) = delete;
  NavdataReceiver& operator=(const NavdataReceiver&) = delete;

  /**
   * @brief Processes one datagram.
   * @param original_size the datagram's size on the wire (> size when the buffer truncated it)
   * @return the sample, or nullptr when the datagram was dropped (and counted)
   */
  const NavdataSample* process(const std::uint8_t* data, std::size_t size, std::size_t original_size,
                               const Endpoint& source, double arrival);

  const NavdataCounters& counters() const { return counters_; }
  const ClockMapping& clockMapping() const { return clock_.mapping(); }
  const ClockSync& clock() const { return clock_; }
  /// The latest accepted packet's header sequence (0: none yet).
  std::uint32_t lastSequence() const { return last_sequence_; }

 private:
  NavdataReceiverOptions options_;
  NavdataCounters counters_;
  NavdataPacket packet_;
  NavdataSample sample_;
  NavdataError error_;
  ClockSync clock_;
  DroneClockUnwrapper unwrapper_;
  bool have_sequence_ = false;
  std::uint32_t last_sequence_ = 0;
  double last_arrival_ = 0.0;
};

}  // namespace core
}  // namespace ardrone_nav
