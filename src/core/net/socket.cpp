#include "ardrone_nav/core/net/socket.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <system_error>

namespace ardrone_nav {
namespace core {

namespace {

using Clock = std::chrono::steady_clock;

// std::error_code's message is strerror's text without strerror's thread-safety caveat.
std::string errnoText(int e) { return std::error_code(e, std::generic_category()).message(); }

NetError sysError(const std::string& operation, int e) {
  return NetError{NetErrorCode::kSystem, e, operation + ": " + errnoText(e)};
}

NetError closedSocketError(const char* operation) {
  return NetError{NetErrorCode::kInvalidArgument, EBADF, std::string(operation) + ": the socket is not open"};
}

std::string describeTimeout(Timeout t) {
  const auto ms = std::chrono::duration_cast<std::chrono::duration<double, std::milli>>(t).count();
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6g ms", ms);
  return buf;
}

NetError timeoutError(const std::string& operation, Timeout t) {
  return NetError{NetErrorCode::kTimeout, 0, operation + ": timed out after " + describeTimeout(t)};
}

sockaddr_in toSockaddr(const Endpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(e.port);
  a.sin_addr.s_addr = htonl(e.address);
  return a;
}

Endpoint fromSockaddr(const sockaddr_in& a) { return Endpoint(ntohl(a.sin_addr.s_addr), ntohs(a.sin_port)); }

constexpr Timeout kCentury = std::chrono::hours(24 * 365 * 100);

/// A point in steady time by which an operation must finish; "forever" for a negative Timeout.
class Deadline {
 public:
  // Timeouts beyond a century count as "no limit", so that now() + t cannot overflow.
  explicit Deadline(Timeout t)
      : forever_(t < Timeout::zero() || t > kCentury),
        end_(forever_ ? Clock::time_point() : Clock::now() + std::max(t, Timeout::zero())) {}

  // What is left, for ppoll; nullptr means no limit. Never negative, so an expired deadline polls once.
  const timespec* remaining(timespec& storage) const {
    if (forever_) return nullptr;
    const auto left = std::max(Clock::duration::zero(), end_ - Clock::now());
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    storage.tv_sec = static_cast<time_t>(ns / 1000000000);
    storage.tv_nsec = static_cast<long>(ns % 1000000000);
    return &storage;
  }

