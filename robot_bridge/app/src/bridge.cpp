#include "cadre/bridge_app/bridge.hpp"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cadre/arcos/base_driver.hpp"
#include "cadre/arcos/transport.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge_app/base_link.hpp"
#include "cadre/bridge/detection_confirm.hpp"
#include "cadre/bridge/health.hpp"
#include "cadre/bridge/outbox.hpp"
#include "cadre/bridge/pose_history.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/scaled_clock.hpp"
#include "cadre/bridge/role_control.hpp"
#include "cadre/bridge_dds/agent_link.hpp"
#include "cadre/camera/detector.hpp"
#include "cadre/camera/frame_source.hpp"
#include "cadre/camera/health.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/sim_client/sim_client.hpp"

namespace cadre::bridge_app {

namespace wire = ::cadre::reorg::wire;
using bridge::TimePoint;
using std::chrono::milliseconds;

namespace {

std::int64_t to_ms(TimePoint t) {
  return std::chrono::duration_cast<milliseconds>(t.time_since_epoch()).count();
}

bool starts_with(const std::string& s, std::string_view prefix) { return s.rfind(prefix, 0) == 0; }

bridge::GripperPhase phase_of(const can::GripperStatus& s) {
  switch (s.state) {
    case can::GripperState::kOpening: return bridge::GripperPhase::kOpening;
    case can::GripperState::kOpen: return bridge::GripperPhase::kOpen;
    case can::GripperState::kClosing: return bridge::GripperPhase::kClosing;
    case can::GripperState::kClosed: return bridge::GripperPhase::kClosed;
    case can::GripperState::kHolding: return bridge::GripperPhase::kHolding;
    case can::GripperState::kFault: return bridge::GripperPhase::kFault;
    case can::GripperState::kIdle: break;
  }
  return bridge::GripperPhase::kUnknown;
}

wire::ObjectClass class_of(const std::string& status) {
  if (status == "ied") return wire::ObjectClass::kIed;
  if (status == "inert") return wire::ObjectClass::kInert;
  return wire::ObjectClass::kSuspicious;  // suspicious, uncertain (pending), disposed (an IED gone)
}

// A frame source read on a thread of its own. cadre-sim's camera socket (and a V4L2 device) block
// in next() until the next frame: read on the loop's thread they held the loop for up to a frame
// period, so the pose the loop had read before the wait was up to 0.3 s older than the frame (the
// dispose world's IED was reported 1.15 m off). Here the thread waits, and stamps each read when
// it returns: for a live source that is when the frame arrived, its capture time to within the
// sender's encoding. One read at a time: the thread reads the next only once take() has the last
// (a video file is still read one frame per tick). The destructor waits for a next() in progress
// (at most the source's timeout, 1 s for cadre-sim).
class CameraReader {
 public:
  struct Read {
    Result<std::optional<camera::Frame>> frame;
    TimePoint stamp;
  };
  explicit CameraReader(std::unique_ptr<camera::FrameSource> source)
      : source_(std::move(source)), thread_([this] { run(); }) {}
  ~CameraReader() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  CameraReader(const CameraReader&) = delete;
  CameraReader& operator=(const CameraReader&) = delete;

  // The read the thread has finished, if any; it then starts the next.
  [[nodiscard]] std::optional<Read> take() {
    std::optional<Read> out;
    {
      std::lock_guard lock(mutex_);
      out.swap(slot_);
    }
    if (out) wake_.notify_all();
    return out;
  }

 private:
  void run() {
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [this] { return stop_ || !slot_; });
        if (stop_) return;
      }
      auto frame = source_->next();
      const TimePoint stamp = bridge::Clock::now();
      std::lock_guard lock(mutex_);
      slot_.emplace(Read{std::move(frame), stamp});
    }
  }

  std::unique_ptr<camera::FrameSource> source_;   // only the thread touches it after construction
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Read> slot_;
  bool stop_ = false;
  std::thread thread_;   // last: started once the members above exist
};

