// libFuzzer: the PaVE stream reader on arbitrary TCP byte streams cut into arbitrary chunks (the driver's and
// pave_dump's view of TCP 5555). The first byte seeds the chunking, so the fuzzer explores splits too.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/video/pave.h"

namespace {

struct Drained {
  std::vector<std::uint64_t> offsets;
  std::vector<std::vector<std::uint8_t>> payloads;
};

void drain(ardrone_nav::core::PaveReader& reader, Drained& out) {
  ardrone_nav::core::PaveFrame frame;
  while (reader.nextFrame(frame)) {
    if (frame.payload.size() != frame.header.payload_size) __builtin_trap();
    if (frame.header.header_size < ardrone_nav::core::kPaveMinHeaderSize) __builtin_trap();
    out.offsets.push_back(frame.stream_offset);
    out.payloads.push_back(frame.payload);
  }
  ardrone_nav::core::PaveReaderEvent event;
  while (reader.nextEvent(event)) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace ardrone_nav::core;
  if (size == 0) return 0;
  PaveReaderConfig cfg;
  cfg.limits.max_payload_size = 1 << 16;  // keeps each run fast; the cap logic is what is exercised
  const std::uint8_t seed = data[0];
  ++data;
  --size;

  PaveReader whole(cfg), chunked(cfg);
  Drained a, b;
  whole.feed(data, size);
  whole.finish();
  drain(whole, a);

  std::uint32_t state = seed * 2654435761u + 1;
  std::size_t pos = 0;
  while (pos < size) {
    state = state * 1664525u + 1013904223u;
    const std::size_t n = std::min<std::size_t>(size - pos, 1 + (state >> 24) % 97);
    chunked.feed(data + pos, n);
    pos += n;
    drain(chunked, b);
  }
  chunked.finish();
  drain(chunked, b);
  // TCP chunking must never change what the reader produces.
  if (a.offsets != b.offsets || a.payloads != b.payloads) __builtin_trap();
  if (whole.stats().bytes_fed != size) __builtin_trap();
  return 0;
}
