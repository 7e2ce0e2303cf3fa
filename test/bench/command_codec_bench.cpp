// command_codec_bench: the replicated log's command codec (replicated.hpp encode_command /
// decode_command), which every replica runs once per committed command: the leader encodes,
// every replica decodes. A command of N inputs like the cycle load's (half `patrol` events with
// an area polygon, half `achieved`). Not a pass/fail test; services/reorg/README.md keeps the
// numbers.
//
//   taskset -c 0 build/test/bench/command_codec_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "cadre/reorg/replicated.hpp"
#include "cycle_command.hpp"

namespace cadre::reorg {
namespace {

using bench::cycle_command;

void BM_EncodeCommand(benchmark::State& state) {
  const Command c = cycle_command(static_cast<std::size_t>(state.range(0)));
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string s = encode_command(c);
    bytes = s.size();
    benchmark::DoNotOptimize(s);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_EncodeCommand)->Arg(1)->Arg(100)->Arg(1000);

void BM_DecodeCommand(benchmark::State& state) {
  const std::string s = encode_command(cycle_command(static_cast<std::size_t>(state.range(0))));
  for (auto _ : state) {
    auto c = decode_command(s);
    if (!c) state.SkipWithError(c.error().message.c_str());
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_DecodeCommand)->Arg(1)->Arg(100)->Arg(1000);

}  // namespace
}  // namespace cadre::reorg

BENCHMARK_MAIN();
