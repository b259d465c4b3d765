/**
 * @file packet_builder.h
 * @brief Building IPv4/UDP/TCP packets and their link-layer frames: for writing captures (session recording in
 * the simulator and tools, test fixtures), the inverse of packet.h.
 *
 * Checksums are computed (IPv4 header, UDP and TCP with the pseudo-header) so that Wireshark shows the frames
 * clean. Inputs are trusted: the builder does not validate what it is given beyond what its types allow.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/packet.h"

namespace ardrone_nav {
namespace core {

/// The IPv4 header fields a builder needs (the rest is derived: IHL 5, lengths, fragment fields, checksum).
struct Ipv4HeaderFields {
  std::uint32_t source = 0;       ///< host byte order
  std::uint32_t destination = 0;  ///< host byte order
  std::uint8_t protocol = kIpProtocolUdp;
  std::uint16_t identification = 0;
  std::uint8_t ttl = 64;
  bool dont_fragment = false;
};

/// The Internet checksum (RFC 1071) of data, folded and complemented.
std::uint16_t internetChecksum(const std::uint8_t* data, std::size_t size, std::uint32_t initial_sum = 0);

/// A UDP header and payload (the IP payload of a UDP datagram), with its checksum.
std::vector<std::uint8_t> buildUdp(const Endpoint& source, const Endpoint& destination, const std::uint8_t* payload,
                                   std::size_t size);

/// A TCP header (20 bytes, no options) and payload, with its checksum. flags: TcpFlag bits.
std::vector<std::uint8_t> buildTcp(const Endpoint& source, const Endpoint& destination, std::uint32_t sequence,
                                   std::uint32_t acknowledgement, std::uint8_t flags, const std::uint8_t* payload,
                                   std::size_t size, std::uint16_t window = 65535);

/// One unfragmented IPv4 packet around ip_payload (at most 65515 bytes).
std::vector<std::uint8_t> buildIpv4(const Ipv4HeaderFields& header, const std::vector<std::uint8_t>& ip_payload);

/**
 * @brief One IPv4 fragment: bytes [offset, offset + size) of a datagram's payload. offset must be a multiple of 8
 * (the header stores it in 8-byte units; lower bits are dropped).
 */
std::vector<std::uint8_t> buildIpv4Fragment(const Ipv4HeaderFields& header, const std::uint8_t* data, std::size_t size,
                                            std::uint32_t offset, bool more_fragments);

/**
 * @brief Splits an IP payload into fragments for a link MTU, as a sending host does (every fragment but the last
 * carries a multiple of 8 bytes). One packet when it fits. mtu must be at least 28.
 */
std::vector<std::vector<std::uint8_t>> fragmentIpv4(const Ipv4HeaderFields& header,
                                                    const std::vector<std::uint8_t>& ip_payload,
                                                    std::size_t mtu = 1500);

/// An IPv4 packet in a link-layer frame of the given type (fixed, recognisable MAC addresses for Ethernet/SLL).
std::vector<std::uint8_t> wrapLinkLayer(LinkType type, const std::vector<std::uint8_t>& ip_packet);

}  // namespace core
}  // namespace ardrone_nav
