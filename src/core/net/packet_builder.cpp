#include "ardrone_nav/core/net/packet_builder.h"

#include <algorithm>

#include "big_endian.h"

namespace ardrone_nav {
namespace core {

using net_detail::appendBe16;
using net_detail::appendBe32;
using net_detail::storeBe16;

namespace {

std::uint32_t sumWords(const std::uint8_t* data, std::size_t size, std::uint32_t sum) {
  std::size_t i = 0;
  for (; i + 1 < size; i += 2) sum += static_cast<std::uint32_t>((data[i] << 8) | data[i + 1]);
  if (i < size) sum += static_cast<std::uint32_t>(data[i] << 8);
  // Fold now and then so that a 64 KiB datagram cannot overflow the accumulator.
  while (sum >> 16) sum = (sum & 0xffffu) + (sum >> 16);
  return sum;
}

std::uint32_t pseudoHeaderSum(std::uint32_t source, std::uint32_t destination, std::uint8_t protocol,
                              std::size_t length) {
  std::uint32_t sum = (source >> 16) + (source & 0xffffu) + (destination >> 16) + (destination & 0xffffu);
  sum += protocol;
  sum += static_cast<std::uint32_t>(length & 0xffffu);
  return sum;
}

void appendFragmentHeader(std::vector<std::uint8_t>& out, const Ipv4HeaderFields& h, std::size_t payload_size,
                          std::uint32_t offset, bool more_fragments) {
  const std::size_t start = out.size();
  out.push_back(0x45);  // version 4, IHL 5
  out.push_back(0);     // DSCP/ECN
  appendBe16(out, static_cast<std::uint16_t>(20 + payload_size));
  appendBe16(out, h.identification);
  std::uint16_t flags = static_cast<std::uint16_t>((offset / 8) & 0x1fffu);
  if (h.dont_fragment) flags |= 0x4000;
  if (more_fragments) flags |= 0x2000;
  appendBe16(out, flags);
  out.push_back(h.ttl);
  out.push_back(h.protocol);
  appendBe16(out, 0);  // checksum, filled below
  appendBe32(out, h.source);
  appendBe32(out, h.destination);
  storeBe16(out.data() + start + 10, internetChecksum(out.data() + start, 20));
}

}  // namespace

std::uint16_t internetChecksum(const std::uint8_t* data, std::size_t size, std::uint32_t initial_sum) {
  std::uint32_t sum = initial_sum;
  while (sum >> 16) sum = (sum & 0xffffu) + (sum >> 16);
  sum = sumWords(data, size, sum);
  return static_cast<std::uint16_t>(~sum & 0xffffu);
}

std::vector<std::uint8_t> buildUdp(const Endpoint& source, const Endpoint& destination, const std::uint8_t* payload,
                                   std::size_t size) {
  std::vector<std::uint8_t> out;
  out.reserve(8 + size);
  appendBe16(out, source.port);
  appendBe16(out, destination.port);
  appendBe16(out, static_cast<std::uint16_t>(8 + size));
  appendBe16(out, 0);
  out.insert(out.end(), payload, payload + size);
  std::uint16_t c = internetChecksum(out.data(), out.size(),
                                     pseudoHeaderSum(source.address, destination.address, kIpProtocolUdp, out.size()));
  if (c == 0) c = 0xffff;  // 0 means "no checksum" in UDP
  storeBe16(out.data() + 6, c);
  return out;
}

std::vector<std::uint8_t> buildTcp(const Endpoint& source, const Endpoint& destination, std::uint32_t sequence,
                                   std::uint32_t acknowledgement, std::uint8_t flags, const std::uint8_t* payload,
                                   std::size_t size, std::uint16_t window) {
  std::vector<std::uint8_t> out;
  out.reserve(20 + size);
  appendBe16(out, source.port);
  appendBe16(out, destination.port);
  appendBe32(out, sequence);
  appendBe32(out, acknowledgement);
  out.push_back(5 << 4);  // data offset 5 words
  out.push_back(flags);
  appendBe16(out, window);
  appendBe16(out, 0);  // checksum
  appendBe16(out, 0);  // urgent pointer
  out.insert(out.end(), payload, payload + size);
  storeBe16(out.data() + 16,
            internetChecksum(out.data(), out.size(),
                             pseudoHeaderSum(source.address, destination.address, kIpProtocolTcp, out.size())));
  return out;
}

std::vector<std::uint8_t> buildIpv4Fragment(const Ipv4HeaderFields& header, const std::uint8_t* data, std::size_t size,
                                            std::uint32_t offset, bool more_fragments) {
  std::vector<std::uint8_t> out;
  out.reserve(20 + size);
  appendFragmentHeader(out, header, size, offset, more_fragments);
  out.insert(out.end(), data, data + size);
  return out;
}

std::vector<std::uint8_t> buildIpv4(const Ipv4HeaderFields& header, const std::vector<std::uint8_t>& ip_payload) {
  return buildIpv4Fragment(header, ip_payload.data(), ip_payload.size(), 0, false);
}

std::vector<std::vector<std::uint8_t>> fragmentIpv4(const Ipv4HeaderFields& header,
                                                    const std::vector<std::uint8_t>& ip_payload, std::size_t mtu) {
  std::vector<std::vector<std::uint8_t>> out;
  if (ip_payload.size() + 20 <= mtu) {
    out.push_back(buildIpv4(header, ip_payload));
    return out;
  }
  const std::size_t piece = std::max<std::size_t>(8, (mtu - 20) / 8 * 8);
  for (std::size_t at = 0; at < ip_payload.size(); at += piece) {
    const std::size_t n = std::min(piece, ip_payload.size() - at);
    out.push_back(buildIpv4Fragment(header, ip_payload.data() + at, n, static_cast<std::uint32_t>(at),
                                    at + n < ip_payload.size()));
  }
  return out;
}

std::vector<std::uint8_t> wrapLinkLayer(LinkType type, const std::vector<std::uint8_t>& ip_packet) {
  std::vector<std::uint8_t> out;
  // Locally administered MACs (02:...): recognisable in Wireshark as made up.
  static const std::uint8_t kDroneMac[6] = {0x02, 0x00, 0x00, 0x00, 0x00, 0x01};
  static const std::uint8_t kClientMac[6] = {0x02, 0x00, 0x00, 0x00, 0x00, 0x02};
  switch (type) {
    case LinkType::kNull:
      // Host byte order, as BSD writes it; x86 and ARM Linux are little-endian.
      out = {2, 0, 0, 0};
      break;
    case LinkType::kLoop:
      out = {0, 0, 0, 2};
      break;
    case LinkType::kEthernet:
      out.insert(out.end(), kClientMac, kClientMac + 6);
      out.insert(out.end(), kDroneMac, kDroneMac + 6);
      appendBe16(out, kEtherTypeIpv4);
      break;
    case LinkType::kRaw:
    case LinkType::kIpv4:
      break;
    case LinkType::kLinuxSll:
      appendBe16(out, 0);  // packet type: to us
      appendBe16(out, 1);  // ARPHRD_ETHER
      appendBe16(out, 6);  // address length
      out.insert(out.end(), kDroneMac, kDroneMac + 6);
      out.push_back(0);
      out.push_back(0);
      appendBe16(out, kEtherTypeIpv4);
      break;
    case LinkType::kLinuxSll2:
      appendBe16(out, kEtherTypeIpv4);
      appendBe16(out, 0);  // reserved
      appendBe32(out, 1);  // interface index
      appendBe16(out, 1);  // ARPHRD_ETHER
      out.push_back(0);    // packet type: to us
      out.push_back(6);    // address length
      out.insert(out.end(), kDroneMac, kDroneMac + 6);
      out.push_back(0);
      out.push_back(0);
      break;
  }
  out.insert(out.end(), ip_packet.begin(), ip_packet.end());
  return out;
}

}  // namespace core
}  // namespace ardrone_nav
