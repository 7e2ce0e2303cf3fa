// The world-file loader: the one place yaml-cpp is called for cadre-sim. Each check returns the
// first error as "FILE:LINE:COL: error: WHAT, expected EXPECTED"; the World is never built from
// a file that failed.
#include "cadre/sim_world/world_spec.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace cadre::sim_world {
namespace {

constexpr std::size_t kMaxFileBytes = std::size_t{1} << 20;

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::unexpected<Error> error(const YAML::Mark& m, std::string_view what, std::string_view expected) const {
    if (m.line < 0) return fail(ErrorCode::kInvalidInput, "{}: error: {}, expected {}", file_, what, expected);
    return fail(ErrorCode::kInvalidInput, "{}:{}:{}: error: {}, expected {}", file_, m.line + 1, m.column + 1, what,
                expected);
  }

  Result<void> map(const YAML::Node& n, std::string_view what, std::initializer_list<std::string_view> keys) const {
    if (!n.IsMap()) return error(n.Mark(), fmt::format("{} is not a map", what), "a map");
    for (const auto& kv : n) {
      const auto key = kv.first.Scalar();
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::string list;
        for (auto k : keys) list += (list.empty() ? "" : ", ") + std::string(k);
        return error(kv.first.Mark(), fmt::format("unknown key '{}' in {}", key, what), fmt::format("one of {}", list));
      }
    }
    return {};
  }

  Result<double> number(const YAML::Node& n, std::string_view what) const {
    if (n.IsScalar()) {
      try {
        const double v = n.as<double>();
        if (std::isfinite(v)) return v;
      } catch (const YAML::Exception&) {
      }
    }
    return error(n.Mark(), fmt::format("{} is '{}'", what, n.IsScalar() ? n.Scalar() : "not a scalar"),
                 "a finite number");
  }

  Result<double> positive(const YAML::Node& n, std::string_view what) const {
    auto v = number(n, what);
    if (v && *v <= 0.0) return error(n.Mark(), fmt::format("{} is {}", what, *v), "a number > 0");
    return v;
  }

  Result<std::string> id(const YAML::Node& n, std::string_view what) const {
    if (!n.IsScalar() || n.Scalar().empty()) return error(n.Mark(), fmt::format("{} is empty or not a name", what), "a name");
    const auto& s = n.Scalar();
    const bool ok = s.size() <= 64 && std::all_of(s.begin(), s.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
    });
    if (!ok || s.front() == '.') {
      return error(n.Mark(), fmt::format("{} '{}'", what, s),
                   "letters, digits, '-', '_' or '.' (not first), at most 64 characters (it names a socket file)");
    }
    return s;
  }

  Result<Eigen::Vector2d> point(const YAML::Node& n, std::string_view what) const {
    if (!n.IsSequence() || n.size() != 2) return error(n.Mark(), fmt::format("{} is not a point", what), "[x, y] in metres");
    auto x = number(n[0], what);
    if (!x) return std::unexpected(x.error());
    auto y = number(n[1], what);
    if (!y) return std::unexpected(y.error());
    return Eigen::Vector2d(*x, *y);
  }

  Result<Polygon> polygon(const YAML::Node& n, std::string_view what) const {
    if (!n || !n.IsSequence() || n.size() < 3) {
      return error(n ? n.Mark() : YAML::Mark::null_mark(), fmt::format("{} has fewer than 3 vertices", what),
                   "a list of at least 3 [x, y] points");
    }
    Polygon out;
    for (const auto& v : n) {
      auto p = point(v, fmt::format("a vertex of {}", what));
      if (!p) return std::unexpected(p.error());
      out.push_back(*p);
    }
    double area2 = 0.0;
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto& a = out[i];
      const auto& b = out[(i + 1) % out.size()];
      area2 += a.x() * b.y() - b.x() * a.y();
    }
    if (std::abs(area2) < 1e-9) return error(n.Mark(), fmt::format("{} has no area", what), "a polygon with area");
    return out;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

