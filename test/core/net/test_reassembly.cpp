// The IPv4 fragment reassembler and the TCP stream reassembler on their own: limits, timeouts, malformed
// fragments, and the TCP cases a capture throws at a reader (reordering, retransmission, wrap-around, gaps,
// SYN/FIN/RST, reused 4-tuples, many flows).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "ardrone_nav/core/net/ipv4_reassembler.h"
#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"
#include "capture_fixtures.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::test;

namespace {

// A fragment as the reassembler sees it, over a buffer the test keeps alive.
struct Fragment {
  std::vector<std::uint8_t> bytes;
  Ipv4Packet packet() const {
    auto p = parseIpv4(bytes.data(), bytes.size());
    EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
    return p.value();
  }
};

Fragment fragment(std::uint16_t id, const std::vector<std::uint8_t>& payload, std::uint32_t offset, std::size_t n,
                  bool more) {
  Ipv4HeaderFields h = udpHeader(kDroneNavdata, kClient, id);
  return Fragment{buildIpv4Fragment(h, payload.data() + offset, n, offset, more)};
}

// A raw fragment whose payload length the builder would not produce (misaligned, empty).
Fragment rawFragment(std::uint16_t id, std::size_t n, std::uint32_t offset, bool more) {
  std::vector<std::uint8_t> data(n, 0x5a);
  Ipv4HeaderFields h = udpHeader(kDroneNavdata, kClient, id);
  return Fragment{buildIpv4Fragment(h, data.data(), n, offset, more)};
}

}  // namespace

TEST(Ipv4Reassembler, UnfragmentedPacketsPassThrough) {
  Ipv4Reassembler r;
  auto bytes = udpPackets(kDroneNavdata, kClient, patternBytes(100, 1), 1)[0];
  auto p = parseIpv4(bytes.data(), bytes.size());
  ASSERT_TRUE(p.ok());
  auto d = r.push(p.value(), 5.0, 42);
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d.value().has_value());
  EXPECT_EQ(d.value()->payload.size(), 108u);
  EXPECT_EQ(d.value()->record, 42u);
  EXPECT_EQ(d.value()->fragments, 1u);
  EXPECT_EQ(r.stats().unfragmented, 1u);
  EXPECT_EQ(r.pendingDatagrams(), 0u);
}

TEST(Ipv4Reassembler, ManySmallFragmentsInAnyOrder) {
  const auto payload = patternBytes(8 * 50 + 3, 2);
  std::vector<Fragment> frags;
  for (std::uint32_t at = 0; at < payload.size(); at += 8) {
    const std::size_t n = std::min<std::size_t>(8, payload.size() - at);
    frags.push_back(fragment(9, payload, at, n, at + n < payload.size()));
  }
  std::mt19937 rng(3);
  std::shuffle(frags.begin(), frags.end(), rng);
  Ipv4Reassembler r;
  std::optional<Ipv4Datagram> done;
  for (std::size_t i = 0; i < frags.size(); ++i) {
    auto d = r.push(frags[i].packet(), 1.0 + 0.001 * static_cast<double>(i));
    ASSERT_TRUE(d.ok()) << d.error().message;
    if (d.value()) {
      EXPECT_EQ(i, frags.size() - 1);
      done = std::move(d.value());
    }
  }
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->payload, payload);
  EXPECT_EQ(done->fragments, frags.size());
  EXPECT_DOUBLE_EQ(done->first_timestamp, 1.0);
  EXPECT_EQ(r.pendingBytes(), 0u);
}

TEST(Ipv4Reassembler, IncompleteDatagramsTimeOut) {
  Ipv4ReassemblerOptions o;
  o.timeout = 2.0;
  Ipv4Reassembler r(o);
  const auto payload = patternBytes(3000, 4);
  ASSERT_TRUE(r.push(fragment(1, payload, 0, 1480, true).packet(), 10.0).ok());
  EXPECT_EQ(r.pendingDatagrams(), 1u);
  r.expire(11.9);
  EXPECT_EQ(r.pendingDatagrams(), 1u);
  // The rest arrives too late: the first part was dropped, so the datagram never completes.
  auto late = r.push(fragment(1, payload, 1480, 1520, false).packet(), 12.5);
  ASSERT_TRUE(late.ok());
  EXPECT_FALSE(late.value().has_value());
  EXPECT_EQ(r.stats().timed_out, 1u);
}

