// parse_robot_config: config/robots/*.yaml (schema: config/robots/README.md) into RobotConfig.
// Every yaml-cpp call goes through services/reorg/config's Reader (reader.hpp), so this file
// reports errors exactly like the organization, team and scenario loaders.
#include "cadre/bridge/robot_config.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <exception>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "reader.hpp"

namespace cadre::bridge {

namespace {

namespace d = ::cadre::reorg::config::detail;
using d::MapView;
using d::Reader;
using d::Val;

constexpr std::array<std::string_view, 11> kTopKeys{"robot",  "agent_types", "description", "devices",   "software",
                                                    "health", "roles",       "safe_zone",   "state_file", "organization",
                                                    "navigation"};
constexpr std::array<std::string_view, 15> kNavigationKeys{
    "map",           "robot_radius",   "margin",       "resolution",     "front_extent",
    "half_width",    "avoid",          "stop_distance", "slow_distance", "avoid_distance",
    "max_tries",     "stuck_after_s",  "blocked_after_s", "backoff_s",   "sensed_decay_s"};
constexpr std::array<std::string_view, 3> kDeviceKeys{"base", "can", "camera"};
constexpr std::array<std::string_view, 3> kBaseKeys{"serial", "baud", "tcp"};
constexpr std::array<std::string_view, 4> kCanKeys{"interface", "trace_detector", "gripper", "heartbeat_grace_s"};
constexpr std::array<std::string_view, 2> kCameraKeys{"source", "mount"};
constexpr std::array<std::string_view, 5> kHealthKeys{"stall_factor", "battery_low_v", "battery_empty_v",
                                                      "camera_min_score", "hysteresis"};
constexpr std::array<std::string_view, 2> kSafeZoneKeys{"center", "radius"};
constexpr std::array<std::string_view, 4> kBehaviourNames{kPatroller, kMachineIdentifier, kDefuser, kAreaDivider};
constexpr std::array<std::string_view, 5> kFollowerKeys{"max_speed", "max_turn_rate", "lookahead", "goal_tolerance",
                                                        "turn_in_place"};
constexpr std::array<std::string_view, 14> kPatrollerKeys{
    "sweep_width",  "dedupe_radius", "min_confidence", "max_range",    "only_in_area",   "repeat",
    "rate_hz",      "confirm_frames", "confirm_hits",  "confirm_gate", "obstacle_margin", "sweep_along_longer_side",
    "boundary_walk", "teammate_margin"};
constexpr std::array<std::string_view, 9> kIdentifierKeys{"standoff",       "samples",          "defuse_ppb",
                                                          "inert_ppb",      "min_confidence",   "sample_timeout_s",
                                                          "approach_timeout_s", "rate_hz", "inert_sides"};
constexpr std::array<std::string_view, 9> kDefuserKeys{"grip_distance",     "backoff_distance", "backoff_speed",
                                                       "gripper_timeout_s", "grip_attempts",    "approach_timeout_s",
                                                       "rate_hz",           "approaches",       "face_tolerance"};
constexpr std::array<std::string_view, 3> kDividerKeys{"areas", "team_wait_s", "rate_hz"};
constexpr double kMaxRateHz = 1000.0;

std::vector<std::string_view> joined(std::span<const std::string_view> a, std::span<const std::string_view> b) {
  std::vector<std::string_view> out(a.begin(), a.end());
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

// A number in (lo, hi] (or [lo, hi] with `closed`).
void read_number(Reader& r, const MapView& m, std::string_view key, double& out, double lo, double hi,
                 bool closed = false) {
  auto v = m.get(key);
  if (!v) return;
  auto x = d::read_real(r, *v, fmt::format("'{}' of {}", key, m.what()));
  if (!x) return;
  const bool ok = (closed ? *x >= lo : *x > lo) && *x <= hi;
  if (!ok) {
    r.error(v->mark, fmt::format("'{}' of {} is {}, which is out of range", key, m.what(), d::describe(v->node)),
            fmt::format("a number in {}{}, {}]", closed ? "[" : "(", lo, hi));
    return;
  }
  out = *x;
}

void read_count(Reader& r, const MapView& m, std::string_view key, int& out, int lo, int hi) {
  auto v = m.get(key);
  if (!v) return;
  auto x = d::read_int(r, *v, fmt::format("'{}' of {}", key, m.what()));
  if (!x) return;
  if (*x < lo || *x > hi) {
    r.error(v->mark, fmt::format("'{}' of {} is {}, which is out of range", key, m.what(), *x),
            fmt::format("an integer in [{}, {}]", lo, hi));
    return;
  }
  out = static_cast<int>(*x);
}

void read_flag(Reader& r, const MapView& m, std::string_view key, bool& out) {
  auto v = m.get(key);
  if (!v) return;
  if (auto b = d::read_bool(r, *v, fmt::format("'{}' of {}", key, m.what()))) out = *b;
}

void read_follower(Reader& r, const MapView& m, FollowerParams& f) {
  read_number(r, m, "max_speed", f.max_speed, 0.0, 2.0);
  read_number(r, m, "max_turn_rate", f.max_turn_rate, 0.0, 6.0);
  read_number(r, m, "lookahead", f.lookahead, 0.0, 20.0);
  read_number(r, m, "goal_tolerance", f.goal_tolerance, 0.0, 5.0);
  read_number(r, m, "turn_in_place", f.turn_in_place, 0.0, 3.2);
}

std::optional<std::uint8_t> read_node_id(Reader& r, const MapView& m, std::string_view key) {
  auto v = m.get(key);
  if (!v) return std::nullopt;
  auto x = d::read_int(r, *v, fmt::format("the CANopen node id '{}' of {}", key, m.what()));
  if (!x) return std::nullopt;
  if (*x < 1 || *x > 127) {
    r.error(v->mark, fmt::format("the CANopen node id '{}' is {}, which is out of range", key, *x),
            "an integer in [1, 127]");
    return std::nullopt;
  }
  return static_cast<std::uint8_t>(*x);
}

void read_base(Reader& r, const Val& v, BaseDevice& base) {
  auto m = MapView::open(r, v, "'devices.base'");
  if (!m) return;
  m->check_keys(r, kBaseKeys);
  const bool serial = m->has("serial");
  const bool tcp = m->has("tcp");
  if (serial == tcp) {
    r.error(v.mark, serial ? "'devices.base' names both a serial port and a TCP address" : "'devices.base' names no transport",
            "exactly one of 'serial: /dev/ttyS0' or 'tcp: host:port'");
    return;
  }
  if (serial) {
    base.transport = BaseDevice::Transport::kSerial;
    auto p = m->get("serial");
    if (auto s = d::read_string(r, *p, "the serial port of 'devices.base'")) {
      if (s->empty() || s->front() != '/') {
        r.error(p->mark, fmt::format("the serial port {} is not an absolute path", d::quote(*s)), "a device path like /dev/ttyS0");
      } else {
        base.serial_path = *s;
      }
    }
    if (auto b = m->get("baud")) {
      auto x = d::read_int(r, *b, "the baud rate of 'devices.base'");
      constexpr std::array<std::int64_t, 4> kBauds{9600, 19200, 38400, 115200};
      if (x && std::find(kBauds.begin(), kBauds.end(), *x) == kBauds.end()) {
        r.error(b->mark, fmt::format("the baud rate {} is not one a P3-AT speaks", *x), "9600, 19200, 38400 or 115200");
      } else if (x) {
        base.baud = static_cast<std::uint32_t>(*x);
      }
    }
    return;
  }
  if (m->has("baud")) r.error(m->key("baud")->mark, "'baud' is given for a TCP base", "'baud' only with 'serial'");
  base.transport = BaseDevice::Transport::kTcp;
  auto t = m->get("tcp");
  auto s = d::read_string(r, *t, "the TCP address of 'devices.base'");
  if (!s) return;
  const auto colon = s->rfind(':');
  std::uint32_t port = 0;
  bool good = colon != std::string::npos && colon > 0 && colon + 1 < s->size();
  if (good) {
    const char* b = s->data() + colon + 1;
    const char* e = s->data() + s->size();
    auto [p, ec] = std::from_chars(b, e, port);
    good = ec == std::errc{} && p == e && port >= 1 && port <= 65535;
  }
  if (!good) {
    r.error(t->mark, fmt::format("the TCP address {} is not host:port", d::quote(*s)),
            "host:port with a port in [1, 65535], e.g. 127.0.0.1:8101");
    return;
  }
  base.host = s->substr(0, colon);
  base.port = static_cast<std::uint16_t>(port);
}

void read_devices(Reader& r, const Val& v, Devices& devices) {
  auto m = MapView::open(r, v, "'devices'");
  if (!m) return;
  m->check_keys(r, kDeviceKeys);
  if (auto b = m->get("base")) {
    devices.base.emplace();
    read_base(r, *b, *devices.base);
  }
  if (auto c = m->get("can")) {
    if (auto cm = MapView::open(r, *c, "'devices.can'")) {
      cm->check_keys(r, kCanKeys);
      CanDevice can;
      if (auto i = cm->require(r, "interface", "the CAN interface name, e.g. can0")) {
        can.interface = d::read_string(r, *i, "the CAN interface").value_or("");
        if (can.interface.empty() || can.interface.size() > 15) {
          r.error(i->mark, "the CAN interface name is empty or longer than 15 characters", "a name like can0");
        }
      }
      can.trace_detector = read_node_id(r, *cm, "trace_detector");
      can.gripper = read_node_id(r, *cm, "gripper");
      read_number(r, *cm, "heartbeat_grace_s", can.heartbeat_grace_s, 0.0, 60.0, true);
      if (can.trace_detector && can.gripper && *can.trace_detector == *can.gripper) {
        r.error(cm->key("gripper")->mark, "the gripper has the trace detector's node id", "distinct node ids");
      }
      if (!cm->has("trace_detector") && !cm->has("gripper")) {
        r.error(c->mark, "'devices.can' has no payload node", "'trace_detector' and/or 'gripper' node ids");
      }
      devices.can = std::move(can);
    }
  }
  if (auto c = m->get("camera")) {
    if (auto cm = MapView::open(r, *c, "'devices.camera'")) {
      cm->check_keys(r, kCameraKeys);
      CameraDevice cam;
      if (auto s = cm->require(r, "source", "a V4L2 device, a video file or an image folder")) {
        cam.source = d::read_string(r, *s, "the camera source").value_or("");
      }
      if (auto mount = cm->get("mount")) {
        if (auto list = d::open_list(r, *mount, "the camera mount", "[x, y, yaw] in metres and radians")) {
          if (list->size() != 3) {
            r.error(mount->mark, fmt::format("the camera mount has {} numbers", list->size()),
                    "[x, y, yaw] in metres and radians");
          } else {
            for (Eigen::Index i = 0; i < 3; ++i) {
              if (auto x = d::read_real(r, (*list)[static_cast<std::size_t>(i)], "a camera mount value")) cam.mount[i] = *x;
            }
          }
        }
      }
      devices.camera = std::move(cam);
    }
  }
}

// One role's parameters; the role name was checked by the caller.
void read_role(Reader& r, const std::string& name, const Val& v, RobotConfig& cfg) {
  const std::string what = fmt::format("role '{}'", name);
  auto m = MapView::open(r, v, what);
  if (!m) return;
  auto rate = [&](double& out) { read_number(r, *m, "rate_hz", out, 0.0, kMaxRateHz); };
  if (name == kPatroller) {
    m->check_keys(r, joined(kPatrollerKeys, kFollowerKeys));
    PatrollerParams p;
    rate(p.rate_hz);
    read_follower(r, *m, p.follower);
    read_number(r, *m, "sweep_width", p.sweep_width, 0.0, 100.0);
    read_number(r, *m, "dedupe_radius", p.dedupe_radius, 0.0, 100.0, true);
    read_number(r, *m, "min_confidence", p.min_confidence, 0.0, 1.0, true);
    read_number(r, *m, "max_range", p.max_range, 0.0, 1000.0);
    read_flag(r, *m, "only_in_area", p.only_in_area);
    read_count(r, *m, "confirm_frames", p.confirm_frames, 1, 100);
    read_count(r, *m, "confirm_hits", p.confirm_hits, 1, 100);
    read_number(r, *m, "confirm_gate", p.confirm_gate, 0.0, 100.0, true);
    read_number(r, *m, "obstacle_margin", p.obstacle_margin, 0.0, 100.0, true);
    read_number(r, *m, "teammate_margin", p.teammate_margin, 0.0, 100.0, true);
    if (p.confirm_hits > p.confirm_frames) {
      r.error(v.mark, fmt::format("'confirm_hits' of {} is {}, more than its confirm_frames ({})", m->what(),
                                  p.confirm_hits, p.confirm_frames),
              "confirm_hits <= confirm_frames");
    }
    read_flag(r, *m, "repeat", p.repeat);
    read_flag(r, *m, "sweep_along_longer_side", p.sweep_along_longer_side);
    read_flag(r, *m, "boundary_walk", p.boundary_walk);
    cfg.patroller = p;
  } else if (name == kMachineIdentifier) {
    m->check_keys(r, joined(kIdentifierKeys, kFollowerKeys));
    IdentifierParams p;
    rate(p.rate_hz);
    read_follower(r, *m, p.follower);
    read_number(r, *m, "standoff", p.standoff, 0.0, 10.0, true);
    read_count(r, *m, "samples", p.samples, 1, 100);
    read_count(r, *m, "inert_sides", p.inert_sides, 1, 8);
    read_number(r, *m, "defuse_ppb", p.defuse_ppb, 0.0, 65535.0);
    read_number(r, *m, "inert_ppb", p.inert_ppb, 0.0, 65535.0, true);
    read_number(r, *m, "min_confidence", p.min_confidence, 0.0, 1.0, true);
    read_number(r, *m, "sample_timeout_s", p.sample_timeout_s, 0.0, 3600.0);
    read_number(r, *m, "approach_timeout_s", p.approach_timeout_s, 0.0, 86400.0);
    if (p.inert_ppb >= p.defuse_ppb) {
      r.error(v.mark, fmt::format("{} has inert_ppb {} at or above defuse_ppb {}", what, p.inert_ppb, p.defuse_ppb),
              "inert_ppb < defuse_ppb (between them an object is uncertain)");
    }
    cfg.identifier = p;
  } else if (name == kDefuser) {
    m->check_keys(r, joined(kDefuserKeys, kFollowerKeys));
    DefuserParams p;
    rate(p.rate_hz);
    read_follower(r, *m, p.follower);
    read_number(r, *m, "grip_distance", p.grip_distance, 0.0, 5.0);
    read_number(r, *m, "backoff_distance", p.backoff_distance, 0.0, 10.0, true);
    read_number(r, *m, "backoff_speed", p.backoff_speed, 0.0, 2.0);
    read_number(r, *m, "gripper_timeout_s", p.gripper_timeout_s, 0.0, 600.0);
    read_count(r, *m, "grip_attempts", p.grip_attempts, 1, 20);
    read_count(r, *m, "approaches", p.approaches, 1, 20);
    read_number(r, *m, "face_tolerance", p.face_tolerance, 0.0, 3.2);
    read_number(r, *m, "approach_timeout_s", p.approach_timeout_s, 0.0, 86400.0);
    cfg.defuser = p;
  } else if (name == kAreaDivider) {
    m->check_keys(r, kDividerKeys);
    AreaDividerParams p;
    rate(p.rate_hz);
    read_count(r, *m, "areas", p.areas, 0, 1000);
    read_number(r, *m, "team_wait_s", p.team_wait_s, 0.0, 3600.0, true);
    cfg.area_divider = p;
  }
}

// What each behaviour needs from the devices and the rest of the file.
void check_role_needs(Reader& r, const MapView& roles, const RobotConfig& cfg) {
  auto need = [&](std::string_view role, bool ok, std::string_view what, std::string_view expected) {
    const auto* k = roles.key(role);
    if (k != nullptr && !ok) r.error(k->mark, fmt::format("role '{}' needs {}", role, what), expected);
  };
  const auto& dev = cfg.devices;
  need(kPatroller, dev.base.has_value(), "a base", "'devices.base'");
  need(kPatroller, dev.camera.has_value(), "a camera", "'devices.camera'");
  need(kMachineIdentifier, dev.base.has_value(), "a base", "'devices.base'");
  need(kMachineIdentifier, dev.has_trace_detector(), "a trace detector", "'devices.can.trace_detector'");
  need(kDefuser, dev.base.has_value(), "a base", "'devices.base'");
  need(kDefuser, dev.has_gripper(), "a gripper", "'devices.can.gripper'");
  need(kDefuser, cfg.safe_zone.has_value(), "a safe zone", "'safe_zone: {center: [x, y], radius: r}'");
}

// navigation: the known map (a world file, relative to the robot file) and the tuning.
void read_navigation(Reader& r, const Val& v, NavigationParams& nav) {
  auto m = MapView::open(r, v, "'navigation'");
  if (!m) return;
  m->check_keys(r, kNavigationKeys);
  read_number(r, *m, "robot_radius", nav.robot_radius, 0.0, 5.0);
  read_number(r, *m, "margin", nav.margin, 0.0, 5.0, true);
  read_number(r, *m, "resolution", nav.resolution, 0.01, 2.0, true);
  read_number(r, *m, "front_extent", nav.front_extent, 0.0, 5.0);
  read_number(r, *m, "half_width", nav.half_width, 0.0, 5.0);
  read_flag(r, *m, "avoid", nav.avoid.enabled);
  read_number(r, *m, "stop_distance", nav.avoid.stop_distance, 0.0, 10.0, true);
  read_number(r, *m, "slow_distance", nav.avoid.slow_distance, 0.0, 10.0, true);
  read_number(r, *m, "avoid_distance", nav.avoid.avoid_distance, 0.0, 10.0, true);
  read_count(r, *m, "max_tries", nav.recovery.max_tries, 0, 100);
  read_number(r, *m, "stuck_after_s", nav.recovery.stuck_after_s, 0.0, 3600.0);
  read_number(r, *m, "blocked_after_s", nav.recovery.blocked_after_s, 0.0, 3600.0);
  read_number(r, *m, "backoff_s", nav.recovery.backoff_s, 0.0, 60.0, true);
  read_number(r, *m, "sensed_decay_s", nav.recovery.sensed_decay_s, 0.0, 3600.0);
  if (nav.avoid.slow_distance < nav.avoid.stop_distance) {
    r.error(v.mark, "'navigation' has slow_distance below stop_distance", "stop_distance <= slow_distance");
  }
  auto f = m->get("map");
  if (!f) return;
  auto name = d::read_string(r, *f, "the map file");
  if (!name) return;
  std::filesystem::path path{*name};
  if (path.is_relative()) path = std::filesystem::path{r.file()}.parent_path() / path;
  auto map = load_nav_map(path.lexically_normal().string());
  if (!map) {
    r.error(f->mark, fmt::format("the map {} cannot be used: {}", d::quote(*name), map.error().message),
            "a world file (config/worlds/*.yaml), relative to the robot file");
    return;
  }
  nav.map_file = map->file;
  nav.map = std::make_shared<const NavMap>(std::move(*map));
}

void read_robot(Reader& r, const Val& top, const reorg::Organization* org, RobotConfig& cfg) {
  auto m = MapView::open(r, top, "the robot file");
  if (!m) return;
  m->check_keys(r, kTopKeys);
  std::optional<d::OrgNames> names;
  if (org != nullptr) names.emplace(*org);
  if (auto v = m->require(r, "robot", "the robot's agent id")) cfg.id = reorg::AgentId{d::read_id(r, *v, "the robot's id").value_or("")};
  if (auto v = m->get("organization")) {
    auto name = d::read_string(r, *v, "the organization of the robot");
    if (name && org != nullptr && *name != org->name) {
      r.error(v->mark, fmt::format("the robot is for organization {}", d::quote(*name)),
              fmt::format("'{}' (the organization it is loaded with)", org->name));
    }
  }
  if (auto v = m->get("description")) cfg.description = d::read_string(r, *v, "the description").value_or("");
  if (auto v = m->require(r, "agent_types", "a list of agent types")) {
    if (auto list = d::open_list(r, *v, "'agent_types'", "a list of agent type names")) {
      if (list->empty()) r.error(v->mark, "the robot has no agent types", "at least one agent type");
      for (const auto& x : *list) {
        auto id = d::read_id(r, x, "an agent type");
        if (!id) continue;
        if (names && !names->types.check(r, *id, x.mark)) continue;
        if (std::find(cfg.agent_types.begin(), cfg.agent_types.end(), reorg::AgentTypeId{*id}) != cfg.agent_types.end()) {
          r.error(x.mark, fmt::format("agent type '{}' is listed twice", *id), "each type once");
          continue;
        }
        cfg.agent_types.emplace_back(*id);
      }
    }
  }
  if (auto v = m->get("devices")) read_devices(r, *v, cfg.devices);
  if (auto v = m->get("software")) {
    if (auto sm = MapView::open(r, *v, "'software'")) {
      for (const auto& [key, value] : sm->entries()) {
        auto x = d::read_unit(r, value, fmt::format("the value of software capability {}", d::quote(key.name)));
        if (!d::is_id(key.name)) {
          r.error(key.mark, fmt::format("the capability name {}", d::quote(key.name)), d::id_expectation());
          continue;
        }
        if (names && !names->caps.check(r, key.name, key.mark)) continue;
        if (x) cfg.software[reorg::CapabilityId{key.name}] = *x;
      }
    }
  }
  if (auto v = m->get("health")) {
    if (auto hm = MapView::open(r, *v, "'health'")) {
      hm->check_keys(r, kHealthKeys);
      auto& h = cfg.health;
      read_number(r, *hm, "stall_factor", h.stall_factor, 0.0, 1.0, true);
      read_number(r, *hm, "battery_low_v", h.battery_low_v, 0.0, 100.0, true);
      read_number(r, *hm, "battery_empty_v", h.battery_empty_v, 0.0, 100.0, true);
      read_number(r, *hm, "camera_min_score", h.camera_min_score, 0.0, 1.0, true);
      read_number(r, *hm, "hysteresis", h.hysteresis, 0.0, 1.0, true);
      if (h.battery_empty_v > h.battery_low_v) {
        r.error(v->mark, "'health' has battery_empty_v above battery_low_v", "battery_empty_v <= battery_low_v");
      }
    }
  }
  if (auto v = m->get("safe_zone")) {
    if (auto zm = MapView::open(r, *v, "'safe_zone'")) {
      zm->check_keys(r, kSafeZoneKeys);
      SafeZone z;
      if (auto c = zm->require(r, "center", "[x, y]")) {
        if (auto p = d::read_value(r, *c, reorg::ParamType::kPoint, "the centre of the safe zone")) {
          z.center = from_model(std::get<reorg::Point>(*p));
        }
      }
      read_number(r, *zm, "radius", z.radius, 0.0, 1000.0);
      cfg.safe_zone = z;
    }
  }
  if (auto v = m->get("navigation")) read_navigation(r, *v, cfg.navigation);
  if (auto v = m->get("state_file")) cfg.state_file = d::read_string(r, *v, "the state file").value_or("");
  if (auto v = m->get("roles")) {
    if (auto rm = MapView::open(r, *v, "'roles'")) {
      d::NameTable behaviours{"role behaviour"};
      for (auto b : kBehaviourNames) behaviours.add(std::string{b});
      for (const auto& [key, value] : rm->entries()) {
        if (names && !names->roles.check(r, key.name, key.mark)) continue;
        if (!behaviours.check(r, key.name, key.mark)) continue;
        read_role(r, key.name, value, cfg);
      }
      check_role_needs(r, *rm, cfg);
    }
  }
}

}  // namespace

std::optional<double> RobotConfig::rate_hz(const reorg::RoleId& role) const {
  const std::string& r = role.value();
  if (r == kPatroller && patroller) return patroller->rate_hz;
  if (r == kMachineIdentifier && identifier) return identifier->rate_hz;
  if (r == kDefuser && defuser) return defuser->rate_hz;
  if (r == kAreaDivider && area_divider) return area_divider->rate_hz;
  return std::nullopt;
}

Result<RobotConfig> parse_robot_config(std::string_view yaml_text, const std::string& file_name,
                                       const reorg::Organization* org) {
  try {
    Reader r{file_name};
    auto top = d::load_document(r, yaml_text, "robot");
    if (!top) return std::unexpected(r.take_error());
    RobotConfig cfg;
    cfg.file = file_name;
    read_robot(r, *top, org, cfg);
    if (!r.ok()) return std::unexpected(r.take_error());
    return cfg;
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly ({})", file_name, e.what());
  } catch (...) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly", file_name);
  }
}

Result<RobotConfig> load_robot_config(const std::string& path, const reorg::Organization* org) {
  auto text = d::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_robot_config(*text, path, org);
}

}  // namespace cadre::bridge