// How long a frame waits for the odometry sample after its capture before it is placed from the
// newest pose there is (a base that stopped sending SIPs).
constexpr std::chrono::milliseconds kFramePoseWait{500};

}  // namespace

struct Bridge::Impl {
  BridgeOptions options;
  bridge::RobotConfig config;
  std::unique_ptr<bridge_dds::AgentLink> link;
  std::optional<arcos::BaseDriver> base;
  std::optional<BaseLink> base_link;
  std::unique_ptr<can::FrameStream> can_stream;
  std::optional<can::PayloadBus> bus;
  std::unique_ptr<CameraReader> camera_source;
  std::optional<camera::SuspiciousObjectDetector> detector;
  camera::CameraHealth camera_health;
  std::optional<bridge::HealthModel> health;
  std::optional<bridge::RoleControl> rcc;
  std::unique_ptr<bridge::FileStateStore> store;
  std::optional<bridge::Outbox> outbox;
  // The world's time (--time-scale): what the roles, their navigation and the trace readings' ages see.
  bridge::ScaledClock clock;

  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  // The odometry's world poses by the time their SIP was read (one sample per new SIP).
  bridge::PoseHistory poses;
  std::uint64_t sips_seen = 0;
  // A frame's detections and capture time, waiting for the odometry sample after it.
  struct PendingFrame {
    std::vector<bridge::Detection> detections;
    TimePoint captured;
  };
  std::optional<PendingFrame> pending_frame;
  // The latest placed frame's detections, its number (from 1; 0: none yet) and the pose at its capture.
  std::vector<bridge::Detection> detections;
  std::uint64_t camera_frame = 0;
  Eigen::Vector3d frame_pose = Eigen::Vector3d::Zero();
  std::optional<bridge::TraceSample> trace;
  bridge::GripperPhase gripper = bridge::GripperPhase::kUnknown;
  std::map<std::uint64_t, bridge_dds::HeldGoal> held;
  bridge_dds::LinkUpdate last_update;
  std::map<std::string, double> possesses;
  bool can_started = false;

  void log(const std::string& line) const { options.log(line); }

  Result<void> open_devices(TimePoint now);
  void reopen_payloads(TimePoint now);
  // Logs a device problem once, not at every retry.
  void complain(std::string& last, const std::string& line) const {
    if (line != last) log(line);
    last = line;
  }
  std::string last_can_error, last_camera_error;
  static constexpr std::chrono::seconds kReopenEvery{2};
  TimePoint next_reopen{};
  Eigen::Vector3d world_pose() const;
  void read_camera(TimePoint now);
  void place_frame(TimePoint now, bool force);
  void read_bus(TimePoint now, TimePoint sim);   // sim: the trace readings' stamps (the roles' time)
  bridge::HealthReadings readings(TimePoint now) const;
  Result<void> act(const bridge::TickOutput& out, TimePoint now);
  void renew(std::uint64_t above);
  Result<void> step(TimePoint now);
};

Result<void> Bridge::Impl::open_devices(TimePoint now) {
  const auto& d = config.devices;
  if (d.base) {
    std::string spec = options.base.value_or(
        d.base->transport == bridge::BaseDevice::Transport::kTcp ? fmt::format("{}:{}", d.base->host, d.base->port)
                                                                 : d.base->serial_path);
    const int baud = static_cast<int>(d.base->baud);
    base.emplace(arcos::DriverConfig{}, [spec, baud]() { return arcos::open_transport(spec, baud); });
    base_link.emplace(start);
    if (auto ok = base->connect(now); !ok) log(fmt::format("base {}: {} (retrying)", spec, ok.error().message));
  }
  if (d.camera) {
    auto det = camera::SuspiciousObjectDetector::create(camera::CameraIntrinsics{});
    if (!det) return fail(det.error().code, "detector: {}", det.error().message);
    detector.emplace(std::move(*det));
  }
  reopen_payloads(now);
  return {};
}

