// Score: an OMACS value in [0, 1] (achieves, possesses, rcf, potential) in fixed point.
//
// Every potential is rounded once to a multiple of 1e-6 (kScoreOne = 1'000'000) and from then on
// all arithmetic is on integers. So an oaf is a sum that does not depend on summation order, and
// two replicas on different machines compare assignments bit-for-bit identically. Optimality is
// exact on these rounded potentials.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include <fmt/format.h>

namespace cadre::reorg {

using Score = std::int64_t;
inline constexpr Score kScoreOne = 1'000'000;

[[nodiscard]] inline Score to_score(double v) {
  if (!(v > 0.0)) return 0;  // also NaN
  if (v >= 1.0) return kScoreOne;
  return static_cast<Score>(std::llround(v * static_cast<double>(kScoreOne)));
}
[[nodiscard]] inline double to_double(Score s) {
  return static_cast<double>(s) / static_cast<double>(kScoreOne);
}
[[nodiscard]] inline std::string format_score(Score s) { return fmt::format("{:.6f}", to_double(s)); }

}  // namespace cadre::reorg
