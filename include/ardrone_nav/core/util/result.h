/**
 * @file result.h
 * @brief A value or a typed error, for decoders and parsers that must never throw on untrusted input.
 */
#pragma once

#include <cstddef>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace ardrone_nav {
namespace core {

/**
 * @brief An error of decoding untrusted bytes: a typed code, the byte offset where it was found, and a message
 * that names the problem (for logs and the command-line tools).
 */
template <typename Code>
struct DecodeError {
  Code code{};
  std::size_t offset = 0;   ///< byte offset in the input where the problem was found
  std::string message;      ///< human-readable, names the field or the bytes that are wrong
};

/**
 * @brief Either a value of type T or an error of type E (a small stand-in for C++23 std::expected).
 *
 * Decoders return this so that any byte sequence yields a decoded value or a typed error: no exceptions cross
 * the decoder boundary, and a caller cannot read the value without checking.
 */
template <typename T, typename E>
class Result {
  static_assert(!std::is_same<T, E>::value, "Result needs distinct value and error types");

 public:
  Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(E error) : v_(std::in_place_index<1>, std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const E& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, E> v_;
};

}  // namespace core
}  // namespace ardrone_nav
