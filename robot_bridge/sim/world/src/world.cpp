#include "cadre/sim_world/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cadre/camera/intrinsics.hpp"
#include "cadre/camera_sim/sim_camera.hpp"

namespace cadre::sim_world {
namespace {

constexpr std::uint8_t kObjectWidthPct = 30;   // an IED between the jaws stops them at 30 % open

// The P3-AT's sonar ring (x m, y m, heading deg; AriaCoda params/p3at.p, notes section 1.7): the
// same table as the bridge's (robot_bridge/core avoidance.hpp), kept here so the simulator does
// not depend on the bridge.
struct Transducer {
  double x, y, heading_deg;
};
constexpr Transducer kSonars[16] = {
    {0.147, 0.136, 90},    {0.193, 0.119, 50},    {0.227, 0.079, 30},    {0.245, 0.027, 10},
    {0.245, -0.027, -10},  {0.227, -0.079, -30},  {0.193, -0.119, -50},  {0.147, -0.136, -90},
    {-0.144, -0.136, -90}, {-0.189, -0.119, -130}, {-0.223, -0.079, -150}, {-0.241, -0.027, -170},
    {-0.241, 0.027, 170},  {-0.223, 0.079, 150},  {-0.189, 0.119, 130},  {-0.144, 0.136, 90},
};
constexpr double kSonarMaxRange = 4.335;          // m (SonarMaxRange); beyond: no echo
constexpr std::uint16_t kNoEcho = 5000;           // mm, what a P3-AT reads with no echo
constexpr double kSonarHalfBeam = 10.0;           // deg: three rays per transducer, axis and +-this

// Distance along the ray (at, dir) to the polygon's edges; infinity when it misses.
double ray_to_polygon(const Eigen::Vector2d& at, const Eigen::Vector2d& dir, const Polygon& poly) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d p = poly[i], e = poly[(i + 1) % poly.size()] - poly[i];
    const double den = dir.x() * e.y() - dir.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const Eigen::Vector2d w = p - at;
    const double t = (w.x() * e.y() - w.y() * e.x()) / den;
    const double u = (w.x() * dir.y() - w.y() * dir.x()) / den;
    if (t >= 0.0 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
  }
  return best;
}

// Distance along the ray to a disc; infinity when it misses (0 when it starts inside).
double ray_to_disc(const Eigen::Vector2d& at, const Eigen::Vector2d& dir, const Eigen::Vector2d& c, double r) {
  const Eigen::Vector2d f = at - c;
  const double b = f.dot(dir);
  const double cc = f.squaredNorm() - r * r;
  if (cc <= 0.0) return 0.0;
  const double disc = b * b - cc;
  if (disc < 0.0) return std::numeric_limits<double>::infinity();
  const double t = -b - std::sqrt(disc);
  return t >= 0.0 ? t : std::numeric_limits<double>::infinity();
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

}  // namespace

std::string_view to_string(ObjectState state) {
  switch (state) {
    case ObjectState::kInPlace: return "in_place";
    case ObjectState::kCarried: return "carried";
    case ObjectState::kDisposed: return "disposed";
  }
  return "?";
}

struct RobotSlot {
  const RobotSpec* spec = nullptr;
  std::unique_ptr<p3at_emulator::P3atEmulator> base;
  std::unique_ptr<can_emulator::TraceDetectorEmulator> trace;
  std::unique_ptr<can_emulator::GripperEmulator> gripper;
  std::unique_ptr<can::FrameStream> can_stream;
  std::unique_ptr<can_emulator::EmulatedCanBus> can_bus;
  std::unique_ptr<camera_sim::SimCamera> camera;
  CameraLinkInfo camera_link;
  bool killed = false, stalled = false, cut = false, blackout = false;
  bool trace_silenced = false, gripper_silenced = false;
  bool blocked = false;
  std::optional<std::size_t> holding;   // object index
  std::uint64_t can_errors = 0;
};

struct ObjectSlot {
  const ObjectSpec* spec = nullptr;
  Eigen::Vector2d position;
  ObjectState state = ObjectState::kInPlace;
  std::optional<std::size_t> carried_by;
};

struct World::Impl {
  WorldSpec spec;
  TimePoint start;
  TimePoint now;
  std::vector<RobotSlot> robots;
  std::vector<ObjectSlot> objects;