 private:
  bool forever_;
  Clock::time_point end_;
};

// ppoll on a set, restarting on EINTR with the time that is left. Returns the number of ready descriptors
// (0 on timeout).
Result<int, NetError> pollRestarting(pollfd* fds, std::size_t count, const Deadline& deadline,
                                     const std::string& operation) {
  for (;;) {
    timespec storage{};
    const int n = ::ppoll(fds, static_cast<nfds_t>(count), deadline.remaining(storage), nullptr);
    if (n >= 0) return n;
    if (errno != EINTR) return sysError(operation + " (poll)", errno);
  }
}

// Waits for events on one descriptor; true when it is ready (an error or hang-up counts as ready: the next call
// on the socket reports it), false on timeout.
Result<bool, NetError> pollOne(int fd, short events, const Deadline& deadline, const std::string& operation) {
  pollfd p{fd, events, 0};
  auto n = pollRestarting(&p, 1, deadline, operation);
  if (!n.ok()) return n.error();
  return n.value() > 0;
}

Result<Endpoint, NetError> socketName(int fd, bool peer, const char* operation) {
  if (fd < 0) return closedSocketError(operation);
  sockaddr_in a{};
  socklen_t len = sizeof a;
  const int rc = peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
                      : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (rc != 0) return sysError(operation, errno);
  if (a.sin_family != AF_INET) {
    return NetError{NetErrorCode::kInvalidArgument, 0, std::string(operation) + ": not an IPv4 socket"};
  }
  return fromSockaddr(a);
}

NetStatus setIntOption(int fd, int level, int name, int value, const std::string& operation) {
  if (::setsockopt(fd, level, name, &value, sizeof value) != 0) return sysError(operation, errno);
  return netOk();
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------

UniqueFd& UniqueFd::operator=(UniqueFd&& other) noexcept {
  if (this != &other) reset(other.release());
  return *this;
}

void UniqueFd::reset(int fd) {
  if (fd_ >= 0) {
    // Linux releases the descriptor even when close() fails with EINTR, so it must not be retried.
    ::close(fd_);
  }
  fd_ = fd;
}

Result<std::vector<bool>, NetError> waitReadable(const std::vector<int>& fds, Timeout timeout) {
  std::vector<pollfd> p(fds.size());
  for (std::size_t i = 0; i < fds.size(); ++i) p[i] = pollfd{fds[i], POLLIN, 0};
  auto n = pollRestarting(p.data(), p.size(), Deadline(timeout), "waitReadable");
  if (!n.ok()) return n.error();
  std::vector<bool> ready(fds.size(), false);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i].revents & POLLNVAL) {
      return NetError{NetErrorCode::kInvalidArgument, EBADF,
                      "waitReadable: descriptor " + std::to_string(fds[i]) + " is not open"};
    }
    ready[i] = (p[i].revents & (POLLIN | POLLERR | POLLHUP)) != 0;
  }
  return ready;
}

// ---------------------------------------------------------------------------------------------------------------

Result<UdpSocket, NetError> UdpSocket::bind(const Endpoint& local, const UdpOptions& options) {
  const std::string where = "UDP bind " + local.toString();
  UniqueFd fd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return sysError(where + " (socket)", errno);
  if (options.reuse_address) {
    auto s = setIntOption(fd.get(), SOL_SOCKET, SO_REUSEADDR, 1, where + " (SO_REUSEADDR)");
    if (!s.ok()) return s.error();
  }
  if (options.receive_buffer_bytes > 0) {
    auto s = setIntOption(fd.get(), SOL_SOCKET, SO_RCVBUF, options.receive_buffer_bytes, where + " (SO_RCVBUF)");
    if (!s.ok()) return s.error();
  }
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return sysError(where, errno);
  return UdpSocket(std::move(fd));
}

Result<Endpoint, NetError> UdpSocket::localEndpoint() const {
  return socketName(fd_.get(), false, "UDP getsockname");
}

Result<std::size_t, NetError> UdpSocket::sendTo(const Endpoint& destination, const void* data, std::size_t size) {
  if (!valid()) return closedSocketError("UDP sendto");
  const sockaddr_in a = toSockaddr(destination);
  for (;;) {
    const ssize_t n = ::sendto(fd_.get(), data, size, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&a), sizeof a);
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno == EINTR) continue;
    const std::string where = "UDP sendto " + destination.toString();
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      return NetError{NetErrorCode::kWouldBlock, errno, where + ": the send buffer is full, datagram dropped"};
    }
    return sysError(where, errno);
  }
}

Result<ReceivedDatagram, NetError> UdpSocket::receiveFrom(void* buffer, std::size_t capacity, Timeout timeout) {
  if (!valid()) return closedSocketError("UDP recvfrom");
  const Deadline deadline(timeout);
  for (;;) {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    // MSG_TRUNC makes Linux return the datagram's real length, so a truncation is visible to the caller.
    const ssize_t n = ::recvfrom(fd_.get(), buffer, capacity, MSG_TRUNC, reinterpret_cast<sockaddr*>(&a), &len);
    if (n >= 0) {
      ReceivedDatagram d;
      d.original_size = static_cast<std::size_t>(n);
      d.size = std::min(capacity, d.original_size);
      d.source = fromSockaddr(a);
      return d;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return sysError("UDP recvfrom", errno);
    auto ready = pollOne(fd_.get(), POLLIN, deadline, "UDP recvfrom");
    if (!ready.ok()) return ready.error();
    if (!ready.value()) return timeoutError("UDP recvfrom", timeout);
  }
}

Result<bool, NetError> UdpSocket::waitReadable(Timeout timeout) const {
  if (!valid()) return closedSocketError("UDP poll");
  return pollOne(fd_.get(), POLLIN, Deadline(timeout), "UDP poll");
}

// ---------------------------------------------------------------------------------------------------------------

Result<TcpStream, NetError> TcpStream::connect(const Endpoint& remote, Timeout timeout) {
  const std::string where = "TCP connect " + remote.toString();
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return sysError(where + " (socket)", errno);
  const sockaddr_in a = toSockaddr(remote);
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) return TcpStream(std::move(fd));
  // A non-blocking connect goes on in the background after EINPROGRESS, and also after EINTR: in both cases
  // the outcome is read from SO_ERROR once the socket becomes writable.
  if (errno != EINPROGRESS && errno != EINTR) return sysError(where, errno);
  auto ready = pollOne(fd.get(), POLLOUT, Deadline(timeout), where);
  if (!ready.ok()) return ready.error();
  if (!ready.value()) return timeoutError(where, timeout);
  int err = 0;
  socklen_t len = sizeof err;
  if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &err, &len) != 0) return sysError(where + " (SO_ERROR)", errno);
  if (err != 0) return sysError(where, err);
  return TcpStream(std::move(fd));
}