TEST(Ipv4Reassembler, PendingCountAndBytesAreBounded) {
  Ipv4ReassemblerOptions o;
  o.max_pending_datagrams = 4;
  o.max_pending_bytes = 5000;
  Ipv4Reassembler r(o);
  const auto payload = patternBytes(3000, 5);
  for (std::uint16_t id = 0; id < 20; ++id) {
    ASSERT_TRUE(r.push(fragment(id, payload, 0, 1480, true).packet(), id).ok());
    EXPECT_LE(r.pendingDatagrams(), 4u);
    EXPECT_LE(r.pendingBytes(), 5000u);
  }
  EXPECT_EQ(r.pendingDatagrams(), 3u);  // 3 x 1480 fits in 5000
  EXPECT_EQ(r.stats().evicted, 17u);
  // The newest datagram is the one kept: it completes.
  auto d = r.push(fragment(19, payload, 1480, 1520, false).packet(), 20.0);
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d.value().has_value());
  EXPECT_EQ(d.value()->payload, payload);
}

TEST(Ipv4Reassembler, MalformedFragmentsAreTypedErrors) {
  Ipv4Reassembler r;
  auto misaligned = r.push(rawFragment(1, 13, 0, true).packet(), 0.0);
  ASSERT_FALSE(misaligned.ok());
  EXPECT_EQ(misaligned.error().code, PacketErrorCode::kBadFragment);
  EXPECT_NE(misaligned.error().message.find("multiple of 8"), std::string::npos) << misaligned.error().message;

  auto empty = r.push(rawFragment(2, 0, 8, true).packet(), 0.0);
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.error().code, PacketErrorCode::kBadFragment);

  auto beyond = r.push(rawFragment(3, 100, 65528, false).packet(), 0.0);
  ASSERT_FALSE(beyond.ok());
  EXPECT_EQ(beyond.error().code, PacketErrorCode::kBadFragment);
  EXPECT_EQ(r.pendingDatagrams(), 0u);
}

TEST(Ipv4Reassembler, FragmentsDisagreeingOnTheEndAreConflicts) {
  const auto payload = patternBytes(3000, 6);
  {
    Ipv4Reassembler r;
    ASSERT_TRUE(r.push(fragment(1, payload, 1480, 1000, false).packet(), 0.0).ok());  // ends at 2480
    auto other_end = r.push(fragment(1, payload, 1480, 1520, false).packet(), 0.0);  // ends at 3000
    ASSERT_FALSE(other_end.ok());
    EXPECT_EQ(other_end.error().code, PacketErrorCode::kFragmentConflict);
    EXPECT_EQ(r.pendingDatagrams(), 0u);
    EXPECT_EQ(r.stats().rejected, 1u);
  }
  {
    Ipv4Reassembler r;
    ASSERT_TRUE(r.push(fragment(1, payload, 8, 992, false).packet(), 0.0).ok());  // "last" ends at 1000 ...
    ASSERT_FALSE(r.push(fragment(1, payload, 0, 1480, true).packet(), 0.0).ok());  // ... but this goes on
  }
  {
    Ipv4Reassembler r;
    ASSERT_TRUE(r.push(fragment(1, payload, 1480, 800, true).packet(), 0.0).ok());  // data up to 2280
    ASSERT_FALSE(r.push(fragment(1, payload, 8, 1472, false).packet(), 0.0).ok());  // "ends" at 1480
  }
}

