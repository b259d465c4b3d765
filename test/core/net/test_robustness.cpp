// Any bytes through every net parser: random and mutated frames, captures, fragment soups and TCP segment soups
// (deterministic seeds). The assertions are the invariants (bounded memory, contiguous stream offsets); the real
// check is that nothing reads out of bounds, which the sanitizer builds and the fuzz targets make visible.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <vector>

#include "ardrone_nav/core/net/ipv4_reassembler.h"
#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"
#include "capture_fixtures.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::test;

namespace {

const LinkType kAllLinkTypes[] = {LinkType::kNull,  LinkType::kLoop,     LinkType::kEthernet, LinkType::kRaw,
                                  LinkType::kIpv4,  LinkType::kLinuxSll, LinkType::kLinuxSll2};

std::size_t linkHeaderLength(LinkType type) {
  switch (type) {
    case LinkType::kEthernet: return 14;
    case LinkType::kLinuxSll: return 16;
    case LinkType::kLinuxSll2: return 20;
    case LinkType::kNull:
    case LinkType::kLoop: return 4;
    case LinkType::kRaw:
    case LinkType::kIpv4: return 0;
  }
  return 0;
}

// Runs one frame through every layer the tools use, as the capture reader and the tools would.
void parseEverything(LinkType type, const std::vector<std::uint8_t>& frame, Ipv4Reassembler& ip,
                     TcpReassembler& tcp, std::vector<TcpStreamEvent>& events) {
  auto link = decodeLinkLayer(type, frame.data(), frame.size());
  if (!link.ok()) return;
  ASSERT_LE(link.value().header_length, frame.size());
  const std::size_t at = link.value().header_length;
  auto p = parseIpv4(frame.data() + at, frame.size() - at);
  if (!p.ok()) return;
  ASSERT_LE(p.value().payload + p.value().payload_size, frame.data() + frame.size());
  auto d = ip.push(p.value(), 0.0);
  if (!d.ok() || !d.value()) return;
  const auto& dg = *d.value();
  (void)parseUdp(dg.source, dg.destination, dg.payload.data(), dg.payload.size());
  auto s = parseTcp(dg.source, dg.destination, dg.payload.data(), dg.payload.size());
  if (s.ok()) {
    ASSERT_LE(s.value().payload + s.value().payload_size, dg.payload.data() + dg.payload.size());
    tcp.push(s.value(), 0.0, events);
  }
}

std::vector<std::vector<std::uint8_t>> sampleFrames(LinkType type) {
  std::vector<std::vector<std::uint8_t>> frames;
  for (const auto& p : udpPackets(kDroneNavdata, kClient, patternBytes(2120, 1), 1)) {
    frames.push_back(wrapLinkLayer(type, p));
  }
  frames.push_back(wrapLinkLayer(type, tcpPacket(kDroneVideo, kClient, 1, kTcpAck, patternBytes(300, 2))));
  return frames;
}

}  // namespace

TEST(Robustness, RandomBytesThroughEveryLinkType) {
  std::mt19937 rng(20240601);
  for (LinkType type : kAllLinkTypes) {
    Ipv4Reassembler ip;
    TcpReassembler tcp;
    std::vector<TcpStreamEvent> events;
    for (int i = 0; i < 3000; ++i) {
      std::vector<std::uint8_t> frame(rng() % 200);
      for (auto& b : frame) b = static_cast<std::uint8_t>(rng());
      // Bias towards plausible headers so that the deeper layers get reached.
      if (frame.size() > 20 && (i & 1)) {
        const std::size_t at = linkHeaderLength(type);
        if (at + 1 < frame.size()) frame[at] = static_cast<std::uint8_t>(0x40 | (rng() % 16));
      }
      parseEverything(type, frame, ip, tcp, events);
      events.clear();
    }
  }
}

