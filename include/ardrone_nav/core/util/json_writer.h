/**
 * @file json_writer.h
 * @brief A small streaming JSON writer for the command-line tools and benchmark reports.
 *
 * Writes one JSON value into a std::string without building a tree: objects, arrays, keys, numbers with
 * round-trip precision, strings with escaping. Non-finite numbers are written as null (JSON has no NaN).
 */
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ardrone_nav {
namespace core {

class JsonWriter {
 public:
  JsonWriter& beginObject();
  JsonWriter& endObject();
  JsonWriter& beginArray();
  JsonWriter& endArray();
  /// The key of the next member; only inside an object.
  JsonWriter& key(const std::string& k);

  JsonWriter& value(double v);
  JsonWriter& value(float v) { return value(static_cast<double>(v)); }
  JsonWriter& value(long long v);
  JsonWriter& value(unsigned long long v);
  JsonWriter& value(int v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(unsigned v) { return value(static_cast<unsigned long long>(v)); }
  JsonWriter& value(long v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(unsigned long v) { return value(static_cast<unsigned long long>(v)); }
  JsonWriter& value(short v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(unsigned short v) { return value(static_cast<unsigned long long>(v)); }
  JsonWriter& value(signed char v) { return value(static_cast<long long>(v)); }
  JsonWriter& value(unsigned char v) { return value(static_cast<unsigned long long>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(const std::string& v);
  JsonWriter& value(const char* v) { return value(std::string(v)); }
  JsonWriter& null();

  /// key(k).value(v) in one call.
  template <typename T>
  JsonWriter& member(const std::string& k, const T& v) {
    key(k);
    return value(v);
  }

  /// An array of numbers in one call.
  template <typename T>
  JsonWriter& member(const std::string& k, const T* v, std::size_t n) {
    key(k).beginArray();
    for (std::size_t i = 0; i < n; ++i) value(v[i]);
    return endArray();
  }

  const std::string& str() const { return out_; }
  void clear();

 private:
  void separate();  // writes the comma before a value or key when one is needed

  std::string out_;
  std::vector<bool> needs_comma_;  // one entry per open object/array
  bool after_key_ = false;
};

/// Escapes s as the contents of a JSON string (without the quotes).
std::string jsonEscape(const std::string& s);

}  // namespace core
}  // namespace ardrone_nav
