#include "ardrone_nav/core/net/pcap_writer.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <system_error>

#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/util/byte_io.h"

namespace ardrone_nav {
namespace core {

namespace {

constexpr std::uint32_t kMagicMicroseconds = 0xa1b2c3d4u;
constexpr std::uint32_t kMagicNanoseconds = 0xa1b23c4du;

NetError ioError(const std::string& operation, int e) {
  return NetError{NetErrorCode::kSystem, e, operation + ": " + std::error_code(e, std::generic_category()).message()};
}

}  // namespace

std::uint32_t linkTypeFileValue(LinkType type) {
  switch (type) {
    case LinkType::kNull: return 0;
    case LinkType::kEthernet: return 1;
    case LinkType::kRaw: return 101;
    case LinkType::kLoop: return 108;
    case LinkType::kLinuxSll: return 113;
    case LinkType::kIpv4: return 228;
    case LinkType::kLinuxSll2: return 276;
  }
  return 1;
}

void PcapWriter::FileCloser::operator()(std::FILE* f) const {
  if (f != nullptr) std::fclose(f);
}

Result<PcapWriter, NetError> PcapWriter::open(const std::string& path, LinkType link_type,
                                              bool nanosecond_timestamps) {
  PcapWriter w;
  w.file_.reset(std::fopen(path.c_str(), "wb"));
  if (!w.file_) return ioError("cannot create capture " + path, errno);
  w.path_ = path;
  w.link_type_ = link_type;
  w.nanosecond_ = nanosecond_timestamps;
  w.writeHeader();
  auto s = w.flush();
  if (!s.ok()) return s.error();
  return w;
}

PcapWriter PcapWriter::inMemory(LinkType link_type, bool nanosecond_timestamps) {
  PcapWriter w;
  w.in_memory_ = true;
  w.path_ = "(memory)";
  w.link_type_ = link_type;
  w.nanosecond_ = nanosecond_timestamps;
  w.writeHeader();
  return w;
}

void PcapWriter::writeHeader() {
  std::vector<std::uint8_t> h;
  ByteWriter out(h);
  out.write<std::uint32_t>(nanosecond_ ? kMagicNanoseconds : kMagicMicroseconds);
  out.write<std::uint16_t>(2);  // version 2.4
  out.write<std::uint16_t>(4);
  out.write<std::int32_t>(0);   // thiszone
  out.write<std::uint32_t>(0);  // sigfigs
  out.write<std::uint32_t>(kSnapLength);
  out.write<std::uint32_t>(linkTypeFileValue(link_type_));
  append(h.data(), h.size());
}

NetStatus PcapWriter::append(const std::uint8_t* data, std::size_t size) {
  if (in_memory_) {
    memory_.insert(memory_.end(), data, data + size);
    return netOk();
  }
  if (!file_) return NetError{NetErrorCode::kInvalidArgument, 0, "pcap write: the writer is not open"};
  if (std::fwrite(data, 1, size, file_.get()) != size) return ioError("pcap write " + path_, errno);
  return netOk();
}

NetStatus PcapWriter::writeRecord(double timestamp, const std::uint8_t* frame, std::size_t size,
                                  std::size_t original_length) {
  if (!in_memory_ && !file_) return NetError{NetErrorCode::kInvalidArgument, 0, "pcap write: the writer is not open"};
  if (size > kSnapLength) {
    return NetError{NetErrorCode::kInvalidArgument, 0,
                    "pcap write: a " + std::to_string(size) + "-byte frame exceeds the snap length"};
  }
  const double units = nanosecond_ ? 1e9 : 1e6;
  const double t = std::max(0.0, timestamp);
  auto seconds = static_cast<std::uint64_t>(std::floor(t));
  auto fraction = static_cast<std::uint64_t>(std::llround((t - static_cast<double>(seconds)) * units));
  if (fraction >= static_cast<std::uint64_t>(units)) {  // rounding carried into the next second
    ++seconds;
    fraction -= static_cast<std::uint64_t>(units);
  }
  std::vector<std::uint8_t> h;
  ByteWriter out(h);
  out.write<std::uint32_t>(static_cast<std::uint32_t>(seconds));
  out.write<std::uint32_t>(static_cast<std::uint32_t>(fraction));
  out.write<std::uint32_t>(static_cast<std::uint32_t>(size));
  out.write<std::uint32_t>(static_cast<std::uint32_t>(original_length == 0 ? size : original_length));
  auto s = append(h.data(), h.size());
  if (!s.ok()) return s;
  s = append(frame, size);
  if (!s.ok()) return s;
  ++records_;
  return netOk();
}

NetStatus PcapWriter::writeIpv4(double timestamp, const std::vector<std::uint8_t>& ip_packet) {
  return writeRecord(timestamp, wrapLinkLayer(link_type_, ip_packet));
}

NetStatus PcapWriter::flush() {
  if (file_ && std::fflush(file_.get()) != 0) return ioError("pcap flush " + path_, errno);
  return netOk();
}

NetStatus PcapWriter::close() {
  if (!file_) return netOk();
  std::FILE* f = file_.release();
  if (std::fclose(f) != 0) return ioError("pcap close " + path_, errno);
  return netOk();
}

}  // namespace core
}  // namespace ardrone_nav