  Eigen::Vector2d position(std::size_t r) const {
    const auto& p = robots[r].base ? robots[r].base->pose() : Eigen::Vector3d(robots[r].spec->start * 1000.0);
    return {p.x() / 1000.0, p.y() / 1000.0};
  }
  Eigen::Vector3d pose(std::size_t r) const {
    if (!robots[r].base) return robots[r].spec->start;
    const auto& p = robots[r].base->pose();
    return {p.x() / 1000.0, p.y() / 1000.0, p.z()};
  }
  Eigen::Vector2d jaws(std::size_t r) const {
    const auto p = pose(r);
    return p.head<2>() + spec.gripper_offset_m * Eigen::Vector2d(std::cos(p.z()), std::sin(p.z()));
  }
  // Whether robot `self`'s disc at `p` would touch an obstacle (on the map or not) or another robot.
  bool collides(std::size_t self, const Eigen::Vector2d& p) const {
    const bool wall = std::any_of(spec.obstacles.begin(), spec.obstacles.end(), [&](const ObstacleSpec& o) {
      return inside(o.polygon, p) || distance_to_boundary(o.polygon, p) < spec.robot_radius_m;
    });
    if (wall) return true;
    for (std::size_t k = 0; k < robots.size(); ++k) {
      if (k != self && robots[k].base && (position(k) - p).norm() < 2.0 * spec.robot_radius_m) return true;
    }
    return false;
  }
  // The sonar ring against every obstacle and every other robot's disc, from the true pose.
  void sense_sonar(std::size_t i) {
    auto& r = robots[i];
    const Eigen::Vector3d p = pose(i);
    const double c = std::cos(p.z()), s = std::sin(p.z());
    for (int n = 0; n < 16; ++n) {
      const Transducer& t = kSonars[n];
      const Eigen::Vector2d at = p.head<2>() + Eigen::Vector2d{c * t.x - s * t.y, s * t.x + c * t.y};
      double best = std::numeric_limits<double>::infinity();
      for (double off : {-kSonarHalfBeam, 0.0, kSonarHalfBeam}) {
        const double a = p.z() + (t.heading_deg + off) * std::numbers::pi / 180.0;
        const Eigen::Vector2d dir{std::cos(a), std::sin(a)};
        for (const auto& o : spec.obstacles) best = std::min(best, ray_to_polygon(at, dir, o.polygon));
        for (std::size_t k = 0; k < robots.size(); ++k) {
          if (k != i && robots[k].base) best = std::min(best, ray_to_disc(at, dir, position(k), spec.robot_radius_m));
        }
      }
      const auto mm = best <= kSonarMaxRange ? static_cast<std::uint16_t>(std::lround(best * 1000.0)) : kNoEcho;
      r.base->set_sonar_range(n, mm);
    }
  }
  can_emulator::TraceScene trace_scene(std::size_t r) const {
    const auto p = position(r);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& o : objects) {
      if (o.spec->kind != ObjectKind::kIed || o.state == ObjectState::kDisposed) continue;
      best = std::min(best, (o.position - p).norm());
    }
    if (best >= spec.trace_reach_m) return {false, 0.0};
    return {true, 1.0 - 0.5 * best / spec.trace_reach_m};
  }
  void apply_knobs(RobotSlot& r) {
    if (r.base) {
      r.base->set_link_cut(r.killed || r.cut);
      r.base->set_stall(r.stalled, r.stalled);
      r.base->set_estop(r.killed);
    }
    if (r.trace) r.trace->set_silent(r.killed || r.trace_silenced);
    if (r.gripper) r.gripper->set_silent(r.killed || r.gripper_silenced);
    if (r.camera) r.camera->set_blackout(r.killed || r.blackout);
  }
  void step_base(std::size_t i, TimePoint t) {
    auto& r = robots[i];
    if (!r.base) return;
    const Eigen::Vector3d before = r.base->pose();
    r.base->step(t);
    const Eigen::Vector3d after = r.base->pose();
    const Eigen::Vector2d a(after.x() / 1000.0, after.y() / 1000.0);
    const Eigen::Vector2d b(before.x() / 1000.0, before.y() / 1000.0);
    if (a != b && collides(i, a) && !collides(i, b)) {
      r.base->set_pose({before.x(), before.y(), after.z()});
      r.blocked = true;
    } else if (a != b) {
      r.blocked = false;
    }
    sense_sonar(i);
  }
  void step_gripper(std::size_t i, TimePoint t) {
    auto& r = robots[i];
    if (!r.trace && !r.gripper) return;
    // Before the bus step: is an object between the jaws (so closing stops on it)?
    std::optional<std::size_t> between;
    if (r.gripper && !r.holding) {
      const auto j = jaws(i);
      double best = spec.grip_reach_m;
      for (std::size_t k = 0; k < objects.size(); ++k) {
        if (objects[k].state != ObjectState::kInPlace) continue;
        const double d = (objects[k].position - j).norm();
        if (d < best) best = d, between = k;
      }
      r.gripper->set_object(between ? std::optional<std::uint8_t>(kObjectWidthPct) : std::nullopt);
    }
    if (r.can_bus) {
      if (auto s = r.can_bus->step(t); !s) ++r.can_errors;
    } else {   // no client: the nodes live on, their frames go nowhere
      std::vector<can_frame> sink;
      if (r.trace) r.trace->tick(t, sink);
      if (r.gripper) r.gripper->tick(t, sink);
    }
    if (!r.gripper) return;
    const bool holding = r.gripper->status().state == can::GripperState::kHolding;
    if (!r.holding && holding && between) {
      r.holding = between;
      objects[*between].state = ObjectState::kCarried;
      objects[*between].carried_by = i;
    } else if (r.holding && !holding) {
      auto& o = objects[*r.holding];
      o.position = jaws(i);
      o.carried_by.reset();
      o.state = inside(spec.safe_zone, o.position) ? ObjectState::kDisposed : ObjectState::kInPlace;
      r.holding.reset();
      r.gripper->set_object(std::nullopt);
    }
    if (r.holding) objects[*r.holding].position = jaws(i);
  }
};

