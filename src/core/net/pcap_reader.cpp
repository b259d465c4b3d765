#include "ardrone_nav/core/net/pcap_reader.h"

#include <pcap/pcap.h>

#include <cerrno>
#include <cstdio>
#include <system_error>
#include <utility>

namespace ardrone_nav {
namespace core {

namespace {

// LINKTYPE_RAW as stored in files; libpcap normally maps it to DLT_RAW, but accept it unmapped too.
constexpr int kLinktypeRawInFile = 101;

NetError captureOpenError(const std::string& what, const char* errbuf) {
  return NetError{NetErrorCode::kCapture, 0, "cannot read capture " + what + ": " + errbuf};
}

}  // namespace

std::string describeRecordLocation(std::size_t record, std::uint64_t file_offset, std::size_t offset) {
  return "pcap record " + std::to_string(record) + " (file offset " + std::to_string(file_offset) + "), byte " +
         std::to_string(offset) + ": ";
}

// ---------------------------------------------------------------------------------------------------------------

struct PcapReader::Impl {
  pcap_t* pcap = nullptr;
  std::vector<std::uint8_t> memory;  // backs the fmemopen stream of openMemory(); outlives pcap (see ~Impl)
  std::size_t index = 0;
  bool failed = false;

  ~Impl() {
    if (pcap != nullptr) pcap_close(pcap);  // closes the FILE as well
  }
};

PcapReader::PcapReader() = default;
PcapReader::PcapReader(PcapReader&&) noexcept = default;
PcapReader& PcapReader::operator=(PcapReader&&) noexcept = default;
PcapReader::~PcapReader() = default;

Result<PcapReader, NetError> PcapReader::open(const std::string& path) {
  char errbuf[PCAP_ERRBUF_SIZE] = {0};
  pcap_t* p = pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, errbuf);
  if (p == nullptr) return captureOpenError(path, errbuf);
  PcapReader r;
  r.impl_ = std::make_unique<Impl>();
  r.impl_->pcap = p;
  return r;
}

Result<PcapReader, NetError> PcapReader::openMemory(std::vector<std::uint8_t> bytes) {
  if (bytes.empty()) return NetError{NetErrorCode::kCapture, 0, "cannot read capture from memory: it is empty"};
  PcapReader r;
  r.impl_ = std::make_unique<Impl>();
  r.impl_->memory = std::move(bytes);
  FILE* f = fmemopen(r.impl_->memory.data(), r.impl_->memory.size(), "rb");
  if (f == nullptr) {
    const int e = errno;
    return NetError{NetErrorCode::kSystem, e,
                    "cannot read capture from memory: fmemopen: " + std::error_code(e, std::generic_category()).message()};
  }
  char errbuf[PCAP_ERRBUF_SIZE] = {0};
  pcap_t* p = pcap_fopen_offline_with_tstamp_precision(f, PCAP_TSTAMP_PRECISION_NANO, errbuf);
  if (p == nullptr) {
    std::fclose(f);  // libpcap leaves the stream to the caller when it fails
    return captureOpenError("from memory", errbuf);
  }
  r.impl_->pcap = p;
  return r;
}

int PcapReader::datalink() const { return impl_ && impl_->pcap ? pcap_datalink(impl_->pcap) : -1; }

Result<LinkType, NetError> PcapReader::linkType() const {
  const int dlt = datalink();
  switch (dlt) {
    case DLT_NULL: return LinkType::kNull;
    case DLT_LOOP: return LinkType::kLoop;
    case DLT_EN10MB: return LinkType::kEthernet;
    case DLT_RAW:
    case kLinktypeRawInFile: return LinkType::kRaw;
    case DLT_IPV4: return LinkType::kIpv4;
    case DLT_LINUX_SLL: return LinkType::kLinuxSll;
    case DLT_LINUX_SLL2: return LinkType::kLinuxSll2;
    default: break;
  }
  const char* name = dlt >= 0 ? pcap_datalink_val_to_name(dlt) : nullptr;
  return NetError{NetErrorCode::kCapture, 0,
                  "capture link type " + std::to_string(dlt) + (name ? std::string(" (") + name + ")" : "") +
                      " is not supported (Ethernet, Linux SLL/SLL2, raw IP and loopback are)"};
}

Result<std::optional<PcapRecord>, CaptureError> PcapReader::next() {
  if (!impl_ || impl_->pcap == nullptr || impl_->failed) return std::optional<PcapRecord>();
  FILE* f = pcap_file(impl_->pcap);
  const long pos = f != nullptr ? std::ftell(f) : -1;
  const std::uint64_t file_offset = pos >= 0 ? static_cast<std::uint64_t>(pos) : 0;

  pcap_pkthdr* header = nullptr;
  const u_char* data = nullptr;
  const int rc = pcap_next_ex(impl_->pcap, &header, &data);
  if (rc == 1) {
    PcapRecord r;
    r.index = ++impl_->index;
    r.file_offset = file_offset;
    // With PCAP_TSTAMP_PRECISION_NANO, libpcap puts nanoseconds in tv_usec whatever the file's resolution.
    r.timestamp = static_cast<double>(header->ts.tv_sec) + static_cast<double>(header->ts.tv_usec) * 1e-9;
    r.original_length = header->len;
    r.data = data;
    r.captured_length = header->caplen;
    return std::optional<PcapRecord>(r);
  }
  if (rc == PCAP_ERROR_BREAK || rc == 0) return std::optional<PcapRecord>();  // end of file
  impl_->failed = true;
  CaptureError e;
  e.code = PacketErrorCode::kCaptureFile;
  e.record = impl_->index + 1;
  e.file_offset = file_offset;
  e.fatal = true;
  e.message = "pcap record " + std::to_string(e.record) + " (file offset " + std::to_string(file_offset) +
              "): " + pcap_geterr(impl_->pcap);
  return e;
}

// ---------------------------------------------------------------------------------------------------------------

Result<CaptureReader, NetError> CaptureReader::make(Result<PcapReader, NetError> reader,
                                                    const CaptureOptions& options) {
  if (!reader.ok()) return reader.error();
  auto type = reader.value().linkType();
  if (!type.ok()) return type.error();
  return CaptureReader(std::move(reader).value(), type.value(), options);
}

Result<CaptureReader, NetError> CaptureReader::open(const std::string& path, const CaptureOptions& options) {
  return make(PcapReader::open(path), options);
}

Result<CaptureReader, NetError> CaptureReader::openMemory(std::vector<std::uint8_t> bytes,
                                                          const CaptureOptions& options) {
  return make(PcapReader::openMemory(std::move(bytes)), options);
}

Result<std::optional<Ipv4Datagram>, CaptureError> CaptureReader::next() {
  for (;;) {
    auto r = reader_.next();
    if (!r.ok()) return r.error();
    if (!r.value()) return std::optional<Ipv4Datagram>();
    const PcapRecord& rec = *r.value();
    ++stats_.records;
    const bool snapped = rec.captured_length < rec.original_length;
    if (snapped) ++stats_.snapped;

    auto fail = [&](const PacketError& pe, std::size_t base) {
      ++stats_.malformed;
      CaptureError e;
      e.code = pe.code;
      e.record = rec.index;
      e.file_offset = rec.file_offset;
      e.offset = base + pe.offset;
      e.message = describeRecordLocation(rec.index, rec.file_offset, e.offset) + pe.message;
      if (pe.code == PacketErrorCode::kTruncated && snapped) {
        e.message += " (the capture kept " + std::to_string(rec.captured_length) + " of the " +
                     std::to_string(rec.original_length) + " bytes on the wire: snap length too small)";
      }
      return e;
    };

    auto link = decodeLinkLayer(link_type_, rec.data, rec.captured_length);
    if (!link.ok()) return fail(link.error(), 0);
    if (link.value().ether_type != kEtherTypeIpv4) {
      ++stats_.non_ipv4;
      continue;
    }
    const std::size_t at = link.value().header_length;
    auto ip = parseIpv4(rec.data + at, rec.captured_length - at);
    if (!ip.ok()) return fail(ip.error(), at);
    auto datagram = reassembler_.push(ip.value(), rec.timestamp, rec.index);
    if (!datagram.ok()) return fail(datagram.error(), at);
    if (datagram.value()) {
      ++stats_.datagrams;
      return std::move(datagram.value());
    }
  }
}

Result<std::optional<CapturedUdpDatagram>, CaptureError> CaptureReader::nextUdp() {
  for (;;) {
    auto next = this->next();
    if (!next.ok()) return next.error();
    if (!next.value()) return std::optional<CapturedUdpDatagram>();
    Ipv4Datagram& d = *next.value();
    if (d.protocol != kIpProtocolUdp) continue;
    auto udp = parseUdp(d.source, d.destination, d.payload.data(), d.payload.size());
    if (!udp.ok()) {
      ++stats_.malformed;
      CaptureError e;
      e.code = udp.error().code;
      e.record = d.record;
      e.offset = udp.error().offset;
      e.message = "pcap record " + std::to_string(d.record) + ", UDP header byte " + std::to_string(e.offset) +
                  " of the datagram from " + ipv4ToString(d.source) + " to " + ipv4ToString(d.destination) + ": " +
                  udp.error().message;
      return e;
    }
    CapturedUdpDatagram u;
    u.source = udp.value().source;
    u.destination = udp.value().destination;
    u.timestamp = d.timestamp;
    u.record = d.record;
    u.fragments = d.fragments;
    // Reuse the datagram's buffer: drop the UDP header in place instead of copying the payload out.
    const auto begin = static_cast<std::ptrdiff_t>(udp.value().payload - d.payload.data());
    d.payload.resize(static_cast<std::size_t>(begin) + udp.value().payload_size);
    d.payload.erase(d.payload.begin(), d.payload.begin() + begin);
    u.payload = std::move(d.payload);
    return std::optional<CapturedUdpDatagram>(std::move(u));
  }
}

}  // namespace core
}  // namespace ardrone_nav
