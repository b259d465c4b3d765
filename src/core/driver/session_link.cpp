#include "ardrone_nav/core/driver/session_link.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <thread>

#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/pcap_reader.h"
#include "ardrone_nav/core/net/tcp_reassembler.h"

namespace ardrone_nav {
namespace core {

namespace {

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr std::uint8_t kTrigger[4] = {1, 0, 0, 0};
// Initial sequence number of recorded video connections: any value works, a fixed one keeps files comparable.
constexpr std::uint32_t kRecordedIsn = 1000;

}  // namespace

// ================================================================================================================
// RecordingLink

RecordingLink::RecordingLink(std::unique_ptr<Link> inner, PcapWriter writer, StampClock stamp_clock,
                             const RecordingOptions& options)
    : inner_(std::move(inner)), stamp_clock_(std::move(stamp_clock)), options_(options), writer_(std::move(writer)) {}

RecordingLink::~RecordingLink() {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  writer_.flush();
}

Result<std::unique_ptr<RecordingLink>, NetError> RecordingLink::open(std::unique_ptr<Link> inner,
                                                                     const std::string& path, StampClock stamp_clock,
                                                                     const RecordingOptions& options) {
  auto writer = PcapWriter::open(path, options.link_type, true);
  if (!writer.ok()) return writer.error();
  return Result<std::unique_ptr<RecordingLink>, NetError>(std::unique_ptr<RecordingLink>(
      new RecordingLink(std::move(inner), std::move(writer).value(), std::move(stamp_clock), options)));
}

std::unique_ptr<RecordingLink> RecordingLink::inMemory(std::unique_ptr<Link> inner, StampClock stamp_clock,
                                                       const RecordingOptions& options) {
  return std::unique_ptr<RecordingLink>(new RecordingLink(
      std::move(inner), PcapWriter::inMemory(options.link_type, true), std::move(stamp_clock), options));
}

std::vector<std::uint8_t> RecordingLink::bytes() const {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  return writer_.bytes();
}

std::uint64_t RecordingLink::records() const {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  return writer_.records();
}

std::uint64_t RecordingLink::writeErrors() const {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  return write_errors_;
}

NetStatus RecordingLink::flush() {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  return writer_.flush();
}

Endpoint RecordingLink::client(std::uint16_t port) const {
  std::uint32_t address = options_.client_address;
  if (address == 0) address = inner_->navdataLocalEndpoint().address;
  if (address == 0) address = (inner_->drone().address >> 24) == 127 ? 0x7f000001u : 0xC0A80102u;
  return Endpoint(address, port);
}

void RecordingLink::writeUdp(double t, const Endpoint& from, const Endpoint& to, const std::uint8_t* data,
                             std::size_t size) {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  Ipv4HeaderFields ip;
  ip.source = from.address;
  ip.destination = to.address;
  ip.protocol = kIpProtocolUdp;
  ip.identification = ip_id_++;
  // One unfragmented packet per datagram: the capture is about the bytes the driver saw, not the Wi-Fi MTU.
  if (!writer_.writeIpv4(t, buildIpv4(ip, buildUdp(from, to, data, size))).ok()) ++write_errors_;
}

void RecordingLink::writeTcp(double t, std::uint8_t flags, const std::uint8_t* data, std::size_t size) {
  // writer_mutex_ held by the caller.
  const Endpoint from = inner_->drone().video();
  Ipv4HeaderFields ip;
  ip.source = from.address;
  ip.destination = video_client_.address;
  ip.protocol = kIpProtocolTcp;
  ip.identification = ip_id_++;
  if (!writer_.writeIpv4(t, buildIpv4(ip, buildTcp(from, video_client_, video_seq_, 1, flags, data, size))).ok()) {
    ++write_errors_;
  }
  video_seq_ += static_cast<std::uint32_t>(size) + ((flags & (kTcpSyn | kTcpFin)) != 0 ? 1u : 0u);
}

void RecordingLink::endVideoStream(double t) {
  std::lock_guard<std::mutex> lock(writer_mutex_);
  if (!video_recording_) return;
  writeTcp(t, kTcpFin | kTcpAck, nullptr, 0);
  video_recording_ = false;
}

NetStatus RecordingLink::sendAt(const char* data, std::size_t size) {
  NetStatus status = inner_->sendAt(data, size);
  if (status.ok()) {
    // The AT socket's own port is not part of the Link interface; the records use the navdata socket's port + 2,
    // which keeps the AT flow apart from the navdata flow in Wireshark.
    const Endpoint local = client(static_cast<std::uint16_t>(inner_->navdataLocalEndpoint().port + 2));
    writeUdp(stamp_clock_(), local, inner_->drone().at(), reinterpret_cast<const std::uint8_t*>(data), size);
  }
  return status;
}

NetStatus RecordingLink::sendNavdataTrigger() {
  NetStatus status = inner_->sendNavdataTrigger();
  if (status.ok()) {
    writeUdp(stamp_clock_(), client(inner_->navdataLocalEndpoint().port), inner_->drone().navdata(), kTrigger,
             sizeof kTrigger);
  }
  return status;
}

Result<LinkDatagram, NetError> RecordingLink::receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                             Timeout timeout) {
  auto got = inner_->receiveNavdata(buffer, capacity, timeout);
  if (got.ok()) {
    const LinkDatagram& d = got.value();
    writeUdp(d.arrival, d.source, client(inner_->navdataLocalEndpoint().port), buffer, d.size);
  }
  return got;
}

NetStatus RecordingLink::openVideo(Timeout timeout) {
  endVideoStream(stamp_clock_());
  NetStatus status = inner_->openVideo(timeout);
  if (status.ok()) {
    std::lock_guard<std::mutex> lock(writer_mutex_);
    video_client_ = client(inner_->videoLocalEndpoint().port);
    video_seq_ = kRecordedIsn;
    video_recording_ = true;
    writeTcp(stamp_clock_(), kTcpSyn | kTcpAck, nullptr, 0);  // the drone's SYN-ACK starts its byte stream
  }
  return status;
}

Result<LinkChunk, NetError> RecordingLink::readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) {
  auto got = inner_->readVideo(buffer, capacity, timeout);
  if (got.ok()) {
    std::lock_guard<std::mutex> lock(writer_mutex_);
    if (video_recording_) writeTcp(got.value().arrival, kTcpAck | kTcpPsh, buffer, got.value().size);
  } else if (got.error().code == NetErrorCode::kClosed) {
    endVideoStream(stamp_clock_());
  }
  return got;
}

