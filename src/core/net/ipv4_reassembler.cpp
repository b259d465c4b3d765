#include "ardrone_nav/core/net/ipv4_reassembler.h"

#include <algorithm>
#include <cstring>
#include <string>

namespace ardrone_nav {
namespace core {

namespace {

// The largest IPv4 payload: a 65535-byte datagram less the minimal header.
constexpr std::uint32_t kMaxPayload = 65535 - 20;
// Offset of the flags / fragment offset field in the IPv4 header, where fragment errors are reported.
constexpr std::size_t kFragmentFieldOffset = 6;

PacketError fragmentError(PacketErrorCode code, std::size_t offset, const std::string& what, const Ipv4Packet& p) {
  return PacketError{code, offset,
                     what + " (fragment of datagram id " + std::to_string(p.identification) + " from " +
                         ipv4ToString(p.source) + " to " + ipv4ToString(p.destination) + ", bytes " +
                         std::to_string(p.fragment_offset) + ".." +
                         std::to_string(p.fragment_offset + p.payload_size) + ")"};
}

}  // namespace

Result<std::optional<Ipv4Datagram>, PacketError> Ipv4Reassembler::push(const Ipv4Packet& packet, double timestamp,
                                                                      std::size_t record) {
  if (!packet.isFragment()) {
    ++stats_.unfragmented;
    Ipv4Datagram d;
    d.source = packet.source;
    d.destination = packet.destination;
    d.identification = packet.identification;
    d.protocol = packet.protocol;
    d.ttl = packet.ttl;
    d.payload.assign(packet.payload, packet.payload + packet.payload_size);
    d.timestamp = d.first_timestamp = timestamp;
    d.record = record;
    return std::optional<Ipv4Datagram>(std::move(d));
  }

  expire(timestamp);

  // Checks that need no other fragment first.
  const std::uint32_t begin = packet.fragment_offset;
  if (packet.payload_size == 0) {
    return fragmentError(PacketErrorCode::kBadFragment, kFragmentFieldOffset, "empty IPv4 fragment", packet);
  }
  if (packet.payload_size > kMaxPayload || begin + packet.payload_size > kMaxPayload) {
    return fragmentError(PacketErrorCode::kBadFragment, kFragmentFieldOffset,
                         "IPv4 fragment reaches beyond the largest datagram (65535 bytes)", packet);
  }
  const std::uint32_t end = begin + static_cast<std::uint32_t>(packet.payload_size);
  if (packet.more_fragments && packet.payload_size % 8 != 0) {
    return fragmentError(PacketErrorCode::kBadFragment, kFragmentFieldOffset,
                         "non-final IPv4 fragment of " + std::to_string(packet.payload_size) +
                             " bytes is not a multiple of 8",
                         packet);
  }

  const Key key{packet.source, packet.destination, packet.identification, packet.protocol};
  auto it = pending_.find(key);
  if (it == pending_.end()) {
    if (pending_.size() >= options_.max_pending_datagrams && !pending_.empty()) {
      auto oldest = std::min_element(pending_.begin(), pending_.end(), [](const auto& a, const auto& b) {
        return a.second.first_timestamp < b.second.first_timestamp;
      });
      drop(oldest);  // it == end() here, so no iterator is invalidated
      ++stats_.evicted;
    }
    it = pending_.emplace(key, Pending{}).first;
    it->second.first_timestamp = timestamp;
  }
  Pending& p = it->second;

  // The end of the datagram: the last fragment fixes it, and every fragment must agree with it.
  if (!packet.more_fragments) {
    const bool data_beyond = !p.pieces.empty() && p.pieces.back().second > end;
    if ((p.total && *p.total != end) || data_beyond) {
      drop(it);
      ++stats_.rejected;
      return fragmentError(PacketErrorCode::kFragmentConflict, kFragmentFieldOffset,
                           "last IPv4 fragment ends the datagram at byte " + std::to_string(end) +
                               " but other fragments disagree",
                           packet);
    }
  } else if (p.total && end > *p.total) {
    const std::uint32_t total = *p.total;  // p dies with drop()
    drop(it);
    ++stats_.rejected;
    return fragmentError(PacketErrorCode::kFragmentConflict, kFragmentFieldOffset,
                         "IPv4 fragment reaches beyond the end (byte " + std::to_string(total) +
                             ") set by the last fragment",
                         packet);
  }

  // Overlaps must carry the same bytes; a fragment lying inside what is there already is a duplicate.
  bool duplicate = false;
  for (const auto& piece : p.pieces) {
    const std::uint32_t lo = std::max(begin, piece.first);
    const std::uint32_t hi = std::min(end, piece.second);
    if (lo >= hi) continue;
    const std::uint8_t* mine = packet.payload + (lo - begin);
    const std::uint8_t* theirs = p.data.data() + lo;
    if (std::memcmp(mine, theirs, hi - lo) != 0) {
      std::uint32_t at = lo;
      while (at < hi && packet.payload[at - begin] == p.data[at]) ++at;
      drop(it);
      ++stats_.rejected;
      return fragmentError(PacketErrorCode::kFragmentConflict, packet.header_length + (at - begin),
                           "overlapping IPv4 fragments differ at datagram byte " + std::to_string(at), packet);
    }
    if (lo == begin && hi == end) duplicate = true;
  }
  ++p.fragments;
  if (duplicate) {
    ++stats_.duplicates;
    return std::optional<Ipv4Datagram>();
  }
  ++stats_.fragments;

  if (end > p.data.size()) {
    const std::size_t growth = end - p.data.size();
    makeRoom(growth, key);  // drops only other datagrams: it and p stay valid
    p.data.resize(end);
    pending_bytes_ += growth;
  }
  std::memcpy(p.data.data() + begin, packet.payload, packet.payload_size);

  // Insert [begin, end) and merge with its neighbours (pieces stay sorted and disjoint).
  auto pos = std::lower_bound(p.pieces.begin(), p.pieces.end(), std::make_pair(begin, end));
  pos = p.pieces.insert(pos, {begin, end});
  if (pos != p.pieces.begin() && std::prev(pos)->second >= pos->first) --pos;
  while (std::next(pos) != p.pieces.end() && std::next(pos)->first <= pos->second) {
    pos->second = std::max(pos->second, std::next(pos)->second);
    p.pieces.erase(std::next(pos));
  }
  if (p.pieces.size() > options_.max_fragments_per_datagram) {
    drop(it);
    ++stats_.rejected;
    return fragmentError(PacketErrorCode::kTooManyFragments, kFragmentFieldOffset,
                         "IPv4 datagram in more than " + std::to_string(options_.max_fragments_per_datagram) +
                             " separate pieces",
                         packet);
  }
  if (!packet.more_fragments) p.total = end;
  if (begin == 0) p.ttl = packet.ttl;

  if (!p.total || p.pieces.size() != 1 || p.pieces.front().first != 0 || p.pieces.front().second != *p.total) {
    return std::optional<Ipv4Datagram>();
  }
  Ipv4Datagram d;
  d.source = packet.source;
  d.destination = packet.destination;
  d.identification = packet.identification;
  d.protocol = packet.protocol;
  d.ttl = p.ttl;
  d.payload = std::move(p.data);
  d.timestamp = timestamp;
  d.first_timestamp = p.first_timestamp;
  d.fragments = p.fragments;
  d.record = record;
  pending_bytes_ -= d.payload.size();
  pending_.erase(it);
  ++stats_.reassembled;
  return std::optional<Ipv4Datagram>(std::move(d));
}

void Ipv4Reassembler::drop(std::map<Key, Pending>::iterator it) {
  pending_bytes_ -= it->second.data.size();
  pending_.erase(it);
}

void Ipv4Reassembler::makeRoom(std::size_t incoming_bytes, const Key& keep) {
  // The datagram being extended is the newest activity: evict the others, oldest first. A single datagram may
  // exceed a limit below 64 KiB on its own; that is allowed rather than making it unreadable.
  while (pending_bytes_ + incoming_bytes > options_.max_pending_bytes) {
    auto oldest = pending_.end();
    for (auto i = pending_.begin(); i != pending_.end(); ++i) {
      if (i->first == keep) continue;
      if (oldest == pending_.end() || i->second.first_timestamp < oldest->second.first_timestamp) oldest = i;
    }
    if (oldest == pending_.end()) return;
    drop(oldest);
    ++stats_.evicted;
  }
}

void Ipv4Reassembler::expire(double now) {
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (now - it->second.first_timestamp > options_.timeout) {
      auto victim = it++;
      drop(victim);
      ++stats_.timed_out;
    } else {
      ++it;
    }
  }
}

void Ipv4Reassembler::clear() {
  stats_.evicted += pending_.size();
  pending_.clear();
  pending_bytes_ = 0;
}

}  // namespace core
}  // namespace ardrone_nav