// CAN and camera: opened now, and again every kReopenEvery while they cannot be (the simulator
// may start later, a USB camera may be replugged); meanwhile their capabilities are 0.
void Bridge::Impl::reopen_payloads(TimePoint now) {
  if (now < next_reopen) return;
  next_reopen = now + kReopenEvery;
  const auto& d = config.devices;
  if (d.can && !bus && options.can != "none") {
    const std::string spec = options.can.value_or(d.can->interface);
    auto stream = starts_with(spec, "sim:") ? sim_client::connect_sim_can(spec.substr(4))
                                            : can::open_can_raw({.interface = spec});
    if (!stream) {
      complain(last_can_error, fmt::format("CAN {}: {} (retrying every {} s)", spec, stream.error().message,
                                           kReopenEvery.count()));
    } else {
      last_can_error.clear();
      can_stream = std::move(*stream);
      can::PayloadBusConfig bc;
      // A heartbeat lapse shorter than the grace (a starved moment under load) keeps the capability.
      const auto grace = std::chrono::milliseconds{std::llround(d.can->heartbeat_grace_s * 1000.0)};
      if (d.can->trace_detector) {
        bc.nodes.push_back(can::PayloadNodeConfig{.kind = can::PayloadKind::kTraceDetector,
                                                  .id = can::NodeId{*d.can->trace_detector},
                                                  .lapse_grace = grace});
      }
      if (d.can->gripper) {
        bc.nodes.push_back(can::PayloadNodeConfig{
            .kind = can::PayloadKind::kGripper, .id = can::NodeId{*d.can->gripper}, .lapse_grace = grace});
      }
      auto b = can::PayloadBus::create(*can_stream, std::move(bc));
      if (!b) {
        log(fmt::format("CAN {}: {}", spec, b.error().message));
        can_stream.reset();
      } else {
        bus.emplace(std::move(*b));
        can_started = false;
        log(fmt::format("CAN {}: open", spec));
      }
    }
  }
  if (d.camera && !camera_source && options.camera != "none") {
    const std::string spec = options.camera.value_or(d.camera->source);
    Result<std::unique_ptr<camera::FrameSource>> src =
        starts_with(spec, "sim:")     ? sim_client::connect_sim_camera(spec.substr(4))
        : starts_with(spec, "/dev/") ? camera::open_v4l2(spec)
                                      : camera::open_video_file(spec);
    if (!src) {
      complain(last_camera_error, fmt::format("camera {}: {} (retrying every {} s)", spec, src.error().message,
                                              kReopenEvery.count()));
    } else {
      last_camera_error.clear();
      camera_source = std::make_unique<CameraReader>(std::move(*src));
      log(fmt::format("camera {}: open", spec));
    }
  }
}

Eigen::Vector3d Bridge::Impl::world_pose() const {
  if (!base) return start;
  return base_link->world_pose(base->state());
}

void Bridge::Impl::read_camera(TimePoint now) {
  if (!camera_source) return;
  auto read = camera_source->take();
  if (!read) return;  // the reader is still waiting for the source
  const auto stamp = std::chrono::duration_cast<std::chrono::nanoseconds>(read->stamp.time_since_epoch());
  if (!read->frame) {
    camera_health.observe_error(stamp);
    return;
  }
  if (!read->frame->has_value()) return;  // none ready (a file's end)
  camera::Frame f = std::move(**read->frame);
  f.stamp = stamp;
  camera_health.observe(f);
  auto found = detector->detect(f.image);
  if (!found) return;  // not a frame the roles see (neither a sighting nor a miss)
  if (pending_frame) place_frame(now, true);  // a camera faster than the SIPs: the older goes now
  PendingFrame p{{}, read->stamp};
  for (const auto& d : *found) p.detections.push_back({d.bearing_rad, d.range_m, d.confidence});
  pending_frame = std::move(p);
}

