// StrongId<Tag>: a name-like identifier that cannot be confused with another kind of id.
//
//   struct AgentTag {};  using AgentId = StrongId<AgentTag>;
//   AgentId a{"patroller-1"};  a.value() == "patroller-1";
//
// Ordered (so maps and sorts are deterministic across replicas), hashable, formattable.
// Thread-safety: plain values.
#pragma once

#include <compare>
#include <functional>
#include <string>
#include <string_view>

#include <fmt/format.h>

namespace cadre {

template <typename Tag>
class StrongId {
 public:
  StrongId() = default;
  explicit StrongId(std::string value) : value_(std::move(value)) {}
  [[nodiscard]] const std::string& value() const noexcept { return value_; }
  [[nodiscard]] bool empty() const noexcept { return value_.empty(); }
  auto operator<=>(const StrongId&) const = default;
  bool operator==(const StrongId&) const = default;

 private:
  std::string value_;
};

}  // namespace cadre

template <typename Tag>
struct std::hash<cadre::StrongId<Tag>> {
  std::size_t operator()(const cadre::StrongId<Tag>& id) const noexcept {
    return std::hash<std::string>{}(id.value());
  }
};

template <typename Tag>
struct fmt::formatter<cadre::StrongId<Tag>> : fmt::formatter<std::string_view> {
  auto format(const cadre::StrongId<Tag>& id, fmt::format_context& ctx) const {
    return fmt::formatter<std::string_view>::format(id.value(), ctx);
  }
};
