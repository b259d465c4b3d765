/**
 * @file endpoint.h
 * @brief An IPv4 address and port, the one address type of the net module.
 */
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "ardrone_nav/core/net/net_error.h"

namespace ardrone_nav {
namespace core {

/**
 * @brief An IPv4 endpoint. The address is kept in host byte order so that it compares and prints naturally;
 * conversion to and from network order happens only in the socket and packet code.
 */
struct Endpoint {
  std::uint32_t address = 0;  ///< IPv4 address, host byte order (127.0.0.1 = 0x7f000001)
  std::uint16_t port = 0;

  constexpr Endpoint() = default;
  constexpr Endpoint(std::uint32_t address_host_order, std::uint16_t port_number)
      : address(address_host_order), port(port_number) {}

  /// 127.0.0.1:port.
  static constexpr Endpoint loopback(std::uint16_t port) { return Endpoint(0x7f000001u, port); }
  /// 0.0.0.0:port (all interfaces).
  static constexpr Endpoint any(std::uint16_t port) { return Endpoint(0u, port); }

  /// Parses "a.b.c.d:port" (dotted-quad numbers only, no host names: the drone has no DNS).
  static Result<Endpoint, NetError> parse(std::string_view text);
  /// Parses "a.b.c.d:port" or a bare "a.b.c.d", which gets default_port.
  static Result<Endpoint, NetError> parse(std::string_view text, std::uint16_t default_port);
  /// Parses a bare dotted-quad address into host byte order.
  static Result<std::uint32_t, NetError> parseAddress(std::string_view text);

  /// "a.b.c.d:port".
  std::string toString() const;
  /// "a.b.c.d".
  std::string addressString() const;
};

inline bool operator==(const Endpoint& a, const Endpoint& b) { return a.address == b.address && a.port == b.port; }
inline bool operator!=(const Endpoint& a, const Endpoint& b) { return !(a == b); }
inline bool operator<(const Endpoint& a, const Endpoint& b) {
  return a.address != b.address ? a.address < b.address : a.port < b.port;
}

/// Dotted-quad text of a host-order IPv4 address.
std::string ipv4ToString(std::uint32_t address_host_order);

}  // namespace core
}  // namespace ardrone_nav
