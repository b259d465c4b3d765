// AT command encode/parse figures. Budget (issue 2): encode of a PCMD datagram, median <= 0.5 us.
// Run: bench_at --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "ardrone_nav/core/protocol/at_commands.h"

using namespace ardrone_nav::core;

// What the driver's sender thread does every 10 ms: one PCMD into a fresh datagram.
static void BM_AtEncodePcmdDatagram(benchmark::State& state) {
  AtEncoder enc;
  float x = 0.1f;
  for (auto _ : state) {
    enc.clear();
    enc.pcmd(kPcmdProgressive, x, -0.25f, 0.5f, -0.8f);
    benchmark::DoNotOptimize(enc.datagram(0).data());
    x = -x;
  }
}
BENCHMARK(BM_AtEncodePcmdDatagram);

// PCMD plus the COMWDG the sender adds when it has been quiet.
static void BM_AtEncodePcmdComwdgDatagram(benchmark::State& state) {
  AtEncoder enc;
  for (auto _ : state) {
    enc.clear();
    enc.pcmd(kPcmdProgressive, 0.1f, -0.25f, 0.5f, -0.8f);
    enc.comwdg();
    benchmark::DoNotOptimize(enc.datagram(0).data());
  }
}
BENCHMARK(BM_AtEncodePcmdComwdgDatagram);

// The simulator's side: parse a datagram with REF + PCMD.
static void BM_AtParseRefPcmdDatagram(benchmark::State& state) {
  AtEncoder enc;
  enc.takeoff();
  enc.pcmd(kPcmdProgressive, 0.1f, -0.25f, 0.5f, -0.8f);
  const std::string dg(enc.datagram(0));
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  for (auto _ : state) {
    cmds.clear();
    errors.clear();
    parseAtDatagram(dg.data(), dg.size(), cmds, errors);
    benchmark::DoNotOptimize(cmds.data());
  }
}
BENCHMARK(BM_AtParseRefPcmdDatagram);

BENCHMARK_MAIN();