TEST(Robustness, MutatedFramesThroughEveryLinkType) {
  std::mt19937 rng(7);
  for (LinkType type : kAllLinkTypes) {
    Ipv4ReassemblerOptions o;
    o.max_pending_datagrams = 8;
    o.max_pending_bytes = 20000;
    Ipv4Reassembler ip(o);
    TcpReassembler tcp;
    std::vector<TcpStreamEvent> events;
    const auto samples = sampleFrames(type);
    for (int i = 0; i < 6000; ++i) {
      auto frame = samples[rng() % samples.size()];
      const int mutations = 1 + static_cast<int>(rng() % 4);
      for (int m = 0; m < mutations; ++m) {
        switch (rng() % 4) {
          case 0: frame[rng() % frame.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
          case 1: frame[rng() % std::min<std::size_t>(frame.size(), 64)] = static_cast<std::uint8_t>(rng()); break;
          case 2: frame.resize(rng() % (frame.size() + 1)); break;
          case 3: frame.insert(frame.end(), rng() % 16, static_cast<std::uint8_t>(rng())); break;
        }
        if (frame.empty()) break;
      }
      parseEverything(type, frame, ip, tcp, events);
      events.clear();
      ASSERT_LE(ip.pendingDatagrams(), 8u);
      ASSERT_LE(ip.pendingBytes(), 20000u + 65535u);
    }
  }
}

TEST(Robustness, MutatedCaptureFiles) {
  std::mt19937 rng(99);
  std::vector<std::vector<std::uint8_t>> packets = udpPackets(kDroneNavdata, kClient, patternBytes(2120, 3), 1);
  packets.push_back(tcpPacket(kDroneVideo, kClient, 5, kTcpSyn, {}));
  packets.push_back(tcpPacket(kDroneVideo, kClient, 6, kTcpAck, patternBytes(500, 4)));
  for (LinkType type : kAllLinkTypes) {
    const auto capture = captureOf(packets, type);
    for (int i = 0; i < 300; ++i) {
      auto bytes = capture;
      const int mutations = 1 + static_cast<int>(rng() % 6);
      for (int m = 0; m < mutations; ++m) {
        const std::size_t at = rng() % bytes.size();
        switch (rng() % 3) {
          case 0: bytes[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
          case 1: bytes[at] = static_cast<std::uint8_t>(rng()); break;
          case 2: bytes.resize(std::max<std::size_t>(1, at)); break;
        }
      }
      auto reader = CaptureReader::openMemory(bytes);
      if (!reader.ok()) continue;
      auto c = readAll(reader.value());
      TcpReassembler tcp;
      std::vector<TcpStreamEvent> events;
      for (const auto& d : c.datagrams) {
        (void)parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
        auto s = parseTcp(d.source, d.destination, d.payload.data(), d.payload.size());
        if (s.ok()) tcp.push(s.value(), d.timestamp, events, d.record);
      }
      tcp.flush(events);
      for (const auto& e : c.errors) EXPECT_FALSE(e.message.empty());
    }
  }
}

TEST(Robustness, FragmentSoupStaysBounded) {
  std::mt19937 rng(5);
  Ipv4ReassemblerOptions o;
  o.max_pending_datagrams = 16;
  o.max_pending_bytes = 64 * 1024;
  o.max_fragments_per_datagram = 64;
  o.timeout = 0.5;
  Ipv4Reassembler r(o);
  const auto source = patternBytes(70000, 6);
  std::size_t completed = 0;
  for (int i = 0; i < 50000; ++i) {
    Ipv4HeaderFields h = udpHeader(kDroneNavdata, kClient, static_cast<std::uint16_t>(rng() % 24));
    const std::uint32_t offset = static_cast<std::uint32_t>(rng() % 8192) * 8;
    const std::size_t n = rng() % 3 == 0 ? rng() % 2000 : 8 * (1 + rng() % 200);
    const std::size_t avail = std::min<std::size_t>(n, source.size() - std::min<std::size_t>(offset, source.size()));
    auto bytes = buildIpv4Fragment(h, source.data() + offset % 65536, std::min<std::size_t>(avail, 65000),
                                   offset, rng() % 4 != 0);
    auto p = parseIpv4(bytes.data(), bytes.size());
    ASSERT_TRUE(p.ok());
    auto d = r.push(p.value(), 0.001 * i);
    if (d.ok() && d.value()) ++completed;
    ASSERT_LE(r.pendingDatagrams(), 16u);
    ASSERT_LE(r.pendingBytes(), 64u * 1024 + 65535u);
  }
  EXPECT_GT(r.stats().fragments, 0u);
  (void)completed;
}

TEST(Robustness, TcpSegmentSoupKeepsOffsetsContiguous) {
  std::mt19937 rng(11);
  TcpReassemblerOptions o;
  o.max_buffered_bytes_per_flow = 32 * 1024;
  o.max_flows = 4;
  o.gap_timeout = 0.05;
  TcpReassembler tcp(o);
  std::vector<TcpStreamEvent> events;
  std::map<TcpFlowKey, std::uint64_t> next;  // expected next offset per flow
  const auto source = patternBytes(4096, 7);
  const std::uint32_t base = 0xfffff000u;
  std::vector<std::vector<std::uint8_t>> keep;
  for (int i = 0; i < 40000; ++i) {
    const Endpoint src(0x0a000001u, static_cast<std::uint16_t>(5555 + rng() % 6));
    std::uint8_t flags = kTcpAck;
    const unsigned roll = rng() % 100;
    if (roll < 2) flags |= kTcpSyn;
    if (roll >= 2 && roll < 4) flags |= kTcpFin;
    if (roll == 4) flags |= kTcpRst;
    const std::uint32_t seq = base + static_cast<std::uint32_t>(rng() % 200000) - (rng() % 2 ? 0 : 100000);
    const std::size_t n = rng() % 1500;
    auto bytes = buildTcp(src, kClient, seq, 0, flags, source.data() + (rng() % 2000), std::min<std::size_t>(n, 2000));
    auto s = parseTcp(src.address, kClient.address, bytes.data(), bytes.size());
    ASSERT_TRUE(s.ok());
    events.clear();
    tcp.push(s.value(), 0.001 * i, events, static_cast<std::size_t>(i));
    for (const auto& e : events) {
      switch (e.type) {
        case TcpEventType::kOpen: next[e.flow] = 0; break;
        case TcpEventType::kData:
          ASSERT_EQ(e.stream_offset, next[e.flow]);
          ASSERT_FALSE(e.data.empty());
          next[e.flow] += e.data.size();
          break;
        case TcpEventType::kGap:
          ASSERT_EQ(e.stream_offset, next[e.flow]);
          ASSERT_GT(e.gap_length, 0u);
          next[e.flow] += e.gap_length;
          break;
        case TcpEventType::kClose:
        case TcpEventType::kReset: ASSERT_EQ(e.stream_offset, next[e.flow]); break;
      }
    }
    ASSERT_LE(tcp.flowCount(), 4u);
    ASSERT_LE(tcp.bufferedBytes(), 4u * (32 * 1024 + 2000));
  }
  events.clear();
  tcp.flush(events);
  EXPECT_EQ(tcp.flowCount(), 0u);
}
