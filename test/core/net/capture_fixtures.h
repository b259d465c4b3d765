// Helpers of the net tests: captures built in memory with the core's packet builder and pcap writer, and a
// reader that collects everything a CaptureReader yields.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/pcap_writer.h"

namespace ardrone_nav {
namespace core {
namespace test {

inline const Endpoint kDroneNavdata{0xc0a80101u, 5554};  // 192.168.1.1:5554
inline const Endpoint kClient{0xc0a80102u, 40001};       // 192.168.1.2:40001
inline const Endpoint kDroneVideo{0xc0a80101u, 5555};

/// Deterministic pseudo-random bytes (a stand-in for a full-mode navdata packet's content).
inline std::vector<std::uint8_t> patternBytes(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

inline Ipv4HeaderFields udpHeader(const Endpoint& src, const Endpoint& dst, std::uint16_t id) {
  Ipv4HeaderFields h;
  h.source = src.address;
  h.destination = dst.address;
  h.protocol = kIpProtocolUdp;
  h.identification = id;
  return h;
}

/// The IPv4 packets (fragments when larger than mtu) of one UDP datagram.
inline std::vector<std::vector<std::uint8_t>> udpPackets(const Endpoint& src, const Endpoint& dst,
                                                         const std::vector<std::uint8_t>& payload, std::uint16_t id,
                                                         std::size_t mtu = 1500) {
  return fragmentIpv4(udpHeader(src, dst, id), buildUdp(src, dst, payload.data(), payload.size()), mtu);
}

/// One IPv4 packet holding one TCP segment.
inline std::vector<std::uint8_t> tcpPacket(const Endpoint& src, const Endpoint& dst, std::uint32_t seq,
                                           std::uint8_t flags, const std::vector<std::uint8_t>& payload,
                                           std::uint16_t id = 0) {
  Ipv4HeaderFields h;
  h.source = src.address;
  h.destination = dst.address;
  h.protocol = kIpProtocolTcp;
  h.identification = id;
  h.dont_fragment = true;
  return buildIpv4(h, buildTcp(src, dst, seq, 1, flags, payload.data(), payload.size()));
}

/// A capture holding the given IPv4 packets, one record each, 1 ms apart from t0.
inline std::vector<std::uint8_t> captureOf(const std::vector<std::vector<std::uint8_t>>& packets,
                                           LinkType type = LinkType::kEthernet, double t0 = 1700000000.0) {
  PcapWriter w = PcapWriter::inMemory(type);
  for (std::size_t i = 0; i < packets.size(); ++i) {
    EXPECT_TRUE(w.writeIpv4(t0 + 0.001 * static_cast<double>(i), packets[i]).ok());
  }
  return w.bytes();
}

/// Everything a CaptureReader gave: datagrams and the errors between them.
struct CaptureContents {
  std::vector<Ipv4Datagram> datagrams;
  std::vector<CaptureError> errors;
};

inline CaptureContents readAll(CaptureReader& reader) {
  CaptureContents c;
  for (int guard = 0; guard < 1000000; ++guard) {
    auto r = reader.next();
    if (!r.ok()) {
      c.errors.push_back(r.error());
      if (r.error().fatal) break;
      continue;
    }
    if (!r.value()) break;
    c.datagrams.push_back(std::move(*r.value()));
  }
  return c;
}

inline CaptureContents readAll(const std::vector<std::uint8_t>& capture_bytes) {
  auto reader = CaptureReader::openMemory(capture_bytes);
  EXPECT_TRUE(reader.ok()) << (reader.ok() ? "" : reader.error().message);
  if (!reader.ok()) return {};
  return readAll(reader.value());
}

/// The UDP payload of a datagram (empty and a test failure when it is not UDP).
inline std::vector<std::uint8_t> udpPayload(const Ipv4Datagram& d) {
  auto u = parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
  EXPECT_TRUE(u.ok()) << (u.ok() ? "" : u.error().message);
  if (!u.ok()) return {};
  return std::vector<std::uint8_t>(u.value().payload, u.value().payload + u.value().payload_size);
}

}  // namespace test
}  // namespace core
}  // namespace ardrone_nav