void RecordingLink::closeVideo() {
  endVideoStream(stamp_clock_());
  inner_->closeVideo();
}

// ================================================================================================================
// ReplayLink

Result<std::unique_ptr<ReplayLink>, NetError> ReplayLink::open(const std::string& path, const DroneEndpoints& drone,
                                                               const ReplayOptions& options) {
  auto reader = CaptureReader::open(path);
  if (!reader.ok()) return reader.error();
  return load(std::unique_ptr<ReplayLink>(new ReplayLink(drone, options)), reader.value());
}

Result<std::unique_ptr<ReplayLink>, NetError> ReplayLink::openMemory(std::vector<std::uint8_t> capture,
                                                                     const DroneEndpoints& drone,
                                                                     const ReplayOptions& options) {
  auto reader = CaptureReader::openMemory(std::move(capture));
  if (!reader.ok()) return reader.error();
  return load(std::unique_ptr<ReplayLink>(new ReplayLink(drone, options)), reader.value());
}

Result<std::unique_ptr<ReplayLink>, NetError> ReplayLink::load(std::unique_ptr<ReplayLink> link,
                                                               CaptureReader& reader) {
  const DroneEndpoints& drone = link->drone_;
  struct Udp {
    double time;
    Endpoint source, destination;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Udp> udp;
  bool have_client = false;
  Endpoint client;
  TcpReassembler tcp;
  std::vector<TcpStreamEvent> events;
  std::map<TcpFlowKey, std::size_t> open_connection;  // flow -> index in connections_

  auto handleEvents = [&] {
    for (auto& e : events) {
      if (e.flow.source != drone.video()) continue;  // only the drone's video stream reaches the client's socket
      if (e.type == TcpEventType::kOpen) {
        link->connections_.push_back(Connection{e.flow.destination, {}});
        open_connection[e.flow] = link->connections_.size() - 1;
        continue;
      }
      auto it = open_connection.find(e.flow);
      if (it == open_connection.end()) continue;
      if (e.type == TcpEventType::kData) {
        link->connections_[it->second].chunks.push_back(Item{e.timestamp, e.flow.source, std::move(e.data)});
      } else if (e.type == TcpEventType::kClose || e.type == TcpEventType::kReset) {
        open_connection.erase(it);
      }
    }
    events.clear();
  };

  for (;;) {
    auto next = reader.next();
    if (!next.ok()) {
      if (next.error().fatal) {
        return NetError{NetErrorCode::kCapture, 0, "replay: " + next.error().message};
      }
      continue;  // one malformed record: the rest of the capture is still good
    }
    if (!next.value()) break;
    const Ipv4Datagram& dg = *next.value();
    if (dg.protocol == kIpProtocolUdp) {
      auto u = parseUdp(dg.source, dg.destination, dg.payload.data(), dg.payload.size());
      if (!u.ok()) continue;
      const UdpPacket& p = u.value();
      if (p.destination == drone.navdata()) {
        if (!have_client) {
          client = p.source;  // the trigger comes from the client's navdata socket
          have_client = true;
        }
        continue;
      }
      if (p.destination == drone.at()) {
        ++link->contents_.at_datagrams;
        continue;
      }
      udp.push_back(Udp{dg.timestamp, p.source, p.destination,
                        std::vector<std::uint8_t>(p.payload, p.payload + p.payload_size)});
    } else if (dg.protocol == kIpProtocolTcp) {
      auto t = parseTcp(dg.source, dg.destination, dg.payload.data(), dg.payload.size());
      if (!t.ok()) continue;
      tcp.push(t.value(), dg.timestamp, events, dg.record);
      handleEvents();
    }
  }
  tcp.flush(events);
  handleEvents();

  if (!have_client) {
    for (const Udp& u : udp) {
      if (u.source == drone.navdata()) {
        client = u.destination;
        have_client = true;
        break;
      }
    }
  }
  if (have_client) {
    for (Udp& u : udp) {
      if (u.destination == client) link->navdata_.push_back(Item{u.time, u.source, std::move(u.bytes)});
    }
  }
  // The client's video connections only (the capture may hold other clients of the same drone).
  link->connections_.erase(std::remove_if(link->connections_.begin(), link->connections_.end(),
                                          [&](const Connection& c) {
                                            return have_client && c.client.address != client.address;
                                          }),
                           link->connections_.end());

  ReplayContents& c = link->contents_;
  c.client_navdata = client;
  c.navdata_datagrams = link->navdata_.size();
  c.video_connections = link->connections_.size();
  double first = INFINITY, last = -INFINITY;
  for (const Item& i : link->navdata_) {
    first = std::min(first, i.time);
    last = std::max(last, i.time);
  }
  for (const Connection& conn : link->connections_) {
    for (const Item& i : conn.chunks) {
      c.video_bytes += i.bytes.size();
      first = std::min(first, i.time);
      last = std::max(last, i.time);
    }
  }
  if (std::isfinite(first)) {
    c.first_time = first;
    c.last_time = last;
  }
  if (std::isfinite(link->options_.start_at)) link->options_.time_shift = link->options_.start_at - c.first_time;
  if (c.navdata_datagrams == 0 && c.video_bytes == 0) {
    return NetError{NetErrorCode::kCapture, 0,
                    "replay: the capture holds no navdata or video of the drone at " + drone.navdata().toString()};
  }
  return Result<std::unique_ptr<ReplayLink>, NetError>(std::move(link));
}

double ReplayLink::elapsedRecordedTime() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!started_) {
    started_ = true;
    start_steady_ = steadySeconds();
  }
  return (steadySeconds() - start_steady_) * options_.speed;
}

