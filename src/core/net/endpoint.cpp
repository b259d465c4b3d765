#include "ardrone_nav/core/net/endpoint.h"

#include <arpa/inet.h>

#include <cstdio>

namespace ardrone_nav {
namespace core {

namespace {

NetError parseError(std::string_view text, const char* what) {
  return NetError{NetErrorCode::kInvalidArgument, 0,
                  "bad IPv4 endpoint \"" + std::string(text) + "\": " + what};
}

}  // namespace

Result<std::uint32_t, NetError> Endpoint::parseAddress(std::string_view text) {
  // inet_pton(AF_INET) accepts exactly the dotted quad (no octal, no short forms), which is what we want.
  if (text.empty() || text.size() > 15) return parseError(text, "expected a dotted-quad address like 192.168.1.1");
  const std::string s(text);
  in_addr a{};
  if (inet_pton(AF_INET, s.c_str(), &a) != 1) {
    return parseError(text, "expected a dotted-quad address like 192.168.1.1");
  }
  return static_cast<std::uint32_t>(ntohl(a.s_addr));
}

Result<Endpoint, NetError> Endpoint::parse(std::string_view text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return parseError(text, "expected address:port");
  return parse(text, 0);  // the port is there, so the default is never used
}

Result<Endpoint, NetError> Endpoint::parse(std::string_view text, std::uint16_t default_port) {
  const std::size_t colon = text.rfind(':');
  const std::string_view host = colon == std::string_view::npos ? text : text.substr(0, colon);
  auto address = parseAddress(host);
  if (!address.ok()) return parseError(text, "expected a dotted-quad address like 192.168.1.1");
  if (colon == std::string_view::npos) return Endpoint(address.value(), default_port);

  const std::string_view port_text = text.substr(colon + 1);
  if (port_text.empty() || port_text.size() > 5) return parseError(text, "expected a port number 0..65535");
  std::uint32_t port = 0;
  for (const char c : port_text) {
    if (c < '0' || c > '9') return parseError(text, "expected a port number 0..65535");
    port = port * 10 + static_cast<std::uint32_t>(c - '0');
  }
  if (port > 65535) return parseError(text, "expected a port number 0..65535");
  return Endpoint(address.value(), static_cast<std::uint16_t>(port));
}

std::string ipv4ToString(std::uint32_t a) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%u.%u.%u.%u", (a >> 24) & 0xffu, (a >> 16) & 0xffu, (a >> 8) & 0xffu, a & 0xffu);
  return buf;
}

std::string Endpoint::addressString() const { return ipv4ToString(address); }

std::string Endpoint::toString() const { return addressString() + ":" + std::to_string(port); }

}  // namespace core
}  // namespace ardrone_nav