World::World(WorldSpec spec, TimePoint now) : impl_(std::make_unique<Impl>()) {
  impl_->spec = std::move(spec);
  impl_->start = impl_->now = now;
  auto& s = impl_->spec;
  const auto intrinsics = camera::CameraIntrinsics::from_hfov(s.camera.width, s.camera.height,
                                                             camera::deg_to_rad(s.camera.hfov_deg));
  CADRE_EXPECTS(intrinsics.has_value());   // the loader validated the camera block
  for (const auto& o : s.objects) impl_->objects.push_back({&o, o.position, ObjectState::kInPlace, std::nullopt});
  impl_->robots.resize(s.robots.size());
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    auto& r = impl_->robots[i];
    r.spec = &s.robots[i];
    if (r.spec->devices.base) {
      p3at_emulator::EmulatorConfig cfg;
      cfg.identity.name = r.spec->id;
      cfg.start_pose = {r.spec->start.x() * 1000.0, r.spec->start.y() * 1000.0, r.spec->start.z()};
      r.base = std::make_unique<p3at_emulator::P3atEmulator>(cfg, now);
    }
    if (r.spec->devices.trace_detector) {
      r.trace = std::make_unique<can_emulator::TraceDetectorEmulator>(
          can_emulator::TraceDetectorConfig{},
          [impl = impl_.get(), i](const can_emulator::SampleRequest&) { return impl->trace_scene(i); });
    }
    if (r.spec->devices.gripper) r.gripper = std::make_unique<can_emulator::GripperEmulator>(can_emulator::GripperConfig{});
    if (r.spec->devices.camera) {
      r.camera = std::make_unique<camera_sim::SimCamera>(
          camera_sim::CameraRenderer(*intrinsics, camera_sim::CameraMount{s.camera.mount_height_m}), 1000 * (i + 1));
    }
  }
}

World::~World() = default;

const WorldSpec& World::spec() const { return impl_->spec; }
std::size_t World::robot_count() const { return impl_->robots.size(); }

std::optional<std::size_t> World::find_robot(std::string_view id) const {
  for (std::size_t i = 0; i < impl_->robots.size(); ++i) {
    if (impl_->robots[i].spec->id == id) return i;
  }
  return std::nullopt;
}

void World::step(TimePoint now) {
  impl_->now = now;
  for (std::size_t i = 0; i < impl_->robots.size(); ++i) {
    impl_->step_base(i, now);
    impl_->step_gripper(i, now);
  }
}

void World::attach_base(std::size_t robot, arcos::UniqueFd fd) {
  CADRE_EXPECTS(robot < robot_count() && impl_->robots[robot].base);
  impl_->robots[robot].base->attach(std::move(fd), p3at_emulator::LinkKind::kNetwork);
}

TimePoint World::next_base_due() const {
  TimePoint due = TimePoint::max();
  for (const auto& r : impl_->robots) {
    if (r.base) due = std::min(due, r.base->next_due());
  }
  return due;
}

void World::attach_can(std::size_t robot, std::unique_ptr<can::FrameStream> stream) {
  CADRE_EXPECTS(robot < robot_count());
  auto& r = impl_->robots[robot];
  CADRE_EXPECTS(r.trace || r.gripper);
  r.can_bus.reset();
  r.can_stream = std::move(stream);
  r.can_bus = std::make_unique<can_emulator::EmulatedCanBus>(*r.can_stream);
  if (r.trace) r.can_bus->attach(*r.trace);
  if (r.gripper) r.can_bus->attach(*r.gripper);
}