bool ReplayLink::waitUntilDue(double time, Timeout timeout) {
  if (options_.speed <= 0.0) return true;
  const double due = time - contents_.first_time;  // recorded seconds after the start
  const double elapsed = elapsedRecordedTime();
  if (elapsed >= due) return true;
  const double wait = (due - elapsed) / options_.speed;
  const double limit = timeout < Timeout::zero() ? wait : std::chrono::duration<double>(timeout).count();
  std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait, limit)));
  return wait <= limit;
}

std::uint64_t ReplayLink::commandsDiscarded() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return commands_discarded_;
}

NetStatus ReplayLink::sendAt(const char*, std::size_t) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++commands_discarded_;
  return netOk();
}

NetStatus ReplayLink::sendNavdataTrigger() { return netOk(); }

Result<LinkDatagram, NetError> ReplayLink::receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                          Timeout timeout) {
  std::size_t index;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    index = next_navdata_;
  }
  if (index >= navdata_.size()) {
    // The recording is over: silence, as from a drone that went away.
    if (timeout > Timeout::zero()) std::this_thread::sleep_for(timeout);
    return NetError{NetErrorCode::kTimeout, 0, "replay navdata: the recording has ended"};
  }
  const Item& item = navdata_[index];
  if (!waitUntilDue(item.time, timeout)) return NetError{NetErrorCode::kTimeout, 0, "replay navdata: timed out"};
  LinkDatagram d;
  d.original_size = item.bytes.size();
  d.size = std::min(capacity, item.bytes.size());
  std::memcpy(buffer, item.bytes.data(), d.size);
  d.source = item.source;
  d.arrival = item.time + options_.time_shift;
  std::lock_guard<std::mutex> lock(mutex_);
  ++next_navdata_;
  return d;
}

