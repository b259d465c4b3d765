// Network byte order loads and stores for the packet code (the wire formats of byte_io.h are little-endian;
// IP, UDP and TCP are big-endian). Internal to the net module. Callers have checked the bounds.
#pragma once

#include <cstdint>
#include <vector>

namespace ardrone_nav {
namespace core {
namespace net_detail {

inline std::uint16_t loadBe16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((static_cast<unsigned>(p[0]) << 8) | p[1]);
}

inline std::uint32_t loadBe32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

inline void storeBe16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}

inline void storeBe32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

inline void appendBe16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}

inline void appendBe32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  appendBe16(out, static_cast<std::uint16_t>(v >> 16));
  appendBe16(out, static_cast<std::uint16_t>(v));
}

}  // namespace net_detail
}  // namespace core
}  // namespace ardrone_nav