TEST(Ipv4Reassembler, TooManyPiecesIsAnError) {
  Ipv4ReassemblerOptions o;
  o.max_fragments_per_datagram = 8;
  Ipv4Reassembler r(o);
  const auto payload = patternBytes(400, 7);
  Result<std::optional<Ipv4Datagram>, PacketError> last = std::optional<Ipv4Datagram>();
  // Every other 8-byte piece: none merge.
  for (std::uint32_t at = 0; at < 400 && last.ok(); at += 16) {
    last = r.push(fragment(5, payload, at, 8, true).packet(), 0.0);
  }
  ASSERT_FALSE(last.ok());
  EXPECT_EQ(last.error().code, PacketErrorCode::kTooManyFragments);
  EXPECT_EQ(r.pendingDatagrams(), 0u);
}

// ----- TCP ---------------------------------------------------------------------------------------------------

namespace {

struct TcpHarness {
  TcpReassembler tcp;
  std::vector<TcpStreamEvent> events;
  std::vector<std::vector<std::uint8_t>> keep;  // segment buffers must outlive parseTcp's views

  explicit TcpHarness(TcpReassemblerOptions o = {}) : tcp(o) {}

  void push(const Endpoint& src, const Endpoint& dst, std::uint32_t seq, std::uint8_t flags,
            const std::vector<std::uint8_t>& payload, double t = 0.0) {
    keep.push_back(buildTcp(src, dst, seq, 0, flags, payload.data(), payload.size()));
    auto s = parseTcp(src.address, dst.address, keep.back().data(), keep.back().size());
    ASSERT_TRUE(s.ok());
    tcp.push(s.value(), t, events);
  }
  void push(std::uint32_t seq, std::uint8_t flags, const std::vector<std::uint8_t>& payload, double t = 0.0) {
    push(kDroneVideo, kClient, seq, flags, payload, t);
  }

  // The data of one flow with gaps filled by 0xEE bytes; checks that offsets are contiguous.
  std::vector<std::uint8_t> stream(const TcpFlowKey& key) {
    std::vector<std::uint8_t> out;
    for (const auto& e : events) {
      if (!(e.flow == key)) continue;
      if (e.type == TcpEventType::kOpen) out.clear();
      if (e.type == TcpEventType::kData) {
        EXPECT_EQ(e.stream_offset, out.size());
        out.insert(out.end(), e.data.begin(), e.data.end());
      }
      if (e.type == TcpEventType::kGap) {
        EXPECT_EQ(e.stream_offset, out.size());
        out.insert(out.end(), e.gap_length, 0xee);
      }
    }
    return out;
  }
  std::vector<std::uint8_t> stream() { return stream(TcpFlowKey{kDroneVideo, kClient}); }

  std::size_t count(TcpEventType type) const {
    std::size_t n = 0;
    for (const auto& e : events) n += e.type == type;
    return n;
  }
};

std::vector<std::uint8_t> slice(const std::vector<std::uint8_t>& v, std::size_t from, std::size_t n) {
  return std::vector<std::uint8_t>(v.begin() + static_cast<long>(from), v.begin() + static_cast<long>(from + n));
}

}  // namespace

TEST(TcpReassembler, InOrderStreamWithSynAndFin) {
  const auto data = patternBytes(3000, 10);
  TcpHarness h;
  h.push(100, kTcpSyn, {});
  h.push(101, kTcpAck, slice(data, 0, 1500));
  h.push(1601, kTcpAck | kTcpFin, slice(data, 1500, 1500));
  EXPECT_EQ(h.stream(), data);
  ASSERT_GE(h.events.size(), 4u);
  EXPECT_EQ(h.events.front().type, TcpEventType::kOpen);
  EXPECT_TRUE(h.events.front().syn_seen);
  EXPECT_EQ(h.events.back().type, TcpEventType::kClose);
  EXPECT_EQ(h.events.back().stream_offset, 3000u);
}

