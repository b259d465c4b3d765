/**
 * @file pcap_writer.h
 * @brief Writing classic pcap files (the format every capture tool reads): test fixtures, recorded sessions.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "ardrone_nav/core/net/net_error.h"
#include "ardrone_nav/core/net/packet.h"

namespace ardrone_nav {
namespace core {

/// The LINKTYPE_ number stored in a pcap file for a link type.
std::uint32_t linkTypeFileValue(LinkType type);

/**
 * @brief Writes a pcap file (little-endian, microsecond or nanosecond timestamps) record by record, to a file or
 * to memory. Movable, not copyable; the file is flushed and closed on destruction.
 */
class PcapWriter {
 public:
  static constexpr std::uint32_t kSnapLength = 262144;

  PcapWriter() = default;  ///< writes nowhere; every write fails with kInvalidArgument

  /// Creates (truncates) path and writes the file header.
  static Result<PcapWriter, NetError> open(const std::string& path, LinkType link_type = LinkType::kEthernet,
                                           bool nanosecond_timestamps = false);
  /// A writer that keeps the file in memory (bytes()).
  static PcapWriter inMemory(LinkType link_type = LinkType::kEthernet, bool nanosecond_timestamps = false);

  /// One record holding frame as captured; original_length is the length on the wire (0: the frame's size).
  NetStatus writeRecord(double timestamp, const std::uint8_t* frame, std::size_t size,
                        std::size_t original_length = 0);
  NetStatus writeRecord(double timestamp, const std::vector<std::uint8_t>& frame) {
    return writeRecord(timestamp, frame.data(), frame.size());
  }
  /// One IPv4 packet, wrapped in this file's link layer (see wrapLinkLayer).
  NetStatus writeIpv4(double timestamp, const std::vector<std::uint8_t>& ip_packet);

  /// Flushes buffered records to the file.
  NetStatus flush();
  /// Flushes and closes; further writes fail.
  NetStatus close();

  LinkType linkType() const { return link_type_; }
  std::size_t records() const { return records_; }
  /// The file as written so far (memory writers only; empty for file writers).
  const std::vector<std::uint8_t>& bytes() const { return memory_; }

 private:
  struct FileCloser {
    void operator()(std::FILE* f) const;
  };

  NetStatus append(const std::uint8_t* data, std::size_t size);
  void writeHeader();

  std::unique_ptr<std::FILE, FileCloser> file_;
  bool in_memory_ = false;
  std::vector<std::uint8_t> memory_;
  std::string path_;
  LinkType link_type_ = LinkType::kEthernet;
  bool nanosecond_ = false;
  std::size_t records_ = 0;
};

}  // namespace core
}  // namespace ardrone_nav
