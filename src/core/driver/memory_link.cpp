#include "ardrone_nav/core/driver/memory_link.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

namespace ardrone_nav {
namespace core {

namespace {

NetError timeoutError(const char* what) { return NetError{NetErrorCode::kTimeout, 0, std::string(what) + ": timed out"}; }

// Waits on cv until pred() or the timeout (negative: forever). Returns pred().
template <typename Pred>
bool waitFor(std::condition_variable& cv, std::unique_lock<std::mutex>& lock, Timeout timeout, Pred pred) {
  if (timeout < Timeout::zero()) {
    cv.wait(lock, pred);
    return true;
  }
  return cv.wait_for(lock, timeout, pred);
}

}  // namespace

MemoryLink::MemoryLink(const DroneEndpoints& drone, StampClock stamp_clock, Endpoint navdata_local)
    : drone_(drone), stamp_clock_(std::move(stamp_clock)), navdata_local_(navdata_local) {}

void MemoryLink::setAtHandler(AtHandler handler) {
  std::lock_guard<std::mutex> lock(handler_mutex_);
  at_handler_ = std::move(handler);
}

void MemoryLink::setTriggerHandler(TriggerHandler handler) {
  std::lock_guard<std::mutex> lock(handler_mutex_);
  trigger_handler_ = std::move(handler);
}

void MemoryLink::pushNavdata(std::vector<std::uint8_t> datagram, const Endpoint& source, double arrival) {
  {
    std::lock_guard<std::mutex> lock(navdata_mutex_);
    navdata_.push_back(Datagram{std::move(datagram), source, arrival});
  }
  navdata_cv_.notify_one();
}

void MemoryLink::pushVideo(const std::uint8_t* data, std::size_t size, double arrival) {
  if (size == 0) return;
  {
    std::lock_guard<std::mutex> lock(video_mutex_);
    if (!video_open_) return;  // nobody connected: the bytes go nowhere
    Chunk c;
    c.bytes.assign(data, data + size);
    c.arrival = arrival;
    video_.push_back(std::move(c));
  }
  video_cv_.notify_one();
}

void MemoryLink::closeVideoFromDrone() {
  {
    std::lock_guard<std::mutex> lock(video_mutex_);
    if (!video_open_) return;
    Chunk c;
    c.end_of_stream = true;
    video_.push_back(std::move(c));
  }
  video_cv_.notify_one();
}

void MemoryLink::setVideoAvailable(bool available) {
  std::lock_guard<std::mutex> lock(video_mutex_);
  video_available_ = available;
}

std::uint64_t MemoryLink::videoConnections() const {
  std::lock_guard<std::mutex> lock(video_mutex_);
  return video_connections_;
}

bool MemoryLink::videoConnected() const {
  std::lock_guard<std::mutex> lock(video_mutex_);
  return video_open_;
}

NetStatus MemoryLink::sendAt(const char* data, std::size_t size) {
  AtHandler handler;
  {
    std::lock_guard<std::mutex> lock(handler_mutex_);
    handler = at_handler_;
  }
  if (handler) handler(std::string(data, size));
  return netOk();
}

NetStatus MemoryLink::sendNavdataTrigger() {
  TriggerHandler handler;
  {
    std::lock_guard<std::mutex> lock(handler_mutex_);
    handler = trigger_handler_;
  }
  if (handler) handler();
  return netOk();
}

Result<LinkDatagram, NetError> MemoryLink::receiveNavdata(std::uint8_t* buffer, std::size_t capacity,
                                                          Timeout timeout) {
  std::unique_lock<std::mutex> lock(navdata_mutex_);
  if (!waitFor(navdata_cv_, lock, timeout, [this] { return !navdata_.empty(); })) {
    return timeoutError("memory link navdata receive");
  }
  Datagram d = std::move(navdata_.front());
  navdata_.pop_front();
  lock.unlock();
  LinkDatagram out;
  out.original_size = d.bytes.size();
  out.size = std::min(capacity, d.bytes.size());
  if (out.size > 0) std::memcpy(buffer, d.bytes.data(), out.size);
  out.source = d.source;
  out.arrival = std::isnan(d.arrival) ? stamp_clock_() : d.arrival;
  return out;
}

NetStatus MemoryLink::openVideo(Timeout) {
  std::lock_guard<std::mutex> lock(video_mutex_);
  video_.clear();
  if (!video_available_) {
    video_open_ = false;
    return NetError{NetErrorCode::kSystem, ECONNREFUSED, "memory link video connect: connection refused"};
  }
  video_open_ = true;
  ++video_connections_;
  return netOk();
}

Result<LinkChunk, NetError> MemoryLink::readVideo(std::uint8_t* buffer, std::size_t capacity, Timeout timeout) {
  std::unique_lock<std::mutex> lock(video_mutex_);
  if (!video_open_) return NetError{NetErrorCode::kInvalidArgument, EBADF, "memory link video read: not connected"};
  if (!waitFor(video_cv_, lock, timeout, [this] { return !video_.empty() || !video_open_; })) {
    return timeoutError("memory link video read");
  }
  if (!video_open_) return NetError{NetErrorCode::kInvalidArgument, EBADF, "memory link video read: not connected"};
  Chunk& c = video_.front();
  if (c.end_of_stream) {
    video_.pop_front();
    video_open_ = false;
    return NetError{NetErrorCode::kClosed, 0, "memory link video read: the drone closed the stream"};
  }
  LinkChunk out;
  out.size = std::min(capacity, c.bytes.size() - c.consumed);
  std::memcpy(buffer, c.bytes.data() + c.consumed, out.size);
  c.consumed += out.size;
  out.source = drone_.video();
  const double arrival = c.arrival;
  if (c.consumed == c.bytes.size()) video_.pop_front();
  lock.unlock();
  out.arrival = std::isnan(arrival) ? stamp_clock_() : arrival;
  return out;
}

void MemoryLink::closeVideo() {
  {
    std::lock_guard<std::mutex> lock(video_mutex_);
    video_open_ = false;
    video_.clear();
  }
  video_cv_.notify_all();
}

Endpoint MemoryLink::videoLocalEndpoint() const {
  std::lock_guard<std::mutex> lock(video_mutex_);
  return video_open_ ? Endpoint::loopback(static_cast<std::uint16_t>(50000 + video_connections_ % 10000))
                     : Endpoint();
}

}  // namespace core
}  // namespace ardrone_nav