void World::detach_can(std::size_t robot) {
  CADRE_EXPECTS(robot < robot_count());
  impl_->robots[robot].can_bus.reset();
  impl_->robots[robot].can_stream.reset();
}

bool World::base_attached(std::size_t robot) const {
  const auto& b = impl_->robots.at(robot).base;
  return b && b->attached();
}
bool World::can_attached(std::size_t robot) const { return impl_->robots.at(robot).can_bus != nullptr; }

Result<cv::Mat> World::render_camera(std::size_t robot) {
  CADRE_EXPECTS(robot < robot_count());
  auto& r = impl_->robots[robot];
  if (!r.camera) return fail(ErrorCode::kNotFound, "robot '{}' has no camera", r.spec->id);
  std::vector<camera_sim::WorldObject> seen;
  for (std::size_t k = 0; k < impl_->objects.size(); ++k) {
    const auto& o = impl_->objects[k];
    if (o.state == ObjectState::kDisposed || (o.carried_by && *o.carried_by == robot)) continue;
    camera_sim::WorldObject w;
    w.id = static_cast<int>(k);
    w.position = o.position;
    w.width_m = o.spec->width_m;
    w.height_m = o.spec->height_m;
    w.suspicious = o.spec->kind == ObjectKind::kIed;
    seen.push_back(w);
  }
  const auto p = impl_->pose(robot);
  r.camera->set_scene(camera_sim::Pose2D{p.head<2>(), p.z()}, std::move(seen));
  auto frame = r.camera->produce();
  if (!frame) return std::unexpected(frame.error());
  CADRE_EXPECTS(frame->has_value());   // a SimCamera never ends
  return std::move(**frame);
}

void World::set_camera_link(std::size_t robot, const CameraLinkInfo& info) { impl_->robots.at(robot).camera_link = info; }

void World::set_killed(std::size_t robot, bool on) {
  auto& r = impl_->robots.at(robot);
  if (on && !r.killed && r.base) r.base->end_session();   // powered off: the controller's session is gone
  r.killed = on;
  impl_->apply_knobs(impl_->robots[robot]);
}
void World::set_stalled(std::size_t robot, bool on) {
  impl_->robots.at(robot).stalled = on;
  impl_->apply_knobs(impl_->robots[robot]);
}
void World::set_silenced(std::size_t robot, PayloadDevice device, bool on) {
  auto& r = impl_->robots.at(robot);
  (device == PayloadDevice::kTraceDetector ? r.trace_silenced : r.gripper_silenced) = on;
  impl_->apply_knobs(r);
}
void World::set_blackout(std::size_t robot, bool on) {
  impl_->robots.at(robot).blackout = on;
  impl_->apply_knobs(impl_->robots[robot]);
}
void World::set_cut(std::size_t robot, bool on) {
  impl_->robots.at(robot).cut = on;
  impl_->apply_knobs(impl_->robots[robot]);
}

std::string World::command(std::string_view line) {
  const auto w = words(line);
  if (w.empty()) return "error empty command";
  const std::string_view verb = w[0];
  if (verb == "status") {
    if (w.size() != 1) return "error status takes no argument";
    return "ok status " + status_json();
  }
  struct Knob {
    std::string_view on, off;
  };
  static constexpr Knob kKnobs[] = {{"kill", "revive"},  {"stall", "unstall"},       {"silence", "unsilence"},
                                    {"blackout", "unblackout"}, {"cut", "uncut"}};
  const Knob* knob = nullptr;
  bool on = false;
  for (const auto& k : kKnobs) {
    if (verb == k.on || verb == k.off) knob = &k, on = verb == k.on;
  }
  if (knob == nullptr) {
    return fmt::format("error unknown command '{}' (expected kill, revive, stall, unstall, silence, unsilence, "
                       "blackout, unblackout, cut, uncut, status, quit)",
                       verb);
  }
  const bool payload = knob->on == "silence";
  if (w.size() != (payload ? 3u : 2u)) {
    return payload ? fmt::format("error usage: {} ROBOT trace|gripper", verb) : fmt::format("error usage: {} ROBOT", verb);
  }
  const auto robot = find_robot(w[1]);
  if (!robot) return fmt::format("error unknown robot '{}'", w[1]);
  auto& r = impl_->robots[*robot];
  if (knob->on == "kill") {
    set_killed(*robot, on);
  } else if (knob->on == "stall" || knob->on == "cut") {
    if (!r.base) return fmt::format("error robot '{}' has no base", w[1]);
    (knob->on == "stall" ? static_cast<void>(set_stalled(*robot, on)) : set_cut(*robot, on));
  } else if (knob->on == "blackout") {
    if (!r.camera) return fmt::format("error robot '{}' has no camera", w[1]);
    set_blackout(*robot, on);
  } else {
    if (w[2] != "trace" && w[2] != "gripper") return fmt::format("error unknown device '{}' (expected trace or gripper)", w[2]);
    const bool trace = w[2] == "trace";
    if (trace ? !r.trace : !r.gripper) return fmt::format("error robot '{}' has no {}", w[1], trace ? "trace detector" : "gripper");
    set_silenced(*robot, trace ? PayloadDevice::kTraceDetector : PayloadDevice::kGripper, on);
    return fmt::format("ok {} {} {}", verb, w[1], w[2]);
  }
  return fmt::format("ok {} {}", verb, w[1]);
}

