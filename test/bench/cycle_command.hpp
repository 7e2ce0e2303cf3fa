// cycle_command(n): a Raft log command of n inputs like reorgd_load's cycle kind (half `patrol`
// events with an area polygon and a name, half `achieved`), for the command codec benchmarks
// (command_codec_bench, command_binary_bench). Thread-safety: a pure function.
#pragma once

#include <cstddef>

#include <fmt/format.h>

#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg::bench {

inline Command cycle_command(std::size_t n) {
  Command c{7, 1'797'000'000'000, {}};
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      Params p;
      p.emplace("area", Value{Polygon{{{0.0, 0.0}, {10.0, 0.0}, {10.0, 10.0}, {0.0, 10.0}}}});
      p.emplace("name", Value{fmt::format("P{:05}", i)});
      c.inputs.push_back(Envelope{"bridge/load-laptop", i + 1, AppEvent{EventClassId{"patrol"}, std::move(p), GoalId{3}},
                                  1'797'000'000'123});
    } else {
      c.inputs.push_back(Envelope{"bridge/load-patrollers", i + 1, GoalAchieved{GoalId{1000 + i}}, 1'797'000'000'456});
    }
  }
  return c;
}

}  // namespace cadre::reorg::bench
