/**
 * @file net_error.h
 * @brief The error type of the socket and capture-file layer: a code to branch on plus the system's own words.
 */
#pragma once

#include <chrono>
#include <string>
#include <variant>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// What went wrong in a socket or file operation; callers branch on this, humans read NetError::message.
enum class NetErrorCode {
  kInvalidArgument,  ///< a malformed address, a bad option value
  kTimeout,          ///< the operation's timeout elapsed before it could complete
  kWouldBlock,       ///< a non-waiting operation could not complete now (e.g. a full UDP send buffer)
  kClosed,           ///< the peer closed the TCP stream in order (read returned end of stream)
  kSystem,           ///< a system call failed; NetError::errno_value holds errno
  kCapture,          ///< a capture file could not be opened or read (libpcap's message)
};

/// An error of the net module: typed code, errno when a system call failed, and a message that names the
/// operation, the endpoint and the system's text ("connect 127.0.0.1:5555: Connection refused").
struct NetError {
  NetErrorCode code = NetErrorCode::kSystem;
  int errno_value = 0;  ///< errno of the failed call, 0 when no system call failed
  std::string message;
};

/// The result of an operation that yields nothing but success or an error.
using NetStatus = Result<std::monostate, NetError>;

/// A successful NetStatus.
inline NetStatus netOk() { return NetStatus(std::monostate{}); }

/**
 * @brief How long a socket operation may wait. Zero means "do not wait" (poll once); a negative duration means
 * "wait without limit". Any std::chrono duration converts implicitly (std::chrono::milliseconds(50)).
 */
using Timeout = std::chrono::nanoseconds;
constexpr Timeout kNoWait{0};
constexpr Timeout kWaitForever{-1};

}  // namespace core
}  // namespace ardrone_nav
