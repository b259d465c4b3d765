/**
 * @file tcp_reassembler.h
 * @brief TCP stream reassembly for captures: the in-order byte stream of each direction of each connection.
 *
 * A direction is its 4-tuple (source address:port -> destination address:port). Segments are placed by
 * sequence number (with wrap-around), retransmitted bytes are dropped, out-of-order segments wait for the
 * hole before them to fill. A hole that never fills (a segment missing from the capture) is declared a gap
 * when the flow holds too many bytes behind it or has waited too long in capture time, and at flush(); the
 * consumer sees a kGap event with the missing byte count and the stream goes on after it. Offsets are 64-bit
 * positions in the direction's byte stream (0 = the first byte after the SYN, or the first byte seen when the
 * capture started mid-connection).
 *
 * Overlapping segments with different bytes (which real stacks never send) resolve as the receiving host
 * would: the bytes that arrived first in sequence order win.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/packet.h"

namespace ardrone_nav {
namespace core {

/// One direction of a TCP connection.
struct TcpFlowKey {
  Endpoint source;
  Endpoint destination;
};

inline bool operator==(const TcpFlowKey& a, const TcpFlowKey& b) {
  return a.source == b.source && a.destination == b.destination;
}
inline bool operator<(const TcpFlowKey& a, const TcpFlowKey& b) {
  return a.source != b.source ? a.source < b.source : a.destination < b.destination;
}

/// What happened in a flow.
enum class TcpEventType {
  kOpen,   ///< a new stream starts at offset 0 (syn_seen tells whether its SYN was captured)
  kData,   ///< in-order bytes at stream_offset
  kGap,    ///< gap_length bytes at stream_offset are missing from the capture; the stream resumes after them
  kClose,  ///< the FIN was reached: the stream ended in order at stream_offset
  kReset,  ///< an RST ended the stream at stream_offset (bytes still waiting behind a hole are discarded)
};

/// One event of a flow, in stream order per flow.
struct TcpStreamEvent {
  TcpEventType type = TcpEventType::kData;
  TcpFlowKey flow;
  std::uint64_t stream_offset = 0;
  std::vector<std::uint8_t> data;  ///< kData only
  std::uint64_t gap_length = 0;    ///< kGap only; its record is that of the first segment after the hole
  bool syn_seen = false;           ///< kOpen only
  /// Capture time at which these bytes became readable in order: the later of their own segment's time and the
  /// time the hole before them was filled (what a reading socket would have seen).
  double timestamp = 0.0;
  std::size_t record = 0;  ///< caller's tag of the segment that made this event happen (pcap record number)
};

/// Limits of the reassembler.
struct TcpReassemblerOptions {
  std::size_t max_flows = 64;                        ///< least recently active flows are flushed and forgotten
  std::size_t max_buffered_bytes_per_flow = 4u << 20;  ///< out-of-order bytes held behind a hole
  double gap_timeout = 5.0;        ///< seconds of capture time a hole may stay open before it is declared a gap
  std::uint64_t max_jump = 1u <<30;  ///< a segment further ahead than this is not of this stream (dropped)
};

/// Counters of what the reassembler did.
struct TcpReassemblerStats {
  std::size_t segments = 0;            ///< segments pushed
  std::size_t retransmitted_bytes = 0; ///< bytes dropped because they had been delivered or were held already
  std::size_t out_of_order_segments = 0;
  std::size_t gaps = 0;
  std::uint64_t gap_bytes = 0;
  std::size_t out_of_window_segments = 0;  ///< before the stream start, beyond max_jump, or after the FIN
  std::size_t evicted_flows = 0;
};

class TcpReassembler {
 public:
  explicit TcpReassembler(const TcpReassemblerOptions& options = {}) : options_(options) {}

  /**
   * @brief Feeds one segment, in capture order, seen at capture time `timestamp`; appends the events it causes
   * (for its own flow, and for a flow it evicts) to `events`. `record` is copied into those events.
   */
  void push(const TcpSegment& segment, double timestamp, std::vector<TcpStreamEvent>& events,
            std::size_t record = 0);

  /// End of input: declares every open hole a gap, delivers what waited behind it, and forgets all flows.
  void flush(std::vector<TcpStreamEvent>& events);

  std::size_t flowCount() const { return flows_.size(); }
  /// Out-of-order bytes held over all flows.
  std::size_t bufferedBytes() const;
  const TcpReassemblerStats& stats() const { return stats_; }

 private:
  struct Held {
    std::vector<std::uint8_t> data;
    double timestamp = 0.0;
    std::size_t record = 0;
  };
  struct Flow {
    bool started = false;
    bool syn_seen = false;
    std::uint32_t base_sequence = 0;  // the sequence number of stream offset 0
    std::uint64_t next = 0;           // the next offset to deliver
    bool fin_seen = false;
    std::uint64_t fin_offset = 0;
    bool closed = false;
    std::map<std::uint64_t, Held> held;  // out-of-order segments by offset (may overlap)
    std::size_t held_bytes = 0;
    double stalled_since = 0.0;  // capture time since which a hole has blocked the held bytes
    double last_activity = 0.0;
    std::size_t last_record = 0;
  };

  void start(Flow& flow, const TcpFlowKey& key, std::uint32_t base, bool syn, double timestamp, std::size_t record,
             std::vector<TcpStreamEvent>& events);
  void deliver(Flow& flow, const TcpFlowKey& key, std::uint64_t offset, const std::uint8_t* data, std::size_t size,
               double timestamp, std::size_t record, std::vector<TcpStreamEvent>& events);
  void drainHeld(Flow& flow, const TcpFlowKey& key, double now, std::vector<TcpStreamEvent>& events);
  void skipHole(Flow& flow, const TcpFlowKey& key, double now, std::size_t record,
                std::vector<TcpStreamEvent>& events);
  void checkClose(Flow& flow, const TcpFlowKey& key, double timestamp, std::size_t record,
                  std::vector<TcpStreamEvent>& events);
  void finish(Flow& flow, const TcpFlowKey& key, std::vector<TcpStreamEvent>& events);

  TcpReassemblerOptions options_;
  std::map<TcpFlowKey, Flow> flows_;
  TcpReassemblerStats stats_;
};

}  // namespace core
}  // namespace ardrone_nav