// The pending frame gets the pose at its capture time, interpolated between the SIPs around it,
// once the SIP after it has been read (at most a SIP period later); without a base, the start
// pose; past kFramePoseWait (or forced), the newest pose there is.
void Bridge::Impl::place_frame(TimePoint now, bool force) {
  if (!pending_frame) return;
  std::optional<Eigen::Vector3d> pose;
  if (!base) {
    pose = world_pose();
  } else if (auto p = poses.at(pending_frame->captured)) {
    pose = *p;
  } else if (force || now - pending_frame->captured > kFramePoseWait) {
    pose = world_pose();
  }
  if (!pose) return;
  detections = std::move(pending_frame->detections);
  pending_frame.reset();
  ++camera_frame;
  frame_pose = *pose;
}

void Bridge::Impl::read_bus(TimePoint now, TimePoint sim) {
  if (!bus) return;
  if (!can_started) {
    if (auto ok = bus->start(now); ok) can_started = true;
  }
  can::BusUpdate u = bus->step(now);
  for (const auto& t : u.traces) {
    trace = bridge::TraceSample{static_cast<double>(t.concentration_ppb), t.confidence_pct / 100.0, t.fault(), sim};
  }
  if (!u.gripper.empty()) gripper = phase_of(u.gripper.back());
  for (const auto& c : u.capability_changes) log(fmt::format("payload: {} = {} ({})", c.capability, c.value, c.reason));
  if (u.stream_error) {
    log(fmt::format("payload bus: {} (reopening)", u.stream_error->message));
    bus.reset();
    can_stream.reset();
  }
}

bridge::HealthReadings Bridge::Impl::readings(TimePoint now) const {
  bridge::HealthReadings h;
  if (base) {
    const auto& s = base->state();
    h.base = bridge::BaseHealth{s.connected, s.left_stalled, s.right_stalled, s.estop, s.battery_v};
  }
  if (camera_source) {
    h.camera_score = camera_health.report(std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()))
                         .score;
  }
  if (bus) {
    for (const auto& n : bus->health(now)) {
      auto& r = n.kind == can::PayloadKind::kTraceDetector ? h.trace_detector : h.gripper;
      r.alive = n.alive;
      r.fault = n.fault;
    }
  }
  return h;
}

Result<void> Bridge::Impl::act(const bridge::TickOutput& out, TimePoint now) {
  if (base) {
    if (out.velocity) {
      base->set_velocity(out.velocity->v, out.velocity->w, now);
    } else {
      base->clear_command(now);
    }
  }
  if (bus && out.gripper) {
    const auto kind = *out.gripper == bridge::GripperCommand::kOpen    ? can::GripperCommandKind::kOpen
                      : *out.gripper == bridge::GripperCommand::kClose ? can::GripperCommandKind::kClose
                                                                        : can::GripperCommandKind::kStop;
    if (auto ok = bus->command_gripper(kind, 60, now); !ok) log(fmt::format("gripper: {}", ok.error().message));
  }
  if (bus && out.request_trace) {
    if (auto ok = bus->request_sample(now); !ok) log(fmt::format("trace: {}", ok.error().message));
  }
  for (const auto& e : out.events) {
    auto seq = outbox->enqueue(reorg::AppEvent{e.event.cls, e.event.params, e.goal}, now);
    if (!seq) return fail(seq.error().code, "outbox: {}", seq.error().message);
    log(fmt::format("event {} {} on goal {}", *seq, e.event.cls.value(), e.goal.value));
  }
  for (const auto& a : out.achieved) {
    auto seq = outbox->enqueue(reorg::GoalAchieved{a.goal}, now);
    if (!seq) return fail(seq.error().code, "outbox: {}", seq.error().message);
    log(fmt::format("achieved goal {} ({})", a.goal.value, a.reason));
  }
  for (const auto& f : out.failed) {
    auto seq = outbox->enqueue(reorg::GoalFailed{f.goal}, now);
    if (!seq) return fail(seq.error().code, "outbox: {}", seq.error().message);
    log(fmt::format("failed goal {} ({})", f.goal.value, f.reason));
  }
  for (const auto& n : out.notes) {
    wire::ObjectReportMessage m{wire::ObjectId{n.note.object},
                                reorg::Point{n.note.position.x(), n.note.position.y()},
                                class_of(n.note.status), 1.0, config.id, n.note.status == "uncertain"};
    if (auto ok = link->report(m, n.note.sigma_m); !ok) log(fmt::format("object report: {}", ok.error().message));
  }
  for (const bridge::Outgoing& o : outbox->due(now)) {
    wire::EventBody body = std::visit([](const auto& b) -> wire::EventBody { return b; }, o.body);
    wire::EventMessage m{wire::SenderId{o.sender}, o.seq, std::move(body), o.incarnation};
    if (auto ok = link->send(m); !ok) return ok;
  }
  return {};
}

