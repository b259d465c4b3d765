// Navdata decode/encode figures. Budget: decode of a full-mode 2120-byte packet, median <= 2 us.
// Run: bench_navdata --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdint>
#include <type_traits>
#include <vector>

#include "ardrone_nav/core/protocol/navdata.h"

using namespace ardrone_nav::core;

namespace {

// Non-zero values everywhere, so that no decode or encode work is skipped on zeros.
NavdataPacket makePacket() {
  NavdataPacket packet;
  packet.ardrone_state = 0x0f800001;
  packet.sequence = 1000;
  float value = 1.5f;
  forEachNavdataOption(packet, [&value](auto& option) {
    using Option = std::decay_t<decltype(option)>;
    Option::visitFields(
        [&value](const char*, auto& field) {
          using Field = std::decay_t<decltype(field)>;
          if constexpr (std::is_arithmetic<Field>::value) {
            field = static_cast<Field>(value);
          } else {
            // Arrays are filled bytewise: the benchmark needs values, not meaning.
            auto* bytes = reinterpret_cast<std::uint8_t*>(field.data());
            for (std::size_t i = 0; i < sizeof(Field); ++i) bytes[i] = static_cast<std::uint8_t>(value + i);
          }
          value += 1.0f;
        },
        option);
  });
  return packet;
}

std::vector<std::uint8_t> encoded(std::uint32_t mask) {
  std::vector<std::uint8_t> bytes;
  encodeNavdata(makePacket(), mask, bytes);
  return bytes;
}

}  // namespace

// The driver's 200 Hz path: a full-mode datagram into a reused packet.
static void BM_NavdataDecodeFull(benchmark::State& state) {
  const std::vector<std::uint8_t> bytes = encoded(kNavdataFullMask);
  NavdataPacket packet;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bytes.data());
    const bool ok = decodeNavdataInto(bytes.data(), bytes.size(), packet);
    benchmark::DoNotOptimize(ok);
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_NavdataDecodeFull);

// The same through the value-returning API (copies the packet into the Result).
static void BM_NavdataDecodeFullResult(benchmark::State& state) {
  const std::vector<std::uint8_t> bytes = encoded(kNavdataFullMask);
  for (auto _ : state) {
    benchmark::DoNotOptimize(bytes.data());
    auto result = decodeNavdata(bytes.data(), bytes.size());
    benchmark::DoNotOptimize(result.ok());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_NavdataDecodeFullResult);

// Demo mode with the firmware's default options (500 bytes).
static void BM_NavdataDecodeDemo(benchmark::State& state) {
  const std::vector<std::uint8_t> bytes = encoded(kNavdataDemoDefaultMask);
  NavdataPacket packet;
  for (auto _ : state) {
    benchmark::DoNotOptimize(bytes.data());
    const bool ok = decodeNavdataInto(bytes.data(), bytes.size(), packet);
    benchmark::DoNotOptimize(ok);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_NavdataDecodeDemo);

// The simulator's 200 Hz path: a full-mode datagram into a reused buffer.
static void BM_NavdataEncodeFull(benchmark::State& state) {
  const NavdataPacket packet = makePacket();
  std::vector<std::uint8_t> bytes;
  bytes.reserve(navdataEncodedSize(kNavdataFullMask));
  for (auto _ : state) {
    encodeNavdata(packet, kNavdataFullMask, bytes);
    benchmark::DoNotOptimize(bytes.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_NavdataEncodeFull);

// The checksum alone over a full packet's 2112 bytes.
static void BM_NavdataChecksumFull(benchmark::State& state) {
  const std::vector<std::uint8_t> bytes = encoded(kNavdataFullMask);
  for (auto _ : state) {
    benchmark::DoNotOptimize(bytes.data());
    benchmark::DoNotOptimize(navdataChecksum(bytes.data(), bytes.size() - kNavdataChecksumSize));
  }
}
BENCHMARK(BM_NavdataChecksumFull);

BENCHMARK_MAIN();