Result<Endpoint, NetError> TcpStream::localEndpoint() const {
  return socketName(fd_.get(), false, "TCP getsockname");
}

Result<Endpoint, NetError> TcpStream::remoteEndpoint() const {
  return socketName(fd_.get(), true, "TCP getpeername");
}

Result<std::size_t, NetError> TcpStream::read(void* buffer, std::size_t capacity, Timeout timeout) {
  if (!valid()) return closedSocketError("TCP read");
  if (capacity == 0) return std::size_t{0};
  const Deadline deadline(timeout);
  for (;;) {
    const ssize_t n = ::recv(fd_.get(), buffer, capacity, 0);
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) return NetError{NetErrorCode::kClosed, 0, "TCP read: the peer closed the stream"};
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return sysError("TCP read", errno);
    auto ready = pollOne(fd_.get(), POLLIN, deadline, "TCP read");
    if (!ready.ok()) return ready.error();
    if (!ready.value()) return timeoutError("TCP read", timeout);
  }
}

NetStatus TcpStream::writeAll(const void* data, std::size_t size, Timeout timeout) {
  if (!valid()) return closedSocketError("TCP write");
  const auto* p = static_cast<const std::uint8_t*>(data);
  const Deadline deadline(timeout);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::send(fd_.get(), p + done, size - done, MSG_NOSIGNAL);
    if (n >= 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return sysError("TCP write", errno);
    auto ready = pollOne(fd_.get(), POLLOUT, deadline, "TCP write");
    if (!ready.ok()) return ready.error();
    if (!ready.value()) {
      NetError e = timeoutError("TCP write", timeout);
      e.message += " (" + std::to_string(done) + " of " + std::to_string(size) + " bytes written)";
      return e;
    }
  }
  return netOk();
}

Result<bool, NetError> TcpStream::waitReadable(Timeout timeout) const {
  if (!valid()) return closedSocketError("TCP poll");
  return pollOne(fd_.get(), POLLIN, Deadline(timeout), "TCP poll");
}

NetStatus TcpStream::setNoDelay(bool on) {
  if (!valid()) return closedSocketError("TCP_NODELAY");
  return setIntOption(fd_.get(), IPPROTO_TCP, TCP_NODELAY, on ? 1 : 0, "TCP_NODELAY");
}

NetStatus TcpStream::shutdownWrite() {
  if (!valid()) return closedSocketError("TCP shutdown");
  if (::shutdown(fd_.get(), SHUT_WR) != 0) return sysError("TCP shutdown", errno);
  return netOk();
}

// ---------------------------------------------------------------------------------------------------------------

Result<TcpListener, NetError> TcpListener::listen(const Endpoint& local, int backlog) {
  const std::string where = "TCP listen " + local.toString();
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return sysError(where + " (socket)", errno);
  auto s = setIntOption(fd.get(), SOL_SOCKET, SO_REUSEADDR, 1, where + " (SO_REUSEADDR)");
  if (!s.ok()) return s.error();
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return sysError(where + " (bind)", errno);
  if (::listen(fd.get(), backlog) != 0) return sysError(where, errno);
  return TcpListener(std::move(fd));
}

Result<Endpoint, NetError> TcpListener::localEndpoint() const {
  return socketName(fd_.get(), false, "TCP getsockname");
}

Result<TcpStream, NetError> TcpListener::accept(Timeout timeout) {
  if (!valid()) return closedSocketError("TCP accept");
  const Deadline deadline(timeout);
  for (;;) {
    const int fd = ::accept4(fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) return TcpStream(UniqueFd(fd));
    // A connection reset while queued is the client's problem, not the listener's: wait for the next one.
    if (errno == EINTR || errno == ECONNABORTED) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return sysError("TCP accept", errno);
    auto ready = pollOne(fd_.get(), POLLIN, deadline, "TCP accept");
    if (!ready.ok()) return ready.error();
    if (!ready.value()) return timeoutError("TCP accept", timeout);
  }
}

}  // namespace core
}  // namespace ardrone_nav
