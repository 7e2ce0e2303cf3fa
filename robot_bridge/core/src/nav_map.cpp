// parse_nav_map: a world file's area and on-map obstacles, through services/reorg/config's Reader
// (reader.hpp), so errors look like every other cadre config error.
#include "cadre/bridge/nav_map.hpp"

#include <array>
#include <exception>

#include <fmt/format.h>

#include "reader.hpp"

namespace cadre::bridge {

namespace {

namespace d = ::cadre::reorg::config::detail;
using d::MapView;
using d::Reader;
using d::Val;

constexpr std::array<std::string_view, 3> kObstacleKeys{"id", "polygon", "on_map"};

std::optional<Polygon> read_polygon(Reader& r, const Val& v, const std::string& what) {
  auto p = d::read_value(r, v, reorg::ParamType::kPolygon, what);
  if (!p) return std::nullopt;
  Polygon poly = from_model(std::get<reorg::Polygon>(*p));
  if (!is_simple(poly)) {
    r.error(v.mark, fmt::format("{} is not a simple polygon", what), "vertices in order, no crossing edges, an area");
    return std::nullopt;
  }
  return poly;
}

void read_map(Reader& r, const Val& top, NavMap& map) {
  auto m = MapView::open(r, top, "the world file");
  if (!m) return;
  if (auto v = m->get("world")) map.name = d::read_id(r, *v, "the world name").value_or("");
  if (auto v = m->require(r, "area", "area: [[x, y], ...] (metres)")) {
    if (auto p = read_polygon(r, *v, "the area")) map.area = std::move(*p);
  }
  auto v = m->get("obstacles");
  if (!v) return;
  auto list = d::open_list(r, *v, "'obstacles'", "a list of {id, polygon, on_map}");
  if (!list) return;
  for (const auto& item : *list) {
    auto om = MapView::open(r, item, "an obstacle");
    if (!om) continue;
    om->check_keys(r, kObstacleKeys);
    MapObstacle o;
    if (auto id = om->require(r, "id", "id: NAME")) o.id = d::read_id(r, *id, "the obstacle id").value_or("");
    bool on_map = true;
    if (auto f = om->get("on_map")) on_map = d::read_bool(r, *f, "'on_map' of an obstacle").value_or(true);
    if (auto p = om->require(r, "polygon", "polygon: [[x, y], ...]")) {
      if (auto poly = read_polygon(r, *p, fmt::format("obstacle '{}'", o.id))) o.polygon = std::move(*poly);
    }
    if (!on_map) {
      ++map.unknown_obstacles;
      continue;
    }
    map.obstacles.push_back(std::move(o));
  }
}

}  // namespace

Result<NavMap> parse_nav_map(std::string_view yaml_text, const std::string& file_name) {
  try {
    Reader r{file_name};
    auto top = d::load_document(r, yaml_text, "world");
    if (!top) return std::unexpected(r.take_error());
    NavMap map;
    map.file = file_name;
    read_map(r, *top, map);
    if (!r.ok()) return std::unexpected(r.take_error());
    return map;
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{}: error: the map loader failed unexpectedly ({})", file_name, e.what());
  } catch (...) {
    return fail(ErrorCode::kInternal, "{}: error: the map loader failed unexpectedly", file_name);
  }
}

Result<NavMap> load_nav_map(const std::string& path) {
  auto text = d::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_nav_map(*text, path);
}

}  // namespace cadre::bridge