#define CADRE_TRY(var, expr)                        \
  auto var##_r = (expr);                            \
  if (!var##_r) return std::unexpected(var##_r.error()); \
  auto var = std::move(*var##_r)

#define CADRE_TRY_VOID(expr)                         \
  do {                                               \
    auto r_ = (expr);                                \
    if (!r_) return std::unexpected(r_.error());     \
  } while (0)

Result<WorldSpec> parse_root(const Reader& r, const YAML::Node& root) {
  WorldSpec w;
  w.file = r.file();
  CADRE_TRY_VOID(r.map(root, "the top level",
                       {"world", "description", "area", "safe_zone", "objects", "obstacles", "robots", "camera",
                        "trace_reach_m", "grip_reach_m", "gripper_offset_m", "robot_radius_m"}));
  if (!root["world"]) return r.error(root.Mark(), "the key 'world' is missing", "world: NAME");
  CADRE_TRY(name, r.id(root["world"], "the world name"));
  w.name = name;
  if (!root["area"]) return r.error(root.Mark(), "the key 'area' is missing", "area: [[x, y], ...] (metres)");
  CADRE_TRY(area, r.polygon(root["area"], "the area"));
  w.area = area;
  if (!root["safe_zone"]) return r.error(root.Mark(), "the key 'safe_zone' is missing", "safe_zone: [[x, y], ...]");
  CADRE_TRY(safe, r.polygon(root["safe_zone"], "the safe zone"));
  w.safe_zone = safe;
  const std::pair<const char*, double*> scalars[] = {{"trace_reach_m", &w.trace_reach_m},
                                                     {"grip_reach_m", &w.grip_reach_m},
                                                     {"gripper_offset_m", &w.gripper_offset_m},
                                                     {"robot_radius_m", &w.robot_radius_m}};
  for (const auto& [key, dst] : scalars) {
    if (root[key]) {
      CADRE_TRY(v, r.positive(root[key], key));
      *dst = v;
    }
  }
  if (const auto cam = root["camera"]) {
    CADRE_TRY_VOID(r.map(cam, "camera", {"width", "height", "hfov_deg", "rate_hz", "height_m"}));
    if (cam["width"]) {
      CADRE_TRY(v, r.positive(cam["width"], "camera width"));
      if (v > 4096 || v != std::floor(v)) return r.error(cam["width"].Mark(), "camera width", "an integer in 1..4096");
      w.camera.width = static_cast<int>(v);
    }
    if (cam["height"]) {
      CADRE_TRY(v, r.positive(cam["height"], "camera height"));
      if (v > 4096 || v != std::floor(v)) return r.error(cam["height"].Mark(), "camera height", "an integer in 1..4096");
      w.camera.height = static_cast<int>(v);
    }
    if (cam["hfov_deg"]) {
      CADRE_TRY(v, r.positive(cam["hfov_deg"], "camera hfov_deg"));
      if (v >= 180.0) return r.error(cam["hfov_deg"].Mark(), fmt::format("hfov_deg is {}", v), "a number in (0, 180)");
      w.camera.hfov_deg = v;
    }
    if (cam["rate_hz"]) {
      CADRE_TRY(v, r.positive(cam["rate_hz"], "camera rate_hz"));
      if (v > 60.0) return r.error(cam["rate_hz"].Mark(), fmt::format("rate_hz is {}", v), "a number in (0, 60]");
      w.camera.rate_hz = v;
    }
    if (cam["height_m"]) {
      CADRE_TRY(v, r.positive(cam["height_m"], "camera height_m"));
      w.camera.mount_height_m = v;
    }
  }
  std::set<std::string> ids;
  const auto unique = [&](const std::string& id, const YAML::Node& at) -> Result<void> {
    if (!ids.insert(id).second) return r.error(at.Mark(), fmt::format("the id '{}' is used twice", id), "unique ids");
    return {};
  };
  if (const auto obstacles = root["obstacles"]) {
    if (!obstacles.IsSequence()) return r.error(obstacles.Mark(), "obstacles is not a list", "a list of {id, polygon}");
    for (const auto& o : obstacles) {
      CADRE_TRY_VOID(r.map(o, "an obstacle", {"id", "polygon", "on_map"}));
      if (!o["id"]) return r.error(o.Mark(), "an obstacle has no id", "id: NAME");
      CADRE_TRY(id, r.id(o["id"], "the obstacle id"));
      CADRE_TRY_VOID(unique(id, o["id"]));
      if (!o["polygon"]) return r.error(o.Mark(), fmt::format("obstacle '{}' has no polygon", id), "polygon: [[x, y], ...]");
      CADRE_TRY(poly, r.polygon(o["polygon"], fmt::format("obstacle '{}'", id)));
      bool on_map = true;
      if (const auto f = o["on_map"]) {
        if (!f.IsScalar() || (f.Scalar() != "true" && f.Scalar() != "false")) {
          return r.error(f.Mark(), fmt::format("obstacle '{}' has on_map '{}'", id, f.IsScalar() ? f.Scalar() : ""),
                         "on_map: true or on_map: false");
        }
        on_map = f.Scalar() == "true";
      }
      w.obstacles.push_back({id, poly, on_map});
    }
  }
  if (const auto objects = root["objects"]) {
    if (!objects.IsSequence()) return r.error(objects.Mark(), "objects is not a list", "a list of {id, kind, position}");
    for (const auto& o : objects) {
      CADRE_TRY_VOID(r.map(o, "an object", {"id", "kind", "position", "size"}));
      if (!o["id"]) return r.error(o.Mark(), "an object has no id", "id: NAME");
      ObjectSpec s;
      CADRE_TRY(id, r.id(o["id"], "the object id"));
      CADRE_TRY_VOID(unique(id, o["id"]));
      s.id = id;
      const auto kind = o["kind"];
      if (!kind || !kind.IsScalar() || (kind.Scalar() != "ied" && kind.Scalar() != "inert")) {
        return r.error(kind ? kind.Mark() : o.Mark(), fmt::format("object '{}' has kind '{}'", id, kind && kind.IsScalar() ? kind.Scalar() : ""),
                       "kind: ied or kind: inert");
      }
      s.kind = kind.Scalar() == "ied" ? ObjectKind::kIed : ObjectKind::kInert;
      if (!o["position"]) return r.error(o.Mark(), fmt::format("object '{}' has no position", id), "position: [x, y]");
      CADRE_TRY(pos, r.point(o["position"], fmt::format("the position of '{}'", id)));
      if (!inside(w.area, pos)) {
        return r.error(o["position"].Mark(), fmt::format("object '{}' at ({}, {}) is outside the area", id, pos.x(), pos.y()),
                       "a position inside the area polygon");
      }
      s.position = pos;
      if (const auto size = o["size"]) {
        if (!size.IsSequence() || size.size() != 2) return r.error(size.Mark(), "size is not a pair", "size: [width_m, height_m]");
        CADRE_TRY(wd, r.positive(size[0], "the object width"));
        CADRE_TRY(ht, r.positive(size[1], "the object height"));
        s.width_m = wd;
        s.height_m = ht;
      }
      w.objects.push_back(s);
    }
  }
  const auto robots = root["robots"];
  if (!robots || !robots.IsSequence() || robots.size() == 0) {
    return r.error(robots ? robots.Mark() : root.Mark(), "no robots", "robots: a list of {id, start, devices}");
  }
  for (const auto& o : robots) {
    CADRE_TRY_VOID(r.map(o, "a robot", {"id", "start", "devices"}));
    if (!o["id"]) return r.error(o.Mark(), "a robot has no id", "id: NAME");
    RobotSpec s;
    CADRE_TRY(id, r.id(o["id"], "the robot id"));
    CADRE_TRY_VOID(unique(id, o["id"]));
    s.id = id;
    const auto start = o["start"];
    if (!start || !start.IsSequence() || start.size() != 3) {
      return r.error(start ? start.Mark() : o.Mark(), fmt::format("robot '{}' has no start pose", id),
                     "start: [x_m, y_m, theta_deg]");
    }
    for (std::size_t k = 0; k < 3; ++k) {
      CADRE_TRY(v, r.number(start[k], fmt::format("the start pose of '{}'", id)));
      s.start[static_cast<Eigen::Index>(k)] = v;
    }
    s.start.z() = s.start.z() * 3.14159265358979323846 / 180.0;
    const Eigen::Vector2d p = s.start.head<2>();
    if (!inside(w.area, p)) {
      return r.error(start.Mark(), fmt::format("robot '{}' starts at ({}, {}), outside the area", id, p.x(), p.y()),
                     "a start position inside the area polygon");
    }
    for (const auto& ob : w.obstacles) {
      if (inside(ob.polygon, p)) {
        return r.error(start.Mark(), fmt::format("robot '{}' starts inside obstacle '{}'", id, ob.id), "a free start position");
      }
    }
    const auto devices = o["devices"];
    if (!devices || !devices.IsSequence() || devices.size() == 0) {
      return r.error(devices ? devices.Mark() : o.Mark(), fmt::format("robot '{}' has no devices", id),
                     "devices: a list of base, trace_detector, gripper, camera");
    }
    for (const auto& d : devices) {
      const std::string dev = d.IsScalar() ? d.Scalar() : "";
      bool* flag = dev == "base"             ? &s.devices.base
                   : dev == "trace_detector" ? &s.devices.trace_detector
                   : dev == "gripper"        ? &s.devices.gripper
                   : dev == "camera"         ? &s.devices.camera
                                              : nullptr;
      if (flag == nullptr) {
        return r.error(d.Mark(), fmt::format("robot '{}' has the device '{}'", id, dev),
                       "base, trace_detector, gripper or camera");
      }
      if (*flag) return r.error(d.Mark(), fmt::format("robot '{}' lists '{}' twice", id, dev), "each device once");
      *flag = true;
    }
    w.robots.push_back(s);
  }
  return w;
}

}  // namespace

std::string_view to_string(ObjectKind kind) { return kind == ObjectKind::kIed ? "ied" : "inert"; }

bool inside(const Polygon& poly, const Eigen::Vector2d& p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

double distance_to_boundary(const Polygon& poly, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d a = poly[i];
    const Eigen::Vector2d b = poly[(i + 1) % poly.size()];
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

Result<WorldSpec> parse_world(std::string_view text, const std::string& file) {
  const Reader r(file);
  if (text.size() > kMaxFileBytes) {
    return fail(ErrorCode::kTooLarge, "{}: error: the file is {} bytes, expected at most 1 MiB", file, text.size());
  }
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    if (!root || root.IsNull()) return r.error(YAML::Mark::null_mark(), "the file is empty", "a world map");
    return parse_root(r, root);
  } catch (const YAML::ParserException& e) {
    return r.error(e.mark, fmt::format("YAML syntax error: {}", e.msg), "well-formed YAML");
  } catch (const YAML::Exception& e) {
    return r.error(e.mark, fmt::format("YAML error: {}", e.msg), "a world map");
  }
}

Result<WorldSpec> load_world_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(ErrorCode::kIo, "{}: error: cannot open the world file", path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_world(ss.str(), path);
}

}  // namespace cadre::sim_world