TEST(TcpReassembler, ReorderedRetransmittedAndOverlappingSegments) {
  const auto data = patternBytes(5000, 11);
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1 + 3000, kTcpAck, slice(data, 3000, 2000), 0.3);
  h.push(1 + 1000, kTcpAck, slice(data, 1000, 1500), 0.1);
  h.push(1 + 0, kTcpAck, slice(data, 0, 1000), 0.4);     // fills the first hole
  h.push(1 + 0, kTcpAck, slice(data, 0, 1000), 0.5);     // pure retransmission
  h.push(1 + 2000, kTcpAck, slice(data, 2000, 1500), 0.6);  // overlaps both sides
  EXPECT_EQ(h.stream(), data);
  EXPECT_EQ(h.count(TcpEventType::kGap), 0u);
  // Bytes held behind a hole are readable only when the hole fills: their time is the filling segment's.
  for (const auto& e : h.events) {
    if (e.type == TcpEventType::kData && e.stream_offset == 1000) {
      EXPECT_DOUBLE_EQ(e.timestamp, 0.4);
    }
  }
}

TEST(TcpReassembler, SequenceNumbersWrapAround) {
  const auto data = patternBytes(4000, 12);
  TcpHarness h;
  const std::uint32_t isn = 0xffffffffu - 1500;
  h.push(isn, kTcpSyn, {});
  for (std::uint32_t at = 0; at < 4000; at += 1000) h.push(isn + 1 + at, kTcpAck, slice(data, at, 1000));
  EXPECT_EQ(h.stream(), data);
}

TEST(TcpReassembler, MidStreamCaptureStartsAtTheFirstSegment) {
  const auto data = patternBytes(2000, 13);
  TcpHarness h;
  h.push(777777, kTcpAck, slice(data, 0, 1000));
  h.push(777777 + 1000, kTcpAck, slice(data, 1000, 1000));
  EXPECT_EQ(h.stream(), data);
  EXPECT_FALSE(h.events.front().syn_seen);
}

TEST(TcpReassembler, GapDeclaredByTimeout) {
  TcpReassemblerOptions o;
  o.gap_timeout = 1.0;
  const auto data = patternBytes(3000, 14);
  TcpHarness h(o);
  h.push(0, kTcpSyn, {}, 0.0);
  h.push(1, kTcpAck, slice(data, 0, 1000), 0.0);
  h.push(2001, kTcpAck, slice(data, 2000, 500), 0.2);
  h.push(2501, kTcpAck, slice(data, 2500, 500), 0.9);
  EXPECT_EQ(h.count(TcpEventType::kGap), 0u);  // still waiting for 1000..2000
  h.push(2501, kTcpAck, {}, 1.5);              // a pure ACK later: the hole is older than the timeout
  ASSERT_EQ(h.count(TcpEventType::kGap), 1u);
  auto s = h.stream();
  ASSERT_EQ(s.size(), 3000u);
  EXPECT_EQ(slice(s, 2000, 1000), slice(data, 2000, 1000));
  EXPECT_EQ(h.tcp.stats().gap_bytes, 1000u);
  // A late arrival of the missing bytes is then a retransmission of skipped bytes, not data.
  h.push(1001, kTcpAck, slice(data, 1000, 1000), 1.6);
  EXPECT_EQ(h.stream().size(), 3000u);
}

TEST(TcpReassembler, GapDeclaredWhenTooMuchIsHeld) {
  TcpReassemblerOptions o;
  o.max_buffered_bytes_per_flow = 4000;
  const auto data = patternBytes(20000, 15);
  TcpHarness h(o);
  h.push(0, kTcpSyn, {});
  // 0..1000 is lost; everything after is held until the limit forces the hole to be skipped.
  for (std::uint32_t at = 1000; at < 20000; at += 1000) {
    h.push(1 + at, kTcpAck, slice(data, at, 1000));
    EXPECT_LE(h.tcp.bufferedBytes(), 4000u);
  }
  ASSERT_EQ(h.count(TcpEventType::kGap), 1u);
  auto s = h.stream();
  ASSERT_EQ(s.size(), 20000u);
  EXPECT_EQ(slice(s, 1000, 19000), slice(data, 1000, 19000));
}

TEST(TcpReassembler, FlushDeclaresTheRemainingHoles) {
  const auto data = patternBytes(3000, 16);
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1, kTcpAck, slice(data, 0, 1000));
  h.push(2001, kTcpAck | kTcpFin, slice(data, 2000, 1000));
  EXPECT_EQ(h.count(TcpEventType::kClose), 0u);
  h.tcp.flush(h.events);
  EXPECT_EQ(h.count(TcpEventType::kGap), 1u);
  EXPECT_EQ(h.count(TcpEventType::kClose), 1u);
  EXPECT_EQ(h.stream().size(), 3000u);
  EXPECT_EQ(h.tcp.flowCount(), 0u);
}

