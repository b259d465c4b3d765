/**
 * @file pcap_reader.h
 * @brief Reading capture files (pcap and pcapng, through libpcap): raw records, and complete IPv4 datagrams.
 *
 * PcapReader gives the records as libpcap reads them. CaptureReader builds on it what the tools and the
 * replay link need: the link layer decoded (Ethernet, Linux SLL/SLL2 from `tcpdump -i any`, raw IP, BSD
 * loopback), IPv4 parsed and fragments reassembled, so that each call yields one complete IPv4 datagram
 * (parse its UDP or TCP header with packet.h; feed TCP segments to a TcpReassembler). Records that are not IPv4
 * (ARP, IPv6, ...) are skipped and counted.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ardrone_nav/core/net/ipv4_reassembler.h"
#include "ardrone_nav/core/net/net_error.h"
#include "ardrone_nav/core/net/packet.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// One record of a capture file. data points into the reader's buffer, valid until its next call.
struct PcapRecord {
  std::size_t index = 0;          ///< 1-based record number, as Wireshark numbers frames
  std::uint64_t file_offset = 0;  ///< where the record starts in the file (pcap; for pcapng, its block)
  double timestamp = 0.0;         ///< capture time, seconds since the epoch (nanosecond resolution when stored)
  std::size_t original_length = 0;  ///< length on the wire
  const std::uint8_t* data = nullptr;
  std::size_t captured_length = 0;  ///< bytes present (< original_length when the snap length cut the frame)
};

/// An error in a capture, located by record: the message reads "pcap record 12 (file offset 3456), byte 34: ...".
struct CaptureError {
  PacketErrorCode code = PacketErrorCode::kCaptureFile;
  std::size_t record = 0;         ///< 1-based record number (0: the file as a whole)
  std::uint64_t file_offset = 0;  ///< of the record
  std::size_t offset = 0;         ///< byte offset within the record's captured bytes
  std::string message;            ///< the problem, with the location already spelled out
  bool fatal = false;             ///< the file cannot be read further (a truncated or damaged record)
};

/// Reads a capture file record by record. Movable, not copyable; closes the file on destruction.
class PcapReader {
 public:
  PcapReader();
  PcapReader(PcapReader&&) noexcept;
  PcapReader& operator=(PcapReader&&) noexcept;
  ~PcapReader();

  /// Opens a pcap or pcapng file (kCapture with libpcap's message when it is not one).
  static Result<PcapReader, NetError> open(const std::string& path);
  /// Reads a capture held in memory (fuzzers, tests); the reader keeps its own copy.
  static Result<PcapReader, NetError> openMemory(std::vector<std::uint8_t> bytes);

  /// The file's link type, or kCapture when it is one this reader does not decode.
  Result<LinkType, NetError> linkType() const;
  /// libpcap's DLT number of the file.
  int datalink() const;

  /**
   * @brief The next record, nothing at the end of the file, or a fatal CaptureError when the file is damaged
   * (e.g. the last record is cut short); after an error every call returns nothing.
   */
  Result<std::optional<PcapRecord>, CaptureError> next();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Counters of what a CaptureReader saw.
struct CaptureStats {
  std::size_t records = 0;
  std::size_t non_ipv4 = 0;          ///< records skipped (ARP, IPv6, other EtherTypes)
  std::size_t malformed = 0;         ///< records reported as errors
  std::size_t snapped = 0;           ///< records shorter than on the wire (snap length)
  std::size_t datagrams = 0;         ///< complete datagrams returned
};

/// A complete UDP datagram of a capture (reassembled from its IPv4 fragments), owning its payload.
struct CapturedUdpDatagram {
  Endpoint source;
  Endpoint destination;
  std::vector<std::uint8_t> payload;  ///< the UDP payload (without the 8-byte header)
  double timestamp = 0.0;             ///< capture time of the fragment that completed it
  std::size_t record = 0;             ///< pcap record of that fragment
  std::size_t fragments = 1;          ///< IPv4 fragments it came in
};

/// Options of a CaptureReader.
struct CaptureOptions {
  Ipv4ReassemblerOptions reassembly;
};

/**
 * @brief Complete IPv4 datagrams from a capture file, with IPv4 reassembly.
 *
 * An error concerns one record (a malformed header, a conflicting fragment): it is returned by next(), and the
 * following call carries on with the next record, unless the error is fatal (the file itself is damaged).
 */
class CaptureReader {
 public:
  static Result<CaptureReader, NetError> open(const std::string& path, const CaptureOptions& options = {});
  static Result<CaptureReader, NetError> openMemory(std::vector<std::uint8_t> bytes,
                                                    const CaptureOptions& options = {});

  /// The next complete datagram (its record is that of the fragment completing it), nothing at the end.
  Result<std::optional<Ipv4Datagram>, CaptureError> next();

  /**
   * @brief The next complete UDP datagram, skipping datagrams of other protocols; nothing at the end. A UDP
   * header that contradicts its datagram is an error (kBadUdpLength, kTruncated) of the completing record, with
   * the offset counted from the start of the UDP header.
   */
  Result<std::optional<CapturedUdpDatagram>, CaptureError> nextUdp();

  LinkType linkType() const { return link_type_; }
  const CaptureStats& stats() const { return stats_; }
  const Ipv4ReassemblerStats& reassemblyStats() const { return reassembler_.stats(); }
  /// Incomplete datagrams still waiting for fragments (at the end of the file: fragments the capture lost).
  std::size_t pendingDatagrams() const { return reassembler_.pendingDatagrams(); }

 private:
  CaptureReader(PcapReader reader, LinkType link_type, const CaptureOptions& options)
      : reader_(std::move(reader)), link_type_(link_type), reassembler_(options.reassembly) {}
  static Result<CaptureReader, NetError> make(Result<PcapReader, NetError> reader, const CaptureOptions& options);

  PcapReader reader_;
  LinkType link_type_;
  Ipv4Reassembler reassembler_;
  CaptureStats stats_;
};

/// "pcap record N (file offset F), byte B: " — the prefix CaptureError messages start with.
std::string describeRecordLocation(std::size_t record, std::uint64_t file_offset, std::size_t offset);

}  // namespace core
}  // namespace ardrone_nav
