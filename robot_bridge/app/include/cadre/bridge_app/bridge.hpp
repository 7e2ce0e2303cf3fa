// Bridge: one robot's Execution Component (OBAA) as a process: the drivers (P3-AT base over
// ARCOS, CAN payload bus, camera + detector), the health model, the Role Control Component with
// the IED role behaviours, the outbox, and the robot's presence on DDS (AgentLink).
//
//   BridgeOptions o{.robot_config = "config/robots/patroller.yaml", .org = "config/organizations/ied.yaml"};
//   o.agent_id = "patroller-1"; o.base = "127.0.0.1:8101"; o.camera = "sim:/tmp/cadre-sim/patroller-1.camera";
//   o.state_dir = "/var/lib/cadre";                   // the outbox lives here (the default)
//   auto bridge = Bridge::create(o);                  // bad config or state dir: an error, nothing started
//   (*bridge)->run(stop);                             // until `stop`; SIGTERM sets it
//
// One loop, every tick_ms (default 20 ms): step the base driver (pose from odometry, offset by the
// start pose and re-anchored after a reconnect, base_link.hpp; the link's events, handshake,
// subtype and CONFIG logged; sonar, bumpers and stall flags to the roles' navigation; the world
// pose of each new SIP recorded with the time it was read, PoseHistory), the payload bus (trace
// readings, gripper state, node health), take the camera frame the camera thread has read, if
// any (stamped when it arrived; detector -> detections; health score), and place the pending
// frame from the pose interpolated at its stamp once the SIP after it is in; poll the link (assignments of the
// newest epoch, acks, the team, known objects); hand changed assignments to the RCC; tick the RCC
// with the perception; send its velocity (or stop: no role drives), gripper and trace commands;
// enqueue its events and outcomes in the outbox (persisted before they are sent) and send what is
// due; report object notes; re-announce possesses when the health model says they moved.
// Device sources: base "HOST:PORT" (TCP, MobileSim / cadre-sim) or a serial device path; CAN
// "sim:PATH" (cadre-sim's seqpacket socket) or an interface name (SocketCAN); camera "sim:PATH"
// (cadre-sim's frame socket), "/dev/videoN" or a video file; "none" leaves a device out (its
// capability is then 0). Command-line values override the robot config's devices. A CAN bus or
// camera that cannot be opened is retried every 2 s (logged once); the base driver reconnects
// by itself.
// Time: with time_scale S (the world runs S times faster than real time, cadre-sim --time-scale S)
// the roles get simulated time (bridge::ScaledClock): the RCC's role periods (rate_hz), the
// navigation's recovery timers (stall, blocked, no progress, back-off, replan period, sensed-point
// decay), the roles' timeouts (approach, sampling, gripper, team wait), the trace readings' ages and
// the sonar readings' maximum age all hold in the world's seconds. Real time: the loop period
// (tick_ms: one tick is S x tick_ms simulated; keep that below the fastest role's period), DDS
// (liveliness lease, polling), the outbox's resends, the ARCOS link (keep-alive, handshake,
// reconnect), the CAN nodes' heartbeats, the device reopen period, the frame-to-pose wait and the
// camera health's freshness (a device liveness watch like the link's keep-alive: the simulator
// lowers its camera rate to keep within its frame budget, sim11 1.85 Hz simulated at 3x, which in
// simulated time would look stale between frames).
// State: the outbox (incarnation, sequence numbers, unacknowledged events; cadre/bridge/outbox.hpp)
// is the file state_file, else the robot config's state_file (unless agent_id overrides the
// config's id: that file is the config's robot's), else "<id>.outbox.json", each taken under
// state_dir when relative. Its folder is created if missing and must be writable
// (else create() fails, kIo), and the file is locked for the process's life (a second bridge of
// the same id on it: kConflict). When the service refuses the outbox's incarnation, the outbox
// starts a new one (logged) and the link follows it.
// Threads: the loop's, and one that reads the camera (a source blocks until its next frame: on
// the loop's thread it held the loop, and the pose read before the wait was older than the frame);
// it hands over one read at a time and is joined on destruction (waiting for a read in progress,
// at most the source's timeout, 1 s for cadre-sim). Thread-safety: create(), run() and tick()
// from one thread.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "cadre/common/error.hpp"

namespace cadre::bridge_app {

struct BridgeOptions {
  std::string robot_config;           // config/robots/*.yaml
  std::string org;                    // the organization (names are checked against it)
  std::string agent_id;               // overrides the config's id when set
  std::optional<std::string> base;    // device overrides (see above)
  std::optional<std::string> can;
  std::optional<std::string> camera;
  double start_x = 0.0, start_y = 0.0, start_theta = 0.0;  // where odometry's origin is in the world
  std::optional<std::string> map;     // the known map (a world file) instead of the robot config's; "none": no map
  std::string state_dir = "/var/lib/cadre";  // bridge::kDefaultStateDir: survives a reboot
  std::string state_file;             // outbox state; default: see above (relative: under state_dir)
  std::uint32_t domain_id = 0;
  std::int64_t lease_ms = 500;
  std::int64_t tick_ms = 20;          // the loop period, real time
  // Simulated seconds per real second (cadre-sim --time-scale; 1: a real robot). The roles and their
  // navigation run in the world's time (see "Time" above); create() refuses a scale that is not > 0.
  double time_scale = 1.0;
  std::function<void(const std::string&)> log;  // one line; default stderr
};

class Bridge {
 public:
  [[nodiscard]] static Result<std::unique_ptr<Bridge>> create(BridgeOptions options);
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;
  // Loops until `stop`; fails only when DDS fails (device trouble lowers possesses instead).
  [[nodiscard]] Result<void> run(const std::atomic<bool>& stop, const std::function<void()>& on_tick = {});
  [[nodiscard]] Result<void> tick();

  struct Impl;

 private:
  explicit Bridge(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::bridge_app
