#include "ardrone_nav/core/driver/live_link.h"

#include <utility>

namespace ardrone_nav {
namespace core {

namespace {

NetError prefixed(const char* what, NetError error) {
  error.message = std::string(what) + ": " + error.message;
  return error;
}

// The trigger the SDK sends: any datagram works, this is the documented one.
constexpr std::uint8_t kNavdataTrigger[4] = {1, 0, 0, 0};

}  // namespace

Result<std::unique_ptr<LiveLink>, NetError> LiveLink::open(const DroneEndpoints& drone, StampClock stamp_clock,
                                                           const LiveLinkOptions& options) {
  std::unique_ptr<LiveLink> link(new LiveLink(drone, std::move(stamp_clock)));
  auto at = UdpSocket::bind(Endpoint(options.local_address, options.at_local_port));
  if (!at.ok()) return prefixed("AT socket", at.error());
  UdpOptions navdata_options;
  navdata_options.receive_buffer_bytes = options.receive_buffer_bytes;
  auto navdata = UdpSocket::bind(Endpoint(options.local_address, options.navdata_local_port), navdata_options);
  if (!navdata.ok()) return prefixed("navdata socket", navdata.error());
  auto local = navdata.value().localEndpoint();
  if (!local.ok()) return prefixed("navdata socket", local.error());
  link->at_socket_ = std::move(at).value();
  link->navdata_socket_ = std::move(navdata).value();
  link->navdata_local_ = local.value();
  return Result<std::unique_ptr<LiveLink>, NetError>(std::move(link));
}

NetStatus LiveLink::sendAt(const char* data, std::size_t size) {
  auto sent = at_socket_.sendTo(drone_.at(), data, size);
  if (!sent.ok()) return sent.error();
  return netOk();
}

NetStatus LiveLink::sendNavdataTrigger() {
  auto sent = navdata_socket_.sendTo(drone_.navdata(), kNavdataTrigger, sizeof kNavdataTrigger);
  if (!sent.ok()) return sent.error();
  return netOk();
}

Result<LinkDatagram, NetError> LiveLink::receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                        Timeout timeout) {
  auto got = navdata_socket_.receiveFrom(buffer, capacity, timeout);
  if (!got.ok()) return got.error();
  LinkDatagram d;
  d.arrival = stamp_clock_();  // first thing after the kernel handed the datagram over
  d.size = got.value().size;
  d.original_size = got.value().original_size;
  d.source = got.value().source;
  return d;
}

NetStatus LiveLink::openVideo(Timeout timeout) {
  closeVideo();
  auto stream = TcpStream::connect(drone_.video(), timeout);
  if (!stream.ok()) return stream.error();
  auto peer = stream.value().remoteEndpoint();
  if (!peer.ok()) return peer.error();
  auto local = stream.value().localEndpoint();
  video_ = std::move(stream).value();
  video_peer_ = peer.value();
  std::lock_guard<std::mutex> lock(video_local_mutex_);
  video_local_ = local.ok() ? local.value() : Endpoint();
  return netOk();
}

Result<LinkChunk, NetError> LiveLink::readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) {
  auto got = video_.read(buffer, capacity, timeout);
  if (!got.ok()) return got.error();
  LinkChunk c;
  c.arrival = stamp_clock_();
  c.size = got.value();
  c.source = video_peer_;
  return c;
}

void LiveLink::closeVideo() {
  video_.close();
  video_peer_ = Endpoint();
  std::lock_guard<std::mutex> lock(video_local_mutex_);
  video_local_ = Endpoint();
}

Endpoint LiveLink::videoLocalEndpoint() const {
  std::lock_guard<std::mutex> lock(video_local_mutex_);
  return video_local_;
}

}  // namespace core
}  // namespace ardrone_nav