// The service refused the outbox's incarnation (it forgot this sender, or knows a newer
// incarnation of it): the pending events were not applied; they go again under a new
// incarnation, renumbered from 1, persisted before the next due() hands them out.
void Bridge::Impl::renew(std::uint64_t above) {
  const std::uint64_t old = outbox->incarnation();
  auto r = outbox->acknowledge({old, 0, above});
  if (!r) {
    log(fmt::format("outbox: the service refused incarnation {}; a new one cannot be written: {} (retried at the "
                    "next refusal)",
                    old, r.error().message));
    return;
  }
  if (!r->renewal) return;
  log(fmt::format("outbox: the service refused incarnation {} (start above {}): now incarnation {}, {} pending "
                  "events renumbered from 1",
                  r->renewal->from, r->renewal->above, r->renewal->to, r->renewal->renumbered));
  if (auto ok = link->set_incarnation(r->renewal->to); !ok) log(fmt::format("events: {}", ok.error().message));
}

// `now` is real time (devices, DDS, the outbox); the roles get the world's time, clock.at(now).
Result<void> Bridge::Impl::step(TimePoint now) {
  const TimePoint sim = clock.at(now);
  if (base) {
    base->step(now);
    for (const auto& line : base_link->update(base->state(), base->connection(), base->take_events())) log(line);
    if (base->state().sips != sips_seen) {  // a new SIP: its pose, stamped when it was read
      sips_seen = base->state().sips;
      (void)poses.record(now, world_pose());
    }
  }
  reopen_payloads(now);
  read_bus(now, sim);
  read_camera(now);
  place_frame(now, false);
  auto u = link->poll(to_ms(now));
  if (!u) return std::unexpected(u.error());
  for (const auto& e : u->errors) log(e);
  for (const auto& [seq, reason] : u->rejected) log(fmt::format("event {} rejected: {}", seq, reason));
  if (u->acked) {
    if (auto ok = outbox->acknowledge({u->incarnation, *u->acked, 0}); !ok) {
      log(fmt::format("outbox: {}", ok.error().message));
    }
    if (auto ok = link->forget_through(*u->acked); !ok) log(fmt::format("events: {}", ok.error().message));
  }
  if (u->renew_above) renew(*u->renew_above);
  if (u->held != held) {
    std::vector<bridge::RoleAssignment> as;
    for (const auto& [g, h] : u->held) {
      as.push_back({reorg::GoalId{g}, reorg::RoleId{h.role}, reorg::GoalClassId{h.goal_class}, h.params});
    }
    auto changes = rcc->set_assignments(as, sim);
    for (const auto& g : changes.started) log(fmt::format("started goal {} ({})", g.value, u->held.at(g.value).role));
    for (const auto& g : changes.stopped) log(fmt::format("stopped goal {}", g.value));
    for (const auto& [g, why] : changes.rejected) log(fmt::format("cannot pursue goal {}: {}", g.value, why));
    held = u->held;
  }
  bridge::Perception p;
  p.pose = world_pose();
  // The sonar's age limit is the world's seconds; the readings are stamped in real time.
  if (base) {
    p.ranges = BaseLink::sensing(base->state(), now, clock.real_seconds(config.navigation.avoid.sonar_max_age_s));
  }
  p.detections = detections;
  p.camera_frame = camera_frame;
  p.frame_pose = frame_pose;
  if (config.devices.camera) p.camera_mount = config.devices.camera->mount;
  p.trace = trace;
  p.gripper = gripper;
  for (const auto& [id, m] : u->team) {
    std::optional<Eigen::Vector2d> at;   // where the others are (not itself: its camera does not see it)
    if (m.agent.id != config.id) at = Eigen::Vector2d{m.pose.x, m.pose.y};
    p.team.push_back({m.agent.id, m.agent.possesses, at});
  }
  for (const auto& [id, o] : u->objects) {
    p.known_objects.push_back({id, Eigen::Vector2d{o.position.x, o.position.y}});
  }
  const bridge::TickOutput out = rcc->tick(sim, p);
  for (const auto& [goal, line] : out.log) log(fmt::format("goal {}: {}", goal.value, line));
  if (auto ok = act(out, now); !ok) return ok;

  if (auto changed = health->update(readings(now))) {
    possesses.clear();
    std::string text;
    for (const auto& [c, v] : *changed) {
      possesses[c.value()] = v;
      text += fmt::format(" {}={:.2f}", c.value(), v);
    }
    log("possesses" + text);
  }
  std::uint32_t status = wire::agent_status::kReady;
  if (base && base->state().estop) status |= wire::agent_status::kEstop;
  if (out.velocity && (out.velocity->v != 0.0 || out.velocity->w != 0.0)) status |= wire::agent_status::kMoving;
  const Eigen::Vector3d pose = world_pose();
  return link->set_state(possesses, wire::Pose{pose.x(), pose.y(), pose.z()}, status, to_ms(now));
}

