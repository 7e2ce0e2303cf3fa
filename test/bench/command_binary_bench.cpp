// command_binary_bench: the Raft log's command codec, the binary format (what encode_command
// writes) side by side with the JSON format it replaced (what old journals hold), on the same
// commands in the same run: encode, decode, and encode + decode (what one command costs the
// cluster: the leader encodes, every replica decodes). A command of N inputs like the cycle
// load's (half `patrol` events with an area polygon and a name, half `achieved`), as in
// command_codec_bench. Not a pass/fail test; services/reorg/README.md ("Command codec") keeps
// the numbers, test/bench/results/command-codec-2026-12-17.md the runs.
//
//   taskset -c 0 build/test/bench/command_binary_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "cadre/reorg/command_codec.hpp"
#include "cadre/reorg/replicated.hpp"
#include "cycle_command.hpp"

namespace cadre::reorg {
namespace {

using bench::cycle_command;

using Encoder = std::string (*)(const Command&);
using Decoder = Result<Command> (*)(std::string_view);

void encode_bench(benchmark::State& state, Encoder encode) {
  const Command c = cycle_command(static_cast<std::size_t>(state.range(0)));
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string s = encode(c);
    bytes = s.size();
    benchmark::DoNotOptimize(s);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}

void decode_bench(benchmark::State& state, Encoder encode, Decoder decode) {
  const std::string s = encode(cycle_command(static_cast<std::size_t>(state.range(0))));
  for (auto _ : state) {
    auto c = decode(s);
    if (!c) state.SkipWithError(c.error().message.c_str());
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}

// One encode and one decode, through decode_command (the dispatch on the first byte).
void round_trip_bench(benchmark::State& state, Encoder encode) {
  const Command c = cycle_command(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    auto back = decode_command(encode(c));
    if (!back) state.SkipWithError(back.error().message.c_str());
    benchmark::DoNotOptimize(back);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}

void BM_JsonEncode(benchmark::State& s) { encode_bench(s, encode_command_json); }
void BM_BinaryEncode(benchmark::State& s) { encode_bench(s, encode_command_binary); }
void BM_JsonDecode(benchmark::State& s) { decode_bench(s, encode_command_json, decode_command_json); }
void BM_BinaryDecode(benchmark::State& s) { decode_bench(s, encode_command_binary, decode_command_binary); }
void BM_JsonEncodeDecode(benchmark::State& s) { round_trip_bench(s, encode_command_json); }
void BM_BinaryEncodeDecode(benchmark::State& s) { round_trip_bench(s, encode_command_binary); }
BENCHMARK(BM_JsonEncode)->Arg(1)->Arg(100)->Arg(1000);
BENCHMARK(BM_BinaryEncode)->Arg(1)->Arg(100)->Arg(1000);
BENCHMARK(BM_JsonDecode)->Arg(1)->Arg(100)->Arg(1000);
BENCHMARK(BM_BinaryDecode)->Arg(1)->Arg(100)->Arg(1000);
BENCHMARK(BM_JsonEncodeDecode)->Arg(1)->Arg(100)->Arg(1000);
BENCHMARK(BM_BinaryEncodeDecode)->Arg(1)->Arg(100)->Arg(1000);

}  // namespace
}  // namespace cadre::reorg

BENCHMARK_MAIN();