Eigen::Vector3d World::true_pose(std::size_t robot) const { return impl_->pose(robot); }
bool World::blocked(std::size_t robot) const { return impl_->robots.at(robot).blocked; }

std::vector<ObjectView> World::objects() const {
  std::vector<ObjectView> out;
  for (const auto& o : impl_->objects) out.push_back({o.spec, o.position, o.state, o.carried_by});
  return out;
}

std::optional<ObjectView> World::object(std::string_view id) const {
  for (const auto& o : impl_->objects) {
    if (o.spec->id == id) return ObjectView{o.spec, o.position, o.state, o.carried_by};
  }
  return std::nullopt;
}

p3at_emulator::P3atEmulator* World::base(std::size_t robot) { return impl_->robots.at(robot).base.get(); }
can_emulator::TraceDetectorEmulator* World::trace_detector(std::size_t robot) { return impl_->robots.at(robot).trace.get(); }
can_emulator::GripperEmulator* World::gripper(std::size_t robot) { return impl_->robots.at(robot).gripper.get(); }

std::string World::status_json() const {
  using nlohmann::json;
  const auto round3 = [](double v) { return std::round(v * 1000.0) / 1000.0; };
  json j;
  j["t_ms"] = std::chrono::duration_cast<std::chrono::milliseconds>(impl_->now - impl_->start).count();
  j["world"] = impl_->spec.name;
  json robots = json::array();
  for (std::size_t i = 0; i < impl_->robots.size(); ++i) {
    const auto& r = impl_->robots[i];
    const auto p = impl_->pose(i);
    json jr{{"id", r.spec->id},
            {"x", round3(p.x())},
            {"y", round3(p.y())},
            {"theta", round3(p.z())},
            {"killed", r.killed},
            {"blocked", r.blocked}};
    if (r.base) {
      jr["base"] = {{"client", r.base->attached()}, {"open", r.base->is_open()},   {"motors", r.base->motors_enabled()},
                    {"v_mm_s", round3(r.base->commanded_v())},  {"w_rad_s", round3(r.base->commanded_w())},
                    {"stalled", r.stalled},                     {"cut", r.cut}};
    }
    if (r.trace) {
      jr["trace_detector"] = {{"client", r.can_bus != nullptr}, {"state", can::to_string(r.trace->state())},
                              {"silenced", r.trace_silenced},   {"samples", r.trace->samples()},
                              {"ied_within_reach", impl_->trace_scene(i).ied_within_reach}};
    }
    if (r.gripper) {
      const auto g = r.gripper->status();
      jr["gripper"] = {{"client", r.can_bus != nullptr},
                       {"state", can::to_string(r.gripper->state())},
                       {"silenced", r.gripper_silenced},
                       {"jaws", can::to_string(g.state)},
                       {"position_pct", g.position_pct},
                       {"holding", r.holding ? json(impl_->objects[*r.holding].spec->id) : json(nullptr)}};
    }
    if (r.camera) {
      jr["camera"] = {{"client", r.camera_link.connected}, {"blackout", r.blackout || r.killed},
                      {"frames_sent", r.camera_link.frames_sent}, {"frames_dropped", r.camera_link.frames_dropped}};
    }
    robots.push_back(std::move(jr));
  }
  j["robots"] = std::move(robots);
  json objects = json::array();
  for (const auto& o : impl_->objects) {
    objects.push_back({{"id", o.spec->id},
                       {"kind", to_string(o.spec->kind)},
                       {"x", round3(o.position.x())},
                       {"y", round3(o.position.y())},
                       {"state", to_string(o.state)},
                       {"carried_by", o.carried_by ? json(impl_->robots[*o.carried_by].spec->id) : json(nullptr)}});
  }
  j["objects"] = std::move(objects);
  return j.dump();
}

}  // namespace cadre::sim_world
