// The Execution Component's role behaviours (OBAA): what a role reads (Perception) and does
// (Actions), behind one interface that the Role Control Component steps.
//
//   std::unique_ptr<RoleBehaviour> b = make_behaviour(RoleId{"Patroller"}, robot_config);
//   if (auto ok = b->start(goal_params, now); !ok) ...          // goal_params: PatrolArea's
//   Actions a = b->step(now, perception);                      // repeatedly, at the role's rate
//   b->stop(now);                                              // assignment withdrawn
//
// A behaviour does no I/O and reads no clock: time comes in as `now`, the world as Perception;
// drivers and the DDS adapter translate. Events are raised without the goal they are raised
// from: the RCC adds its assignment's goal id. Lifecycle: start -> step* -> stop; step after an
// outcome other than kRunning is not called. Thread-safety: none (the RCC's thread).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cadre/bridge/avoidance.hpp"
#include "cadre/bridge/path_follower.hpp"
#include "cadre/common/error.hpp"
#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::bridge {

using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;
using Seconds = std::chrono::duration<double>;

[[nodiscard]] inline double seconds_between(TimePoint from, TimePoint to) {
  return std::chrono::duration_cast<Seconds>(to - from).count();
}

// One suspicious-object detection from the camera, relative to the camera.
struct Detection {
  double bearing_rad = 0.0;  // positive to the left of the optical axis
  double range_m = 0.0;      // ground distance from the camera
  double confidence = 0.0;   // [0, 1]
};

// One explosive-trace reading (from the CAN trace detector).
struct TraceSample {
  double concentration_ppb = 0.0;
  double confidence = 0.0;   // [0, 1]
  bool fault = false;        // the detector reports a fault, or is still warming up
  TimePoint stamp{};         // when it was received
};

enum class GripperPhase { kUnknown, kIdle, kOpening, kOpen, kClosing, kClosed, kHolding, kFault };

// Another agent as the agents topic shows it (for the area divider).
struct TeamMember {
  reorg::AgentId id;
  std::map<reorg::CapabilityId, double> possesses;
  // Where it is (its agent state's pose), when it publishes one: the patrollers do not report a
  // teammate, or what it carries, as a suspicious object.
  std::optional<Eigen::Vector2d> position;
};

// An object some agent has already reported (objects topic), for the patrollers' dedupe.
struct KnownObject {
  std::string id;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
};

struct Perception {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x, y (m), theta (rad), world frame
  std::vector<Detection> detections;               // from the latest camera frame
  // That frame's number (1, 2, ... per camera; 0: no frame yet) and the robot's pose when it was
  // captured (cadre-bridge: interpolated between the odometry samples around the frame's capture
  // time, pose_history.hpp): a role takes each frame once. Unset: `detections` are a new frame at
  // every step, seen from `pose`.
  std::optional<std::uint64_t> camera_frame;
  std::optional<Eigen::Vector3d> frame_pose;
  Eigen::Vector3d camera_mount = Eigen::Vector3d::Zero();  // camera x, y, yaw in the robot frame
  std::optional<TraceSample> trace;                // the latest reading
  GripperPhase gripper = GripperPhase::kUnknown;
  std::vector<TeamMember> team;
  std::vector<KnownObject> known_objects;
  // The base's sonar ring, bumpers and stall flags (fresh readings only): local avoidance.
  RangeSensing ranges;
  // Set by the RCC for each role: whether this role's motion command drives the base now.
  bool owns_base = true;
};

enum class GripperCommand { kOpen, kClose, kStop };

struct RaisedEvent {
  reorg::EventClassId cls;
  reorg::Params params;
};

// What a role tells the operator about an object (objects topic): "suspicious", "ied", "inert",
// "uncertain", "disposed".
struct ObjectNote {
  std::string object;
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  std::string status;
  double sigma_m = 0.0;   // the position's uncertainty (1 sigma along its major axis, m); 0: not estimated
};

enum class Outcome { kRunning, kAchieved, kFailed };

struct Actions {
  std::optional<VelocityCommand> velocity;   // none: this role does not want the base
  std::optional<GripperCommand> gripper;     // edge-triggered: sent once when given
  bool request_trace = false;                // take a trace sample now
  std::vector<RaisedEvent> events;
  std::vector<ObjectNote> notes;
  // True when the role has finished a unit of work (a coverage pass) and lets a role of the
  // same priority have the base (rcc: round-robin among equals).
  bool yield_base = false;
  Outcome outcome = Outcome::kRunning;
  std::string reason;                        // for kFailed (and logs)
  std::vector<std::string> log;              // navigation notes (replans, recoveries) for the bridge's log
};

class RoleBehaviour {
 public:
  virtual ~RoleBehaviour() = default;
  RoleBehaviour() = default;
  RoleBehaviour(const RoleBehaviour&) = delete;
  RoleBehaviour& operator=(const RoleBehaviour&) = delete;

  // The goal's parameters (checked: kInvalidInput names the missing or mistyped one).
  [[nodiscard]] virtual Result<void> start(const reorg::Params& goal_params, TimePoint now) = 0;
  [[nodiscard]] virtual Actions step(TimePoint now, const Perception& perception) = 0;
  virtual void stop(TimePoint now) = 0;
};

}  // namespace cadre::bridge
