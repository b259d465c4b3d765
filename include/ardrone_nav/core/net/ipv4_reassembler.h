/**
 * @file ipv4_reassembler.h
 * @brief IPv4 fragment reassembly for captures: a full-mode navdata datagram (2120 bytes) exceeds the 1500-byte
 * MTU and arrives as two fragments.
 *
 * Fragments are grouped by (source, destination, identification, protocol), may come in any order and may be
 * duplicated; overlapping fragments must agree byte for byte (a conflicting overlap is how teardrop-style attacks
 * and broken captures look, and silently picking one version would hide it). Memory is bounded: a limit on
 * pending datagrams and on their bytes (the oldest are evicted first), and a timeout in capture time after which
 * an incomplete datagram is dropped. Drops and evictions are counted in stats(), not reported as errors: they are
 * what a receiving host would do too.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// A complete IPv4 datagram (reassembled, or a packet that was never fragmented); it owns its payload.
struct Ipv4Datagram {
  std::uint32_t source = 0;       ///< host byte order
  std::uint32_t destination = 0;  ///< host byte order
  std::uint16_t identification = 0;
  std::uint8_t protocol = 0;
  std::uint8_t ttl = 0;            ///< of the first fragment
  std::vector<std::uint8_t> payload;  ///< the IP payload (UDP/TCP header and data)
  double timestamp = 0.0;          ///< capture time of the fragment that completed it (when a host could read it)
  double first_timestamp = 0.0;    ///< capture time of its first fragment to arrive
  std::size_t fragments = 1;       ///< fragments received, duplicates included (1 when not fragmented)
  std::size_t record = 0;          ///< caller's tag of the completing fragment (CaptureReader: pcap record number)
};

/// Limits of the reassembler.
struct Ipv4ReassemblerOptions {
  std::size_t max_pending_datagrams = 64;
  std::size_t max_pending_bytes = 4u << 20;
  std::size_t max_fragments_per_datagram = 1024;  ///< pieces after merging; 64 KiB / 8-byte pieces is 8192
  double timeout = 30.0;  ///< seconds of capture time (Linux's ipfrag_time default)
};

/// Counters of what the reassembler did, for reports and tests.
struct Ipv4ReassemblerStats {
  std::size_t unfragmented = 0;   ///< packets passed through whole
  std::size_t fragments = 0;      ///< fragments accepted
  std::size_t duplicates = 0;     ///< fragments whose bytes were all there already
  std::size_t reassembled = 0;    ///< datagrams completed from fragments
  std::size_t timed_out = 0;      ///< incomplete datagrams dropped by the timeout
  std::size_t evicted = 0;        ///< incomplete datagrams dropped to stay within the limits
  std::size_t rejected = 0;       ///< datagrams dropped because a fragment was malformed or conflicting
};

class Ipv4Reassembler {
 public:
  explicit Ipv4Reassembler(const Ipv4ReassemblerOptions& options = {}) : options_(options) {}

  /**
   * @brief Adds one packet seen at capture time `timestamp`.
   * @return the complete datagram when this packet completes one (or is not a fragment), nothing while the
   * datagram is still incomplete, or an error when the fragment is malformed or conflicts with the fragments
   * already held (that datagram is then dropped; the error's offset is in the IP packet).
   */
  Result<std::optional<Ipv4Datagram>, PacketError> push(const Ipv4Packet& packet, double timestamp,
                                                       std::size_t record = 0);

  /// Drops the incomplete datagrams whose first fragment is older than the timeout at `now`.
  void expire(double now);

  std::size_t pendingDatagrams() const { return pending_.size(); }
  std::size_t pendingBytes() const { return pending_bytes_; }
  const Ipv4ReassemblerStats& stats() const { return stats_; }
  /// Forgets every incomplete datagram (counted as evicted).
  void clear();

 private:
  using Key = std::tuple<std::uint32_t, std::uint32_t, std::uint16_t, std::uint8_t>;
  struct Pending {
    std::vector<std::uint8_t> data;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pieces;  // received [begin, end), sorted and merged
    std::optional<std::uint32_t> total;                           // known once the last fragment came
    std::uint8_t ttl = 0;
    double first_timestamp = 0.0;
    std::size_t fragments = 0;
  };

  void drop(std::map<Key, Pending>::iterator it);
  void makeRoom(std::size_t incoming_bytes, const Key& keep);

  Ipv4ReassemblerOptions options_;
  std::map<Key, Pending> pending_;
  std::size_t pending_bytes_ = 0;
  Ipv4ReassemblerStats stats_;
};

}  // namespace core
}  // namespace ardrone_nav
