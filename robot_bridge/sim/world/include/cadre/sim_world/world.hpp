// World: cadre-sim's 2-D world and its simulated devices, stepped with an injected clock. It owns,
// per robot, a P3atEmulator (its pose is the robot's TRUE pose), the CAN payload nodes
// (TraceDetectorEmulator, GripperEmulator) and a SimCamera; and the objects (IEDs, inert ones).
// It opens no socket: the links are handed in through seams, so a test drives it over a
// socketpair and SimServer (server.hpp) over TCP and Unix sockets.
//
//   World world(*load_world_file("config/worlds/ied-lab.yaml"), now);
//   world.attach_base(0, std::move(fd));              // an accepted TCP socket, a socketpair end
//   world.attach_can(0, can::adopt_frame_fd(fd, "x")); // the node end of a SOCK_SEQPACKET link
//   loop: world.step(now);                            // devices, physics, carrying, disposal
//         cv::Mat f = *world.render_camera(0);        // the robot's view now
//   world.command("kill patroller-1");               // fault knobs (also typed: set_killed ...)
//
// Rules (config/worlds/README.md): the trace detector reports an IED (not disposed) when the
// robot's true position is within trace_reach_m of it (strength 1 at the IED, 0.5 at the reach,
// always an alarm), else background; the sample position a client sends is ignored (the sensor is
// on the robot). An object whose centre is within grip_reach_m of the jaws (gripper_offset_m
// ahead of the robot) is between them: closing stops on it and the gripper holds it; while held
// it follows the jaws; opening releases it there, and released inside the safe zone it is
// disposed (no longer rendered, sensed or grippable). A robot whose disc (robot_radius_m) would
// enter an obstacle is held at its last free position (it may still turn): `blocked` in status.
// Cameras see every object neither disposed nor held by the robot itself.
// Fault knobs: kill (power off: the base's session ends, its link is cut and E-stopped, CAN nodes
// silent, camera black; revive undoes it: a base client must SYNC again and ENABLE the motors),
// stall (both motors), silence (one CAN node), blackout (camera), cut (the base link: nothing
// answered, the bytes sent meanwhile are lost). Knobs compose: revive leaves a separately set stall/silence/blackout/cut in place.
// Deterministic given the clock and the clients' bytes (camera noise seeded per robot).
// Thread-safety: one thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "cadre/arcos/transport.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/can_emulator/payload_nodes.hpp"
#include "cadre/common/error.hpp"
#include "cadre/p3at_emulator/emulator.hpp"
#include "cadre/sim_world/world_spec.hpp"

namespace cadre::sim_world {

using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;

enum class ObjectState { kInPlace, kCarried, kDisposed };
[[nodiscard]] std::string_view to_string(ObjectState state);

struct ObjectView {
  const ObjectSpec* spec = nullptr;
  Eigen::Vector2d position{0.0, 0.0};
  ObjectState state = ObjectState::kInPlace;
  std::optional<std::size_t> carried_by;   // robot index
};

enum class PayloadDevice { kTraceDetector, kGripper };

// What a server tells the world about a robot's camera client (shown in status).
struct CameraLinkInfo {
  bool connected = false;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_dropped = 0;
};

class World {
 public:
  World(WorldSpec spec, TimePoint now);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  void step(TimePoint now);

  [[nodiscard]] const WorldSpec& spec() const;
  [[nodiscard]] std::size_t robot_count() const;
  [[nodiscard]] std::optional<std::size_t> find_robot(std::string_view id) const;

  // Seams: the links. attach_* replace a previous link (a reconnect).
  // The base link is a network client, as on MobileSim (p3at_emulator::LinkKind::kNetwork): its
  // EOF, a new link replacing it or its CLOSE end the session and stop the motors.
  void attach_base(std::size_t robot, arcos::UniqueFd fd);   // precondition: the robot has a base
  // When step() must run next for the bases (the earliest SIP due); max() when none is open.
  [[nodiscard]] TimePoint next_base_due() const;
  // The node end of the robot's payload bus; precondition: it has a trace detector or a gripper.
  void attach_can(std::size_t robot, std::unique_ptr<can::FrameStream> stream);
  void detach_can(std::size_t robot);
  [[nodiscard]] bool base_attached(std::size_t robot) const;
  [[nodiscard]] bool can_attached(std::size_t robot) const;

  // The robot's camera frame now (BGR, the world's camera size); kNotFound when it has no camera.
  [[nodiscard]] Result<cv::Mat> render_camera(std::size_t robot);
  void set_camera_link(std::size_t robot, const CameraLinkInfo& info);

  // Fault knobs (precondition: robot < robot_count()).
  void set_killed(std::size_t robot, bool on);
  void set_stalled(std::size_t robot, bool on);
  void set_silenced(std::size_t robot, PayloadDevice device, bool on);
  void set_blackout(std::size_t robot, bool on);
  void set_cut(std::size_t robot, bool on);
  // One stdin command ("kill patroller-1", "silence defuser-1 gripper", "status", ...): the answer
  // line ("ok ..." or "error ..."), without newline. "quit" is the caller's (answered "error").
  [[nodiscard]] std::string command(std::string_view line);

  // Observation.
  [[nodiscard]] Eigen::Vector3d true_pose(std::size_t robot) const;   // m, m, rad
  [[nodiscard]] bool blocked(std::size_t robot) const;
  [[nodiscard]] std::vector<ObjectView> objects() const;
  [[nodiscard]] std::optional<ObjectView> object(std::string_view id) const;
  // One JSON line (no newline): time, every robot's true pose, devices and knobs, every object.
  [[nodiscard]] std::string status_json() const;

  // For tests and status: the emulators themselves (nullptr when the robot lacks the device).
  [[nodiscard]] p3at_emulator::P3atEmulator* base(std::size_t robot);
  [[nodiscard]] can_emulator::TraceDetectorEmulator* trace_detector(std::size_t robot);
  [[nodiscard]] can_emulator::GripperEmulator* gripper(std::size_t robot);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::sim_world
