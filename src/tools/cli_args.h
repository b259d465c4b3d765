// Shared by the command-line tools (each tool is one .cpp; this header is not a tool of its own).
#pragma once

#include <cstdint>

namespace ardrone_nav {
namespace tools {

/// A decimal unsigned integer no larger than `max`: no sign, no spaces, no overflow.
inline bool parseUnsigned(const char* text, std::uint64_t max, std::uint64_t& out) {
  if (text == nullptr || *text == '\0') return false;
  std::uint64_t v = 0;
  for (const char* p = text; *p; ++p) {
    if (*p < '0' || *p > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(*p - '0');
    if (v > max) return false;
  }
  out = v;
  return true;
}

}  // namespace tools
}  // namespace ardrone_nav