TEST(TcpReassembler, FinBehindALostSegmentClosesAtFlush) {
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1, kTcpAck, patternBytes(100, 17));
  h.push(201, kTcpAck | kTcpFin, {});  // 101..201 never captured
  h.tcp.flush(h.events);
  EXPECT_EQ(h.count(TcpEventType::kGap), 1u);
  ASSERT_EQ(h.events.back().type, TcpEventType::kClose);
  EXPECT_EQ(h.events.back().stream_offset, 200u);
}

TEST(TcpReassembler, DataAfterFinAndRetransmittedFinAreIgnored) {
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1, kTcpAck | kTcpFin, {1, 2, 3});
  h.push(1, kTcpAck | kTcpFin, {1, 2, 3});
  h.push(4, kTcpAck, {9, 9});
  EXPECT_EQ(h.stream(), (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(h.count(TcpEventType::kClose), 1u);
}

TEST(TcpReassembler, ResetEndsTheStream) {
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1, kTcpAck, {1, 2, 3});
  h.push(10, kTcpAck, {7, 7});  // held behind a hole
  h.push(4, kTcpRst, {});
  ASSERT_EQ(h.events.back().type, TcpEventType::kReset);
  EXPECT_EQ(h.events.back().stream_offset, 3u);
  EXPECT_EQ(h.tcp.flowCount(), 0u);
  EXPECT_EQ(h.tcp.bufferedBytes(), 0u);
}

TEST(TcpReassembler, NewSynOnTheSameTupleStartsANewStream) {
  TcpHarness h;
  h.push(0, kTcpSyn, {});
  h.push(1, kTcpAck | kTcpFin, {1, 2});
  h.push(5000, kTcpSyn, {});
  h.push(5001, kTcpAck, {3, 4, 5});
  EXPECT_EQ(h.count(TcpEventType::kOpen), 2u);
  EXPECT_EQ(h.stream(), (std::vector<std::uint8_t>{3, 4, 5}));  // stream() restarts at the second open
  h.push(0, kTcpSyn, {});  // a retransmitted old SYN would restart again: it is a new ISN for this flow
  EXPECT_EQ(h.count(TcpEventType::kOpen), 3u);
}

TEST(TcpReassembler, DirectionsAndFlowsAreSeparateAndBounded) {
  TcpReassemblerOptions o;
  o.max_flows = 3;
  TcpHarness h(o);
  h.push(kDroneVideo, kClient, 0, kTcpSyn, {});
  h.push(kClient, kDroneVideo, 50, kTcpSyn, {});
  h.push(kDroneVideo, kClient, 1, kTcpAck, {1});
  h.push(kClient, kDroneVideo, 51, kTcpAck, {2});
  EXPECT_EQ(h.stream(), std::vector<std::uint8_t>{1});
  EXPECT_EQ(h.stream(TcpFlowKey{kClient, kDroneVideo}), std::vector<std::uint8_t>{2});
  for (std::uint16_t port = 1; port <= 10; ++port) {
    h.push(Endpoint(0x0a000001u, port), kClient, 0, kTcpSyn, {}, port);
    EXPECT_LE(h.tcp.flowCount(), 3u);
  }
  EXPECT_EQ(h.tcp.stats().evicted_flows, 9u);
}

TEST(TcpReassembler, SegmentsFarOutOfWindowAreDropped) {
  TcpReassemblerOptions o;
  o.max_jump = 1u << 20;
  TcpHarness h(o);
  h.push(0, kTcpSyn, {});
  h.push(1 + (1u << 21), kTcpAck, {1, 2, 3});
  EXPECT_EQ(h.tcp.bufferedBytes(), 0u);
  EXPECT_EQ(h.tcp.stats().out_of_window_segments, 1u);
}
