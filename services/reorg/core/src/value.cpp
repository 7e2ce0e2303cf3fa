#include "cadre/reorg/value.hpp"

#include <fmt/format.h>

namespace cadre::reorg {

ParamType type_of(const Value& v) { return static_cast<ParamType>(v.index()); }

std::string_view to_string(ParamType t) {
  switch (t) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kReal: return "real";
    case ParamType::kString: return "string";
    case ParamType::kPoint: return "point";
    case ParamType::kPolygon: return "polygon";
  }
  return "?";
}

std::optional<ParamType> param_type_from_string(std::string_view s) {
  for (auto t : {ParamType::kBool, ParamType::kInt, ParamType::kReal, ParamType::kString,
                 ParamType::kPoint, ParamType::kPolygon}) {
    if (to_string(t) == s) return t;
  }
  return std::nullopt;
}

namespace {
std::string point_text(const Point& p) { return fmt::format("({:g},{:g})", p.x, p.y); }
}  // namespace

std::string to_string(const Value& v) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return fmt::format("{}", i); }
    std::string operator()(double d) const { return fmt::format("{:g}", d); }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const Point& p) const { return point_text(p); }
    std::string operator()(const Polygon& poly) const {
      std::string out = "[";
      for (std::size_t i = 0; i < poly.size(); ++i) {
        if (i != 0) out += ',';
        out += point_text(poly[i]);
      }
      return out + "]";
    }
  };
  return std::visit(Visitor{}, v);
}

std::string to_string(const Params& p) {
  std::string out;
  for (const auto& [name, value] : p) {
    if (!out.empty()) out += ", ";
    out += name + "=" + to_string(value);
  }
  return out;
}

bool matches_common(const Params& a, const Params& b) {
  for (const auto& [name, value] : a) {
    auto it = b.find(name);
    if (it != b.end() && !(it->second == value)) return false;
  }
  return true;
}

}  // namespace cadre::reorg
