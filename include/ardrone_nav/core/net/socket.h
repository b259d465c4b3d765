/**
 * @file socket.h
 * @brief RAII IPv4 sockets for the driver, the simulator and the tools: UDP, a TCP client stream, a TCP listener.
 *
 * Every socket is non-blocking and close-on-exec; operations that may wait take a Timeout (zero = poll once,
 * negative = no limit) and wait with ppoll, restarting on EINTR with the remaining time, so a signal never turns
 * into a spurious error or a lost deadline. Nothing throws: every failure is a NetError carrying errno and the
 * strerror text. Writes use MSG_NOSIGNAL, so a closed peer is an EPIPE error and never a SIGPIPE.
 *
 * Thread safety: a socket object is not synchronised; one thread may send while another receives on the same
 * UDP socket (the kernel serialises the calls), but no two threads may use the same object's non-const methods
 * that change the object (move, close) concurrently.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/net/net_error.h"

namespace ardrone_nav {
namespace core {

/// Owns a file descriptor and closes it once; movable, not copyable.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept;
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  ~UniqueFd() { reset(); }

  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  /// Gives up ownership without closing.
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }
  /// Closes the descriptor (if any) and takes fd.
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

/**
 * @brief Waits until at least one of fds is readable (or has an error/hang-up pending, which a read reports).
 * @return one flag per descriptor; all false when the timeout elapsed.
 */
Result<std::vector<bool>, NetError> waitReadable(const std::vector<int>& fds, Timeout timeout);

/// What a UDP receive got.
struct ReceivedDatagram {
  std::size_t size = 0;           ///< bytes stored in the caller's buffer
  std::size_t original_size = 0;  ///< the datagram's real length; larger than size when it was truncated
  Endpoint source;                ///< where it came from (the address to reply to)

  bool truncated() const { return original_size > size; }
};

/// Options of UdpSocket::bind.
struct UdpOptions {
  bool reuse_address = false;    ///< SO_REUSEADDR, e.g. for a simulator that restarts on fixed ports
  int receive_buffer_bytes = 0;  ///< SO_RCVBUF when > 0 (200 Hz navdata bursts fit in the default)
};

/**
 * @brief A bound IPv4 UDP socket.
 *
 * Bind to port 0 for an ephemeral port (as AR.Drone clients do) and read it back with localEndpoint().
 */
class UdpSocket {
 public:
  UdpSocket() = default;  ///< an invalid socket; every operation on it fails with kInvalidArgument

  /// Opens a socket bound to local (Endpoint::any(0) = any interface, ephemeral port).
  static Result<UdpSocket, NetError> bind(const Endpoint& local, const UdpOptions& options = {});

  bool valid() const { return fd_.valid(); }
  int fd() const { return fd_.get(); }
  /// The bound address and port (the real port when bound to port 0).
  Result<Endpoint, NetError> localEndpoint() const;

  /**
   * @brief Sends one datagram. Never waits: when the send buffer is full the datagram is not sent and the error
   * is kWouldBlock (UDP is lossy anyway; the caller decides whether that matters).
   * @return the number of bytes sent (always size on success).
   */
  Result<std::size_t, NetError> sendTo(const Endpoint& destination, const void* data, std::size_t size);
  Result<std::size_t, NetError> sendTo(const Endpoint& destination, const std::vector<std::uint8_t>& data) {
    return sendTo(destination, data.data(), data.size());
  }

  /**
   * @brief Receives one datagram into buffer[0, capacity), waiting up to timeout for one to arrive.
   * A datagram longer than capacity is truncated (see ReceivedDatagram::truncated()). kTimeout when none came.
   */
  Result<ReceivedDatagram, NetError> receiveFrom(void* buffer, std::size_t capacity, Timeout timeout);

  /// True when a datagram is waiting (or an error is pending); false when the timeout elapsed.
  Result<bool, NetError> waitReadable(Timeout timeout) const;

  void close() { fd_.reset(); }

 private:
  explicit UdpSocket(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
};

/// A connected TCP stream (client side of connect(), or the server side from TcpListener::accept()).
class TcpStream {
 public:
  TcpStream() = default;  ///< an invalid stream

  /// Connects to remote, waiting at most timeout for the handshake (kTimeout, or kSystem with ECONNREFUSED...).
  static Result<TcpStream, NetError> connect(const Endpoint& remote, Timeout timeout);

  bool valid() const { return fd_.valid(); }
  int fd() const { return fd_.get(); }
  Result<Endpoint, NetError> localEndpoint() const;
  Result<Endpoint, NetError> remoteEndpoint() const;

  /**
   * @brief Reads what is available, at most capacity bytes, waiting up to timeout for the first byte.
   * @return the number of bytes read, always > 0 (for capacity > 0); kClosed when the peer closed the stream in
   * order, kTimeout when nothing came in time.
   */
  Result<std::size_t, NetError> read(void* buffer, std::size_t capacity, Timeout timeout);

  /**
   * @brief Writes all size bytes, waiting up to timeout in total for the peer to make room. On kTimeout the
   * message says how many bytes went out; the stream is then mid-message and should be closed.
   */
  NetStatus writeAll(const void* data, std::size_t size, Timeout timeout);

  /// True when data (or end of stream, or an error) is waiting; false when the timeout elapsed.
  Result<bool, NetError> waitReadable(Timeout timeout) const;

  /// TCP_NODELAY: send small writes at once (the video sender wants each frame out without Nagle's delay).
  NetStatus setNoDelay(bool on);
  /// Half-closes: the peer reads end of stream after what was written.
  NetStatus shutdownWrite();
  void close() { fd_.reset(); }

 private:
  friend class TcpListener;
  explicit TcpStream(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
};

/// A listening TCP socket (SO_REUSEADDR, so a restarted simulator can bind its port again at once).
class TcpListener {
 public:
  TcpListener() = default;  ///< an invalid listener

  /// Binds to local (port 0 = ephemeral) and listens.
  static Result<TcpListener, NetError> listen(const Endpoint& local, int backlog = 4);

  bool valid() const { return fd_.valid(); }
  int fd() const { return fd_.get(); }
  Result<Endpoint, NetError> localEndpoint() const;

  /// Accepts one connection, waiting up to timeout (kTimeout when none came). The peer is remoteEndpoint().
  Result<TcpStream, NetError> accept(Timeout timeout);

  void close() { fd_.reset(); }

 private:
  explicit TcpListener(UniqueFd fd) : fd_(std::move(fd)) {}
  UniqueFd fd_;
};

}  // namespace core
}  // namespace ardrone_nav
