// libFuzzer: raw captured frames without libpcap in the way, so that the fuzzer steers the net module's own
// parsers directly. Input: byte 0 selects the link type; then records of {uint8 time step, uint16 LE length,
// bytes}. Checks the reassemblers' memory bounds and that TCP stream offsets stay contiguous.
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

#include "ardrone_nav/core/net/ipv4_reassembler.h"
#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core;
  if (size < 1) return 0;
  static const LinkType kTypes[] = {LinkType::kNull,  LinkType::kLoop,     LinkType::kEthernet, LinkType::kRaw,
                                    LinkType::kIpv4,  LinkType::kLinuxSll, LinkType::kLinuxSll2};
  const LinkType type = kTypes[data[0] % 7];
  Ipv4ReassemblerOptions ip_options;
  ip_options.max_pending_datagrams = 4;
  ip_options.max_pending_bytes = 16 * 1024;
  ip_options.max_fragments_per_datagram = 32;
  ip_options.timeout = 1.0;
  Ipv4Reassembler ip(ip_options);
  TcpReassemblerOptions tcp_options;
  tcp_options.max_flows = 4;
  tcp_options.max_buffered_bytes_per_flow = 16 * 1024;
  tcp_options.gap_timeout = 0.5;
  TcpReassembler tcp(tcp_options);
  std::vector<TcpStreamEvent> events;
  std::map<TcpFlowKey, std::uint64_t> next_offset;

  auto check = [&]() {
    for (const auto& e : events) {
      std::uint64_t& next = next_offset[e.flow];
      if (e.type == TcpEventType::kOpen) next = 0;
      if (e.stream_offset != next) __builtin_trap();
      if (e.type == TcpEventType::kData) next += e.data.size();
      if (e.type == TcpEventType::kGap) next += e.gap_length;
    }
    events.clear();
  };

  double now = 0.0;
  std::size_t at = 1;
  while (at + 3 <= size) {
    now += data[at] * 0.01;
    const std::size_t n = static_cast<std::size_t>(data[at + 1]) | (static_cast<std::size_t>(data[at + 2]) << 8);
    at += 3;
    // An exact-size copy, so that any over-read past the frame is caught by ASan.
    std::vector<std::uint8_t> frame(data + at, data + at + std::min(n, size - at));
    at += frame.size();
    auto link = decodeLinkLayer(type, frame.data(), frame.size());
    if (!link.ok() || link.value().ether_type != kEtherTypeIpv4) continue;
    if (link.value().header_length > frame.size()) __builtin_trap();
    const std::size_t h = link.value().header_length;
    auto packet = parseIpv4(frame.data() + h, frame.size() - h);
    if (!packet.ok()) continue;
    auto datagram = ip.push(packet.value(), now);
    if (ip.pendingDatagrams() > 4 || ip.pendingBytes() > 16 * 1024 + 65535) __builtin_trap();
    if (!datagram.ok() || !datagram.value()) continue;
    const Ipv4Datagram& d = *datagram.value();
    (void)parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
    auto segment = parseTcp(d.source, d.destination, d.payload.data(), d.payload.size());
    if (!segment.ok()) continue;
    tcp.push(segment.value(), now, events);
    check();
    if (tcp.flowCount() > 4) __builtin_trap();
  }
  tcp.flush(events);
  check();
  return 0;
}
