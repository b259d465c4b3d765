/**
 * @file byte_io.h
 * @brief Bounds-checked little-endian reads and writes, the one place the wire formats touch raw bytes.
 *
 * Every AR.Drone wire structure is packed and little-endian. Readers here never read past the span they were
 * given; writers append to a std::vector. memcpy keeps the accesses free of alignment and aliasing problems and
 * compiles to single loads on x86.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace ardrone_nav {
namespace core {

/// Loads a little-endian value of type T from p (the caller has checked that sizeof(T) bytes are there).
template <typename T>
inline T loadLE(const std::uint8_t* p) {
  static_assert(std::is_trivially_copyable<T>::value, "loadLE needs a trivially copyable type");
  T v;
  std::memcpy(&v, p, sizeof(T));  // x86 and ARM Linux are little-endian, like the wire
  return v;
}

/// Stores a value of type T at p in little-endian order.
template <typename T>
inline void storeLE(std::uint8_t* p, const T& v) {
  static_assert(std::is_trivially_copyable<T>::value, "storeLE needs a trivially copyable type");
  std::memcpy(p, &v, sizeof(T));
}

/// A read cursor over a byte span; every read is checked against the end.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::size_t offset() const { return pos_; }
  std::size_t remaining() const { return size_ - pos_; }
  const std::uint8_t* current() const { return data_ + pos_; }

  /// Reads one T; returns false (and leaves the cursor) when fewer than sizeof(T) bytes remain.
  template <typename T>
  bool read(T& out) {
    if (remaining() < sizeof(T)) return false;
    out = loadLE<T>(data_ + pos_);
    pos_ += sizeof(T);
    return true;
  }

  /// Skips n bytes; returns false when fewer remain.
  bool skip(std::size_t n) {
    if (remaining() < n) return false;
    pos_ += n;
    return true;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// An append cursor into a byte vector.
class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}

  template <typename T>
  void write(const T& v) {
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    storeLE(out_.data() + at, v);
  }

  void writeBytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    out_.insert(out_.end(), b, b + n);
  }

  void writeZeros(std::size_t n) { out_.resize(out_.size() + n, 0); }

  std::size_t size() const { return out_.size(); }
  std::vector<std::uint8_t>& buffer() { return out_; }

 private:
  std::vector<std::uint8_t>& out_;
};

}  // namespace core
}  // namespace ardrone_nav
