// Parameter values of goal and event instances: typed, ordered, comparable, printable.
//
//   Params p{{"area", Value{Polygon{{0,0},{10,0},{10,10}}}}, {"object", Value{std::string{"obj-3"}}}};
//   to_string(p) == "area=[(0,0),(10,0),(10,10)], object=obj-3"
//
// Params is an ordered map so that iteration (and so every output) is the same on every replica.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace cadre::reorg {

struct Point {
  double x = 0.0;
  double y = 0.0;
  auto operator<=>(const Point&) const = default;
};
using Polygon = std::vector<Point>;

enum class ParamType { kBool, kInt, kReal, kString, kPoint, kPolygon };

using Value = std::variant<bool, std::int64_t, double, std::string, Point, Polygon>;
using Params = std::map<std::string, Value, std::less<>>;

[[nodiscard]] ParamType type_of(const Value& v);
[[nodiscard]] std::string_view to_string(ParamType t);
[[nodiscard]] std::optional<ParamType> param_type_from_string(std::string_view s);
[[nodiscard]] std::string to_string(const Value& v);
[[nodiscard]] std::string to_string(const Params& p);

// True when every parameter that both maps name has the same value in each (used by negative
// triggers: "instances matching the parameter values of the event").
[[nodiscard]] bool matches_common(const Params& a, const Params& b);

}  // namespace cadre::reorg
