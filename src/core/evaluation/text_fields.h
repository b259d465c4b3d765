// Splitting text files into lines and whitespace-separated fields, and reading numbers from them, for the
// evaluation module's parsers. Private to src/core/evaluation/.
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace ardrone_nav {
namespace core {
namespace evaluation {
namespace detail {

inline bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// The fields of one line, split at any run of whitespace; a `#` at the start of a field starts a comment that
/// runs to the end of the line (TUM files only put them at the start, but a trailing one costs nothing).
inline std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && isSpace(line[i])) ++i;
    if (i >= line.size() || line[i] == '#') break;
    std::size_t j = i;
    while (j < line.size() && !isSpace(line[j])) ++j;
    fields.push_back(line.substr(i, j - i));
    i = j;
  }
  return fields;
}

/// A finite decimal number filling the whole field (locale-independent; a leading '+' is accepted).
inline bool parseNumber(std::string_view field, double& out) {
  if (!field.empty() && field[0] == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const char* end = field.data() + field.size();
  const auto r = std::from_chars(field.data(), end, out);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(out);
}

/// A field as it may be printed in a message: at most 40 characters, bytes outside printable ASCII as \xNN.
inline std::string printable(std::string_view field) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < field.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(field[i]);
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      s += "\\x";
      s += hex[c >> 4];
      s += hex[c & 15];
    }
  }
  if (field.size() > 40) s += "...";
  return s;
}

/// Calls f(line_number, line) for every line of @p text (1-based; "\n" or "\r\n" endings).
template <typename F>
bool forEachLine(const std::string& text, F&& f) {
  std::size_t start = 0;
  int number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    ++number;
    if (!f(number, std::string_view(text).substr(start, end - start))) return false;
    start = end + 1;
  }
  return true;
}

/// The whole contents of a file; false when it cannot be read.
bool readFile(const std::string& path, std::string& out);

}  // namespace detail
}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
