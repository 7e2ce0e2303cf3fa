// digests(): FNV-1a 64 over a canonical walk of a replica's state (replica.hpp).
#include <bit>
#include <cstring>
#include <string_view>
#include <type_traits>
#include <variant>

#include "cadre/reorg/replica.hpp"

namespace cadre::reorg {

namespace {

class Fnv1a {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  // Strings carry their length, so ("ab", "c") and ("a", "bc") differ.
  void text(std::string_view s) {
    number(s.size());
    bytes(s.data(), s.size());
  }
  template <typename T>
  requires std::is_arithmetic_v<T>
  void number(T v) {
    if constexpr (std::is_floating_point_v<T>) {
      const double d = v == 0.0 ? 0.0 : static_cast<double>(v);  // -0.0 and 0.0 compare equal
      const auto bits = std::bit_cast<std::uint64_t>(d);
      bytes(&bits, sizeof bits);
    } else {
      const auto wide = static_cast<std::uint64_t>(v);
      bytes(&wide, sizeof wide);
    }
  }
  void value(const Value& v) {
    number(v.index());
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, std::string>) {
            text(x);
          } else if constexpr (std::is_same_v<T, Point>) {
            number(x.x);
            number(x.y);
          } else if constexpr (std::is_same_v<T, Polygon>) {
            number(x.size());
            for (const Point& q : x) {
              number(q.x);
              number(q.y);
            }
          } else {
            number(x);
          }
        },
        v);
  }
  [[nodiscard]] std::uint64_t done() const { return h_ == 0 ? 1 : h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

ReplicaDigests digests(const ReplicaLog& log) {
  Fnv1a applied;
  applied.number(log.watermarks().size());
  for (const auto& [source, watermark] : log.watermarks()) {
    applied.text(source);
    applied.number(watermark);
  }
  Fnv1a state;
  const ControlComponent& cc = log.control();
  const auto& goals = cc.goals().instances();
  state.number(goals.size());
  for (const auto& [id, g] : goals) {
    state.number(id.value);
    state.text(g.cls.value());
    state.number(static_cast<int>(g.state));
    state.number(g.parent ? g.parent->value : 0);
    state.number(g.params.size());
    for (const auto& [name, v] : g.params) {
      state.text(name);
      state.value(v);
    }
  }
  state.number(cc.agents().size());
  for (const auto& [id, rec] : cc.agents()) {
    state.text(id.value());
    state.number(rec.live ? 1 : 0);
    state.number(rec.decommissioned ? 1 : 0);
    state.number(rec.agent.possesses.size());
    for (const auto& [cap, v] : rec.agent.possesses) {
      state.text(cap.value());
      state.number(v);
    }
  }
  state.number(cc.assignments().size());
  for (const Assignment& a : cc.assignments()) {
    state.number(a.goal.value);
    state.text(a.agent.value());
    state.text(a.role.value());
    state.number(a.potential);
  }
  return {applied.done(), state.done()};
}

}  // namespace cadre::reorg
