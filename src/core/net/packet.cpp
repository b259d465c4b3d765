#include "ardrone_nav/core/net/packet.h"

#include <string>
#include <utility>

#include "big_endian.h"

namespace ardrone_nav {
namespace core {

using net_detail::loadBe16;
using net_detail::loadBe32;

namespace {

PacketError packetError(PacketErrorCode code, std::size_t offset, std::string message) {
  return PacketError{code, offset, std::move(message)};
}

PacketError truncated(const char* what, std::size_t needed, std::size_t have) {
  return packetError(PacketErrorCode::kTruncated, have,
                     std::string(what) + " needs " + std::to_string(needed) + " bytes, only " +
                         std::to_string(have) + " captured");
}

// BSD address families for IPv6 differ between systems (Linux 10, BSDs 24/28/30); IPv4 is 2 everywhere.
std::uint16_t etherTypeOfFamily(std::uint32_t family) {
  if (family == 2) return kEtherTypeIpv4;
  if (family == 10 || family == 24 || family == 28 || family == 30) return kEtherTypeIpv6;
  return 0;
}

std::uint16_t etherTypeOfVersion(std::uint8_t first_byte) {
  switch (first_byte >> 4) {
    case 4: return kEtherTypeIpv4;
    case 6: return kEtherTypeIpv6;
    default: return 0;
  }
}

}  // namespace

const char* linkTypeName(LinkType type) {
  switch (type) {
    case LinkType::kNull: return "BSD loopback (NULL)";
    case LinkType::kLoop: return "OpenBSD loopback (LOOP)";
    case LinkType::kEthernet: return "Ethernet";
    case LinkType::kRaw: return "raw IP";
    case LinkType::kIpv4: return "raw IPv4";
    case LinkType::kLinuxSll: return "Linux cooked (SLL)";
    case LinkType::kLinuxSll2: return "Linux cooked v2 (SLL2)";
  }
  return "unknown";
}

Result<LinkFrame, PacketError> decodeLinkLayer(LinkType type, const std::uint8_t* data, std::size_t size) {
  LinkFrame f;
  switch (type) {
    case LinkType::kNull:
    case LinkType::kLoop: {
      if (size < 4) return truncated("loopback header", 4, size);
      std::uint32_t family;
      if (type == LinkType::kLoop) {
        family = loadBe32(data);
      } else {
        // The capturing host's byte order, which we do not know: families are small, so take the order in which
        // the value is small.
        const std::uint32_t le = static_cast<std::uint32_t>(data[0]) | (static_cast<std::uint32_t>(data[1]) << 8) |
                                 (static_cast<std::uint32_t>(data[2]) << 16) |
                                 (static_cast<std::uint32_t>(data[3]) << 24);
        family = le <= 0xffff ? le : loadBe32(data);
      }
      f.ether_type = etherTypeOfFamily(family);
      f.header_length = 4;
      return f;
    }
    case LinkType::kEthernet: {
      if (size < 14) return truncated("Ethernet header", 14, size);
      std::size_t at = 12;
      std::uint16_t ether_type = loadBe16(data + at);
      // 802.1Q (0x8100), 802.1ad (0x88a8) and the old QinQ 0x9100: a 4-byte tag before the real EtherType.
      for (int tags = 0; tags < 2 && (ether_type == 0x8100 || ether_type == 0x88a8 || ether_type == 0x9100); ++tags) {
        at += 4;
        if (size < at + 2) return truncated("Ethernet VLAN tag", at + 2, size);
        ether_type = loadBe16(data + at);
      }
      // Values below 0x0600 are 802.3 lengths (LLC frames), never IP.
      f.ether_type = ether_type >= 0x0600 ? ether_type : 0;
      f.header_length = at + 2;
      return f;
    }
    case LinkType::kRaw:
      if (size < 1) return truncated("raw IP packet", 1, size);
      f.ether_type = etherTypeOfVersion(data[0]);
      f.header_length = 0;
      return f;
    case LinkType::kIpv4:
      f.ether_type = kEtherTypeIpv4;
      f.header_length = 0;
      return f;
    case LinkType::kLinuxSll:
      if (size < 16) return truncated("Linux SLL header", 16, size);
      f.ether_type = loadBe16(data + 14);
      f.header_length = 16;
      return f;
    case LinkType::kLinuxSll2:
      if (size < 20) return truncated("Linux SLL2 header", 20, size);
      f.ether_type = loadBe16(data);
      f.header_length = 20;
      return f;
  }
  return packetError(PacketErrorCode::kBadLinkHeader, 0, "unknown link type");
}

Result<Ipv4Packet, PacketError> parseIpv4(const std::uint8_t* data, std::size_t size) {
  if (size < 20) return truncated("IPv4 header", 20, size);
  const unsigned version = data[0] >> 4;
  if (version != 4) {
    return packetError(PacketErrorCode::kBadIpVersion, 0,
                       "IPv4 header has version " + std::to_string(version) + ", expected 4");
  }
  Ipv4Packet p;
  p.header_length = static_cast<std::size_t>(data[0] & 0x0f) * 4;
  if (p.header_length < 20) {
    return packetError(PacketErrorCode::kBadIpHeaderLength, 0,
                       "IPv4 header length " + std::to_string(p.header_length) + " is below the minimum 20");
  }
  p.total_length = loadBe16(data + 2);
  if (p.total_length < p.header_length) {
    return packetError(PacketErrorCode::kBadIpTotalLength, 2,
                       "IPv4 total length " + std::to_string(p.total_length) + " is smaller than the header (" +
                           std::to_string(p.header_length) + " bytes)");
  }
  if (p.header_length > size) return truncated("IPv4 header with options", p.header_length, size);
  if (p.total_length > size) {
    return packetError(PacketErrorCode::kTruncated, 2,
                       "IPv4 total length " + std::to_string(p.total_length) + " exceeds the " +
                           std::to_string(size) + " bytes captured");
  }
  p.identification = loadBe16(data + 4);
  const std::uint16_t flags_offset = loadBe16(data + 6);
  p.dont_fragment = (flags_offset & 0x4000) != 0;
  p.more_fragments = (flags_offset & 0x2000) != 0;
  p.fragment_offset = static_cast<std::uint32_t>(flags_offset & 0x1fff) * 8;
  p.ttl = data[8];
  p.protocol = data[9];
  p.source = loadBe32(data + 12);
  p.destination = loadBe32(data + 16);
  p.payload = data + p.header_length;
  p.payload_size = p.total_length - p.header_length;
  return p;
}

Result<UdpPacket, PacketError> parseUdp(std::uint32_t source_address, std::uint32_t destination_address,
                                        const std::uint8_t* data, std::size_t size) {
  if (size < 8) return truncated("UDP header", 8, size);
  const std::size_t length = loadBe16(data + 4);
  if (length < 8) {
    return packetError(PacketErrorCode::kBadUdpLength, 4,
                       "UDP length " + std::to_string(length) + " is smaller than the 8-byte header");
  }
  if (length > size) {
    return packetError(PacketErrorCode::kBadUdpLength, 4,
                       "UDP length " + std::to_string(length) + " exceeds the " + std::to_string(size) +
                           "-byte IP payload");
  }
  UdpPacket u;
  u.source = Endpoint(source_address, loadBe16(data));
  u.destination = Endpoint(destination_address, loadBe16(data + 2));
  u.payload = data + 8;
  u.payload_size = length - 8;
  return u;
}

Result<TcpSegment, PacketError> parseTcp(std::uint32_t source_address, std::uint32_t destination_address,
                                         const std::uint8_t* data, std::size_t size) {
  if (size < 20) return truncated("TCP header", 20, size);
  TcpSegment s;
  s.header_length = static_cast<std::size_t>(data[12] >> 4) * 4;
  if (s.header_length < 20) {
    return packetError(PacketErrorCode::kBadTcpHeaderLength, 12,
                       "TCP data offset " + std::to_string(s.header_length) + " is below the minimum 20");
  }
  if (s.header_length > size) {
    return packetError(PacketErrorCode::kBadTcpHeaderLength, 12,
                       "TCP data offset " + std::to_string(s.header_length) + " exceeds the " +
                           std::to_string(size) + "-byte segment");
  }
  s.source = Endpoint(source_address, loadBe16(data));
  s.destination = Endpoint(destination_address, loadBe16(data + 2));
  s.sequence = loadBe32(data + 4);
  s.acknowledgement = loadBe32(data + 8);
  s.flags = data[13];
  s.window = loadBe16(data + 14);
  s.payload = data + s.header_length;
  s.payload_size = size - s.header_length;
  return s;
}

}  // namespace core
}  // namespace ardrone_nav
