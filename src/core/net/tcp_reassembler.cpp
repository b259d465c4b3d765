#include "ardrone_nav/core/net/tcp_reassembler.h"

#include <algorithm>
#include <iterator>
#include <utility>

namespace ardrone_nav {
namespace core {

void TcpReassembler::push(const TcpSegment& segment, double timestamp, std::vector<TcpStreamEvent>& events,
                          std::size_t record) {
  ++stats_.segments;
  const TcpFlowKey key{segment.source, segment.destination};
  auto it = flows_.find(key);
  if (it == flows_.end()) {
    if (segment.has(kTcpRst)) return;  // resets a stream we never saw: nothing to end
    if (flows_.size() >= options_.max_flows && !flows_.empty()) {
      // Prefer forgetting a flow that has ended; otherwise the one idle the longest.
      auto victim = flows_.begin();
      for (auto i = flows_.begin(); i != flows_.end(); ++i) {
        const bool better = i->second.closed != victim->second.closed
                                ? i->second.closed
                                : i->second.last_activity < victim->second.last_activity;
        if (better) victim = i;
      }
      finish(victim->second, victim->first, events);
      flows_.erase(victim);
      ++stats_.evicted_flows;
    }
    it = flows_.emplace(key, Flow{}).first;
  }
  Flow& f = it->second;
  f.last_activity = timestamp;
  f.last_record = record;

  const bool syn = segment.has(kTcpSyn);
  if (syn) {
    const std::uint32_t base = segment.sequence + 1;  // the SYN itself takes one sequence number
    if (!f.started) {
      start(f, key, base, true, timestamp, record, events);
    } else if (!(f.syn_seen && base == f.base_sequence)) {
      // A SYN with a new initial sequence number: the 4-tuple was reused for a new connection.
      finish(f, key, events);
      f = Flow{};
      f.last_activity = timestamp;
      f.last_record = record;
      start(f, key, base, true, timestamp, record, events);
    }
  } else if (!f.started) {
    // The capture began mid-connection: the first segment seen defines offset 0.
    start(f, key, segment.sequence, false, timestamp, record, events);
  }

  // Where the payload goes, unwrapping the 32-bit sequence around the next expected byte.
  const std::uint32_t data_sequence = segment.sequence + (syn ? 1u : 0u);
  const auto delta =
      static_cast<std::int32_t>(data_sequence - (f.base_sequence + static_cast<std::uint32_t>(f.next)));
  const std::int64_t offset = static_cast<std::int64_t>(f.next) + delta;
  const auto next = static_cast<std::int64_t>(f.next);

  if (segment.has(kTcpRst)) {
    TcpStreamEvent e;
    e.type = TcpEventType::kReset;
    e.flow = key;
    e.stream_offset = f.next;
    e.timestamp = timestamp;
    e.record = record;
    events.push_back(std::move(e));
    flows_.erase(it);
    return;
  }

  const auto size = static_cast<std::int64_t>(segment.payload_size);
  if (segment.has(kTcpFin) && !f.fin_seen && offset + size >= next) {
    f.fin_seen = true;
    f.fin_offset = static_cast<std::uint64_t>(offset + size);
    if (f.held.empty() && f.fin_offset > f.next) f.stalled_since = timestamp;
  }

  if (size > 0) {
    if (offset + size <= next) {
      stats_.retransmitted_bytes += segment.payload_size;
    } else if (f.closed || (f.fin_seen && offset >= static_cast<std::int64_t>(f.fin_offset)) ||
               offset - next > static_cast<std::int64_t>(options_.max_jump)) {
      ++stats_.out_of_window_segments;
    } else {
      const std::int64_t begin = std::max(offset, next);
      const auto trim = static_cast<std::size_t>(begin - offset);
      stats_.retransmitted_bytes += trim;
      const std::uint8_t* data = segment.payload + trim;
      const std::size_t n = segment.payload_size - trim;
      if (begin == next) {
        deliver(f, key, f.next, data, n, timestamp, record, events);
        drainHeld(f, key, timestamp, events);
      } else {
        ++stats_.out_of_order_segments;
        if (f.held.empty()) f.stalled_since = timestamp;
        auto& held = f.held[static_cast<std::uint64_t>(begin)];
        if (held.data.size() < n) {  // same start as a held segment: keep the longer one
          stats_.retransmitted_bytes += held.data.size();
          f.held_bytes += n - held.data.size();
          held.data.assign(data, data + n);
          held.timestamp = timestamp;
          held.record = record;
        } else {
          stats_.retransmitted_bytes += n;
        }
        while (f.held_bytes > options_.max_buffered_bytes_per_flow) skipHole(f, key, timestamp, record, events);
      }
    }
  }

  while ((!f.held.empty() || (f.fin_seen && !f.closed && f.next < f.fin_offset)) &&
         timestamp - f.stalled_since > options_.gap_timeout) {
    skipHole(f, key, timestamp, record, events);
  }
  checkClose(f, key, timestamp, record, events);
}

void TcpReassembler::start(Flow& flow, const TcpFlowKey& key, std::uint32_t base, bool syn, double timestamp,
                           std::size_t record, std::vector<TcpStreamEvent>& events) {
  flow.started = true;
  flow.syn_seen = syn;
  flow.base_sequence = base;
  flow.next = 0;
  TcpStreamEvent e;
  e.type = TcpEventType::kOpen;
  e.flow = key;
  e.syn_seen = syn;
  e.timestamp = timestamp;
  e.record = record;
  events.push_back(std::move(e));
}

void TcpReassembler::deliver(Flow& flow, const TcpFlowKey& key, std::uint64_t offset, const std::uint8_t* data,
                             std::size_t size, double timestamp, std::size_t record,
                             std::vector<TcpStreamEvent>& events) {
  if (flow.fin_seen) {
    // Bytes after the FIN are not part of the stream.
    if (offset >= flow.fin_offset) return;
    size = static_cast<std::size_t>(std::min<std::uint64_t>(size, flow.fin_offset - offset));
  }
  if (size == 0) return;
  TcpStreamEvent e;
  e.type = TcpEventType::kData;
  e.flow = key;
  e.stream_offset = offset;
  e.data.assign(data, data + size);
  e.timestamp = timestamp;
  e.record = record;
  events.push_back(std::move(e));
  flow.next = offset + size;
}

void TcpReassembler::drainHeld(Flow& flow, const TcpFlowKey& key, double now, std::vector<TcpStreamEvent>& events) {
  bool progressed = false;
  while (!flow.held.empty() && flow.held.begin()->first <= flow.next) {
    auto node = flow.held.extract(flow.held.begin());
    Held& h = node.mapped();
    flow.held_bytes -= h.data.size();
    const std::uint64_t begin = node.key();
    const std::uint64_t end = begin + h.data.size();
    if (end <= flow.next) {
      stats_.retransmitted_bytes += h.data.size();
      continue;
    }
    const auto trim = static_cast<std::size_t>(flow.next - begin);
    stats_.retransmitted_bytes += trim;
    deliver(flow, key, flow.next, h.data.data() + trim, h.data.size() - trim, std::max(h.timestamp, now), h.record,
            events);
    progressed = true;
    if (flow.fin_seen && flow.next >= flow.fin_offset) break;
  }
  if (flow.fin_seen && flow.next >= flow.fin_offset) {
    // Whatever is still held lies after the FIN.
    flow.held.clear();
    flow.held_bytes = 0;
  }
  // The hole now blocking the held bytes (if any) starts its wait now.
  if (progressed) flow.stalled_since = now;
}

void TcpReassembler::skipHole(Flow& flow, const TcpFlowKey& key, double now, std::size_t record,
                              std::vector<TcpStreamEvent>& events) {
  std::uint64_t resume;
  if (!flow.held.empty()) {
    resume = flow.held.begin()->first;
  } else if (flow.fin_seen && flow.next < flow.fin_offset) {
    resume = flow.fin_offset;
  } else {
    return;
  }
  if (flow.fin_seen) resume = std::min(resume, flow.fin_offset);
  if (resume > flow.next) {
    TcpStreamEvent e;
    e.type = TcpEventType::kGap;
    e.flow = key;
    e.stream_offset = flow.next;
    e.gap_length = resume - flow.next;
    e.timestamp = now;
    e.record = flow.held.empty() ? record : flow.held.begin()->second.record;
    events.push_back(std::move(e));
    ++stats_.gaps;
    stats_.gap_bytes += resume - flow.next;
    flow.next = resume;
  }
  flow.stalled_since = now;
  drainHeld(flow, key, now, events);
}

void TcpReassembler::checkClose(Flow& flow, const TcpFlowKey& key, double timestamp, std::size_t record,
                                std::vector<TcpStreamEvent>& events) {
  if (!flow.fin_seen || flow.closed || flow.next < flow.fin_offset) return;
  flow.closed = true;
  flow.held.clear();
  flow.held_bytes = 0;
  TcpStreamEvent e;
  e.type = TcpEventType::kClose;
  e.flow = key;
  e.stream_offset = flow.fin_offset;
  e.timestamp = timestamp;
  e.record = record;
  events.push_back(std::move(e));
}

void TcpReassembler::finish(Flow& flow, const TcpFlowKey& key, std::vector<TcpStreamEvent>& events) {
  const double now = flow.last_activity;
  while (!flow.held.empty() || (flow.fin_seen && !flow.closed && flow.next < flow.fin_offset)) {
    const std::uint64_t before = flow.next;
    const std::size_t held_before = flow.held.size();
    skipHole(flow, key, now, flow.last_record, events);
    if (flow.next == before && flow.held.size() == held_before) break;  // cannot happen; guards the loop
  }
  checkClose(flow, key, now, flow.last_record, events);
}

void TcpReassembler::flush(std::vector<TcpStreamEvent>& events) {
  for (auto& [key, flow] : flows_) finish(flow, key, events);
  flows_.clear();
}

std::size_t TcpReassembler::bufferedBytes() const {
  std::size_t n = 0;
  for (const auto& kv : flows_) n += kv.second.held_bytes;
  return n;
}

}  // namespace core
}  // namespace ardrone_nav