Bridge::Bridge(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Bridge::~Bridge() {
  if (impl_ && impl_->base) impl_->base->disconnect();
}

Result<std::unique_ptr<Bridge>> Bridge::create(BridgeOptions options) {
  if (!options.log) {
    options.log = [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
      std::fflush(stderr);
    };
  }
  if (options.tick_ms < 1 || options.tick_ms > 1000) {
    return fail(ErrorCode::kInvalidInput, "tick: {} ms is outside 1..1000", options.tick_ms);
  }
  auto org = reorg::config::load_organization(options.org);
  if (!org) return std::unexpected(org.error());
  auto config = bridge::load_robot_config(options.robot_config, &*org);
  if (!config) return std::unexpected(config.error());
  auto impl = std::make_unique<Impl>();
  impl->options = std::move(options);
  impl->config = std::move(*config);
  BridgeOptions& o = impl->options;
  const std::string config_id = impl->config.id.value();
  if (!o.agent_id.empty()) impl->config.id = reorg::AgentId{o.agent_id};
  const std::string id = impl->config.id.value();
  impl->start = {o.start_x, o.start_y, o.start_theta};
  auto clock = bridge::ScaledClock::make(o.time_scale, bridge::Clock::now());
  if (!clock) return fail(clock.error().code, "{} (--time-scale)", clock.error().message);
  impl->clock = *clock;
  if (o.map) {
    auto& nav = impl->config.navigation;
    if (*o.map == "none") {
      nav.map.reset();
      nav.map_file.clear();
    } else {
      auto map = bridge::load_nav_map(*o.map);
      if (!map) return fail(map.error().code, "{} (--map)", map.error().message);
      nav.map_file = map->file;
      nav.map = std::make_shared<const bridge::NavMap>(std::move(*map));
    }
  }

  // The outbox first: a state dir that cannot be used stops the bridge before it joins the team.
  // The config's state_file is its robot's: a bridge that runs the config under another --id
  // (one patroller.yaml for three patrollers) gets <id>.outbox.json instead of sharing it.
  const bool own_config = o.agent_id.empty() || o.agent_id == config_id;
  const std::string state_file =
      bridge::state_path(o.state_dir, !o.state_file.empty()                           ? o.state_file
                                      : own_config && !impl->config.state_file.empty() ? impl->config.state_file
                                                                                       : id + ".outbox.json");
  std::string folder = std::filesystem::path{state_file}.parent_path().string();
  if (auto ok = bridge::prepare_state_dir(folder.empty() ? "." : folder); !ok) {
    return fail(ok.error().code, "{} (--state-dir)", ok.error().message);
  }
  impl->store = std::make_unique<bridge::FileStateStore>(state_file);
  if (auto ok = impl->store->lock(); !ok) return std::unexpected(ok.error());
  auto box = bridge::Outbox::open(bridge_dds::AgentLink::source_for(id), *impl->store);
  if (!box) return fail(box.error().code, "outbox {}: {}", state_file, box.error().message);
  impl->outbox.emplace(std::move(*box));
  if (impl->outbox->upgraded()) {
    impl->log(fmt::format("outbox {}: a version 1 state (before incarnations), upgraded: incarnation {}, {} "
                          "pending events renumbered from 1",
                          state_file, impl->outbox->incarnation(), impl->outbox->pending()));
  }

  std::vector<std::string> types;
  for (const auto& t : impl->config.agent_types) types.push_back(t.value());
  auto link = bridge_dds::AgentLink::create({id, types, o.lease_ms, o.domain_id, impl->outbox->incarnation()});
  if (!link) return std::unexpected(link.error());
  impl->link = std::move(*link);

  impl->health.emplace(impl->config);
  // Object ids unique to this run of this robot: "<id>.<start time, UTC ms>-<n>", one counter for
  // all its role instances (the steady clock's ms restart with the machine: not unique).
  const auto t0 = std::chrono::duration_cast<milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  impl->rcc.emplace(bridge::RoleControl::from_config(impl->config, bridge::ObjectIds::run_prefix(id, t0)));
  if (auto ok = impl->open_devices(bridge::Clock::now()); !ok) return std::unexpected(ok.error());
  impl->log(fmt::format("bridge {} ({}) up: base {}, CAN {}, camera {}; outbox {} (incarnation {}, next seq {})",
                        id, fmt::join(types, ","), impl->base ? "yes" : "no", impl->bus ? "yes" : "no",
                        impl->camera_source ? "yes" : "no", state_file, impl->outbox->incarnation(),
                        impl->outbox->next_seq()));
  const auto& nav = impl->config.navigation;
  if (impl->clock.scale() != 1.0) {
    impl->log(fmt::format("time scale {:g}: the roles' rates and timers in simulated time ({:g} s per real second)",
                          impl->clock.scale(), impl->clock.scale()));
  }
  if (nav.map) {
    impl->log(fmt::format("map {} ({}): {} obstacles on the map, {} not; footprint inflated by {:.2f} m", nav.map->name,
                          nav.map_file, nav.map->obstacles.size(), nav.map->unknown_obstacles, nav.inflation()));
  } else {
    impl->log("no map: straight-line driving; sonar avoidance and recovery only");
  }
  return std::unique_ptr<Bridge>{new Bridge{std::move(impl)}};
}

Result<void> Bridge::tick() { return impl_->step(bridge::Clock::now()); }

Result<void> Bridge::run(const std::atomic<bool>& stop, const std::function<void()>& on_tick) {
  const milliseconds period{impl_->options.tick_ms};
  auto next = bridge::Clock::now();
  while (!stop.load()) {
    if (auto ok = tick(); !ok) return ok;
    if (on_tick) on_tick();
    next += period;
    const auto now = bridge::Clock::now();
    if (next < now) next = now;  // late: no catch-up burst
    std::this_thread::sleep_until(next);
  }
  return {};
}

}  // namespace cadre::bridge_app
