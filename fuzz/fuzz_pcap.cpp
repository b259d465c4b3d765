// libFuzzer: a whole capture file (what navdata_dump --pcap and pave_dump --pcap read), through libpcap, the
// link-layer decoders, IPv4 reassembly, UDP/TCP parsing and TCP stream reassembly.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core;
  CaptureOptions options;
  options.reassembly.max_pending_datagrams = 8;
  options.reassembly.max_pending_bytes = 256 * 1024;
  auto reader = CaptureReader::openMemory(std::vector<std::uint8_t>(data, data + size), options);
  if (!reader.ok()) return 0;
  TcpReassemblerOptions tcp_options;
  tcp_options.max_flows = 8;
  tcp_options.max_buffered_bytes_per_flow = 256 * 1024;
  TcpReassembler tcp(tcp_options);
  std::vector<TcpStreamEvent> events;
  for (int guard = 0; guard < 100000; ++guard) {
    auto next = reader.value().next();
    if (!next.ok()) {
      if (next.error().message.empty()) __builtin_trap();  // every error must say what is wrong
      if (next.error().fatal) break;
      continue;
    }
    if (!next.value()) break;
    const Ipv4Datagram& d = *next.value();
    if (d.payload.size() > 65535) __builtin_trap();
    (void)parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
    auto segment = parseTcp(d.source, d.destination, d.payload.data(), d.payload.size());
    if (segment.ok()) {
      events.clear();
      tcp.push(segment.value(), d.timestamp, events, d.record);
    }
    if (reader.value().pendingDatagrams() > 8 || tcp.flowCount() > 8) __builtin_trap();
  }
  events.clear();
  tcp.flush(events);
  return 0;
}