NetStatus ReplayLink::openVideo(Timeout) {
  std::lock_guard<std::mutex> lock(mutex_);
  connection_open_ = false;
  if (next_connection_ >= connections_.size()) {
    return NetError{NetErrorCode::kSystem, ECONNREFUSED, "replay video: no more recorded connections"};
  }
  current_connection_ = next_connection_++;
  next_chunk_ = 0;
  chunk_offset_ = 0;
  connection_open_ = true;
  return netOk();
}

Result<LinkChunk, NetError> ReplayLink::readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) {
  const Item* item = nullptr;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!connection_open_) return NetError{NetErrorCode::kInvalidArgument, EBADF, "replay video: not connected"};
    const Connection& c = connections_[current_connection_];
    if (next_chunk_ >= c.chunks.size()) {
      connection_open_ = false;
      return NetError{NetErrorCode::kClosed, 0, "replay video: the recorded connection ended"};
    }
    item = &c.chunks[next_chunk_];
  }
  if (!waitUntilDue(item->time, timeout)) return NetError{NetErrorCode::kTimeout, 0, "replay video: timed out"};
  std::lock_guard<std::mutex> lock(mutex_);
  LinkChunk out;
  out.size = std::min(capacity, item->bytes.size() - chunk_offset_);
  std::memcpy(buffer, item->bytes.data() + chunk_offset_, out.size);
  chunk_offset_ += out.size;
  if (chunk_offset_ == item->bytes.size()) {
    ++next_chunk_;
    chunk_offset_ = 0;
  }
  out.source = item->source;
  out.arrival = item->time + options_.time_shift;
  return out;
}

void ReplayLink::closeVideo() {
  std::lock_guard<std::mutex> lock(mutex_);
  connection_open_ = false;
}

Endpoint ReplayLink::videoLocalEndpoint() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return connection_open_ ? connections_[current_connection_].client : Endpoint();
}

bool ReplayLink::finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool video_done =
      next_connection_ >= connections_.size() &&
      (!connection_open_ || next_chunk_ >= connections_[current_connection_].chunks.size());
  return next_navdata_ >= navdata_.size() && video_done;
}

}  // namespace core
}  // namespace ardrone_nav
