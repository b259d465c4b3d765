/**
 * @file packet.h
 * @brief Bounds-checked parsers of captured frames: link layers, IPv4, UDP and TCP headers.
 *
 * These parse untrusted capture bytes (and are fuzzed): every field is checked against the bytes that are
 * there, and anything malformed is a PacketError naming the field and its offset in the buffer given. The
 * results are views: their payload pointers point into the caller's buffer and live as long as it does.
 * Checksums are not verified, since captures taken on the sending host carry the zeros of checksum offload.
 */
#pragma once

#include <cstddef>
#include <cstdint>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// What is wrong with a captured packet.
enum class PacketErrorCode {
  kTruncated,          ///< fewer bytes than a header or a length field needs (often a small snap length)
  kBadLinkHeader,      ///< a link-layer header that cannot be decoded
  kBadIpVersion,       ///< an IPv4-labelled packet whose version nibble is not 4
  kBadIpHeaderLength,  ///< IHL < 5, or larger than the total length
  kBadIpTotalLength,   ///< total length smaller than the header
  kBadFragment,        ///< a fragment that cannot be part of any datagram (misaligned, zero-length, beyond 64 KiB)
  kFragmentConflict,   ///< fragments that overlap with different bytes, or disagree on the datagram's end
  kTooManyFragments,   ///< a datagram split into more pieces than the reassembler accepts
  kBadUdpLength,       ///< a UDP length field smaller than the header or larger than the datagram
  kBadTcpHeaderLength, ///< a TCP data offset < 5 or beyond the segment
  kNotUdp,             ///< a UDP parse of a datagram of another protocol
  kNotTcp,             ///< a TCP parse of a datagram of another protocol
  kCaptureFile,        ///< the capture file itself is damaged (libpcap could not read a record)
};

/// A malformed packet: code, offset in the parsed buffer, message naming the field.
using PacketError = DecodeError<PacketErrorCode>;

/// The link layers a capture may have (what libpcap reports for the file).
enum class LinkType {
  kNull,        ///< BSD loopback: a 4-byte address family in the capturing host's byte order
  kLoop,        ///< OpenBSD loopback: the same family in network byte order
  kEthernet,    ///< Ethernet II, with up to two 802.1Q/802.1ad VLAN tags
  kRaw,         ///< raw IP, the version nibble tells IPv4 from IPv6
  kIpv4,        ///< raw IPv4 only
  kLinuxSll,    ///< Linux "cooked" v1 (tcpdump -i any on older libpcap), 16-byte header
  kLinuxSll2,   ///< Linux "cooked" v2 (tcpdump -i any since libpcap 1.10), 20-byte header
};

/// Name of a link type for messages ("Ethernet", "Linux SLL", ...).
const char* linkTypeName(LinkType type);

constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint16_t kEtherTypeIpv6 = 0x86dd;
constexpr std::uint8_t kIpProtocolTcp = 6;
constexpr std::uint8_t kIpProtocolUdp = 17;

/// The decoded link layer of a frame: what it carries and where that starts.
struct LinkFrame {
  std::uint16_t ether_type = 0;    ///< kEtherTypeIpv4, kEtherTypeIpv6, another EtherType, or 0 when unknown
  std::size_t header_length = 0;   ///< the network-layer packet starts at this offset
};

/// Decodes the link-layer header of one captured frame.
Result<LinkFrame, PacketError> decodeLinkLayer(LinkType type, const std::uint8_t* data, std::size_t size);

/// A parsed IPv4 packet (possibly a fragment); payload points into the parsed buffer.
struct Ipv4Packet {
  std::uint32_t source = 0;          ///< host byte order
  std::uint32_t destination = 0;     ///< host byte order
  std::uint16_t identification = 0;
  std::uint8_t protocol = 0;
  std::uint8_t ttl = 0;
  bool dont_fragment = false;
  bool more_fragments = false;
  std::uint32_t fragment_offset = 0;  ///< in bytes (the header field times 8)
  std::size_t header_length = 0;      ///< IHL * 4, options included
  std::size_t total_length = 0;       ///< the header's total length field
  const std::uint8_t* payload = nullptr;
  std::size_t payload_size = 0;       ///< total_length - header_length (link padding after it is ignored)

  bool isFragment() const { return more_fragments || fragment_offset != 0; }
};

/// Parses an IPv4 header and bounds its payload by the total length field (trailing link padding is dropped).
Result<Ipv4Packet, PacketError> parseIpv4(const std::uint8_t* data, std::size_t size);

/// A parsed UDP datagram; payload points into the parsed buffer.
struct UdpPacket {
  Endpoint source;
  Endpoint destination;
  const std::uint8_t* payload = nullptr;
  std::size_t payload_size = 0;  ///< the UDP length field minus 8
};

/// Parses a UDP header in a complete (reassembled) IP payload; addresses are the IP header's.
Result<UdpPacket, PacketError> parseUdp(std::uint32_t source_address, std::uint32_t destination_address,
                                        const std::uint8_t* data, std::size_t size);

/// TCP header flag bits (byte 13 of the header).
enum TcpFlag : std::uint8_t {
  kTcpFin = 0x01,
  kTcpSyn = 0x02,
  kTcpRst = 0x04,
  kTcpPsh = 0x08,
  kTcpAck = 0x10,
  kTcpUrg = 0x20,
};

/// A parsed TCP segment; payload points into the parsed buffer.
struct TcpSegment {
  Endpoint source;
  Endpoint destination;
  std::uint32_t sequence = 0;
  std::uint32_t acknowledgement = 0;
  std::uint8_t flags = 0;  ///< TcpFlag bits
  std::uint16_t window = 0;
  std::size_t header_length = 0;
  const std::uint8_t* payload = nullptr;
  std::size_t payload_size = 0;

  bool has(TcpFlag f) const { return (flags & f) != 0; }
};

/// Parses a TCP header in a complete IP payload; addresses are the IP header's.
Result<TcpSegment, PacketError> parseTcp(std::uint32_t source_address, std::uint32_t destination_address,
                                         const std::uint8_t* data, std::size_t size);

}  // namespace core
}  // namespace ardrone_nav
