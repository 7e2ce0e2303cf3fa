// A robot's configuration (config/robots/*.yaml, schema in config/robots/README.md): who it is,
// which devices it has, how its role behaviours are tuned, where its safe zone is.
//
//   auto cfg = load_robot_config("config/robots/patroller.yaml");            // shape only
//   auto cfg = load_robot_config("config/robots/patroller.yaml", &org);      // + names vs ied.yaml
//   if (!cfg) { fmt::print(stderr, "{}\n", cfg.error().message); return 2; }
//
// Errors are the house format, one line per problem (at most 20), 1-based:
//   "FILE:LINE:COL: error: WHAT, expected EXPECTED"
// (the reader of services/reorg/config, so unknown keys list the allowed ones and suggest the
// closest; numbers, booleans and ids follow config/README.md's rules). With an organization,
// agent types and role names are checked against it too. kIo when the file cannot be read.
// Never throws. Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/path_follower.hpp"
#include "cadre/common/error.hpp"
#include "cadre/reorg/ids.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::bridge {

// The role behaviours this library has, by the IED organization's role names.
inline constexpr std::string_view kPatroller = "Patroller";
inline constexpr std::string_view kMachineIdentifier = "MachineIdentifier";
inline constexpr std::string_view kDefuser = "Defuser";
inline constexpr std::string_view kAreaDivider = "AreaDivider";

// The IED organization's capabilities (config/organizations/ied.yaml), as the health model names them.
inline constexpr std::string_view kCommunication = "Communication";
inline constexpr std::string_view kMovement = "Movement";
inline constexpr std::string_view kSuspiciousObjectDetection = "SuspiciousObjectDetection";
inline constexpr std::string_view kExplosiveDeviceDetection = "ExplosiveDeviceDetection";
inline constexpr std::string_view kExplosiveDeviceDisposal = "ExplosiveDeviceDisposal";
inline constexpr std::string_view kAreaDivisionAlgorithm = "AreaDivisionAlgorithm";

struct BaseDevice {
  enum class Transport { kSerial, kTcp };
  Transport transport = Transport::kTcp;
  std::string serial_path;       // kSerial: /dev/ttyS0
  std::uint32_t baud = 9600;     // kSerial
  std::string host;              // kTcp
  std::uint16_t port = 8101;     // kTcp
};

struct CanDevice {
  std::string interface;                   // can0
  std::optional<std::uint8_t> trace_detector;  // CANopen node id, when the robot has one
  std::optional<std::uint8_t> gripper;
  // How long a payload node's heartbeats may lapse (beyond 3 missed 100 ms periods) before its
  // capability drops (can::PayloadNodeConfig::lapse_grace): a node really gone is lost after
  // 0.3 s + this. [0, 60] s.
  double heartbeat_grace_s = 2.0;
};

struct CameraDevice {
  std::string source;                               // /dev/video0, a video file, an image folder
  Eigen::Vector3d mount = Eigen::Vector3d::Zero();  // x, y (m) and yaw (rad) in the robot frame
};

struct Devices {
  std::optional<BaseDevice> base;
  std::optional<CanDevice> can;
  std::optional<CameraDevice> camera;
  [[nodiscard]] bool has_trace_detector() const { return can && can->trace_detector; }
  [[nodiscard]] bool has_gripper() const { return can && can->gripper; }
};

// How device health becomes possesses values (health.hpp).
struct HealthParams {
  double stall_factor = 0.3;         // Movement while a wheel is stalled
  double battery_low_v = 11.5;       // Movement falls linearly below this ...
  double battery_empty_v = 10.5;     // ... and is 0 at or below this
  double camera_min_score = 0.2;     // SuspiciousObjectDetection is 0 below this camera score
  double hysteresis = 0.1;           // a value is re-reported when it moved this much (or hit 0 / 1)
};

struct PatrollerParams {
  double rate_hz = 10.0;
  FollowerParams follower;
  double sweep_width = 2.0;          // m between coverage lines (twice the detector's useful half-width)
  double dedupe_radius = 1.5;        // m: detections closer than this to a known object are that object
  double min_confidence = 0.5;       // detections below are ignored
  double max_range = 8.0;            // m: detections farther are ignored
  bool only_in_area = true;          // report only objects inside the assigned area
  int confirm_frames = 5;            // a detection is reported once seen in confirm_hits of the
  int confirm_hits = 3;              //   last confirm_frames camera frames ...
  double confirm_gate = 0.5;         //   ... within this (m) of its track's mean (detection_confirm.hpp)
  double obstacle_margin = 0.5;      // m: detections on or this close to an obstacle of the map are not suspicious
  double teammate_margin = 1.0;      // m: detections this close to a teammate (or what it carries) are not objects
  bool repeat = true;                // patrol again after each pass (PatrolArea is never "achieved")
  // Coverage (geometry.hpp CoverageOptions): lines along the area's longer side, and the boundary
  // walk only where the lines leave some of the area uncovered.
  bool sweep_along_longer_side = true;
  bool boundary_walk = false;
};

struct IdentifierParams {
  double rate_hz = 5.0;
  FollowerParams follower;
  // m from the object where the sample is taken. With the arrival tolerance (0.25) and a report
  // 0.2-0.3 m off, 0.6 put the detector up to 1.1 m from the IED, past cadre-sim's 1 m trace reach
  // (the lab mission of 2026-12-17 18:16 called both IEDs inert): 0.45 is a P3-AT's half-length
  // (0.30) plus an object's half-size (0.15), as close as it can stand.
  double standoff = 0.45;
  int samples = 3;                   // readings averaged
  // An inert verdict needs background readings from this many sides of the object (the next one
  // opposite the last): a report off by a few decimetres can leave one side out of the
  // detector's reach, and an IED called inert is never disposed.
  int inert_sides = 2;
  double defuse_ppb = 400.0;         // mean concentration at or above (and confident): an IED -> defuse
  double inert_ppb = 50.0;           // mean concentration at or below (and confident): inert -> achieved
  double min_confidence = 0.6;       // mean confidence (0..1) needed for either decision
  double sample_timeout_s = 10.0;    // no readings for this long: uncertain
  double approach_timeout_s = 180.0; // base time (while this role has the base) to reach the object
};

struct DefuserParams {
  double rate_hz = 5.0;
  FollowerParams follower;
  double grip_distance = 0.35;       // m from the object's centre to the gripper pose
  double backoff_distance = 0.5;     // m reversed after releasing
  double backoff_speed = 0.15;       // m/s
  double gripper_timeout_s = 8.0;    // for each open / close
  int grip_attempts = 2;             // closes per approach
  // Approaches per goal: after grip_attempts missed closes the robot backs off backoff_distance
  // and drives to the object's latest known position again (the objects topic's, else the
  // goal's); after this many approaches the goal fails.
  int approaches = 3;
  double face_tolerance = 0.2;       // rad: at the grip point it turns to face the object to this
  double approach_timeout_s = 300.0;
};

struct AreaDividerParams {
  double rate_hz = 1.0;
  int areas = 0;                     // 0: one per capable patroller in the team
  double team_wait_s = 3.0;          // count the capable patrollers this long after the start (announcements settle); none: one area
  std::vector<std::string> patroller_requires{"Communication", "Movement", "SuspiciousObjectDetection"};
};

struct SafeZone {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 2.0;
};

struct RobotConfig {
  reorg::AgentId id;
  std::vector<reorg::AgentTypeId> agent_types;
  std::string description;
  Devices devices;
  // Capabilities that are software on this robot, with their constant value (AreaDivisionAlgorithm).
  std::map<reorg::CapabilityId, double> software;
  HealthParams health;
  // Present when the robot may play the role; values default as above.
  std::optional<PatrollerParams> patroller;
  std::optional<IdentifierParams> identifier;
  std::optional<DefuserParams> defuser;
  std::optional<AreaDividerParams> area_divider;
  std::optional<SafeZone> safe_zone;
  // How the moving roles drive: the known map (navigation.map, a world file, relative to this
  // file; loaded by load_robot_config), the footprint, avoidance and recovery (nav_map.hpp).
  NavigationParams navigation;
  std::string state_file;            // the outbox state; relative: under --state-dir; empty: "<id>.outbox.json" there
  std::string file;                  // where it was loaded from

  // The rate of a role this robot plays; nullopt for a role it has no behaviour for.
  [[nodiscard]] std::optional<double> rate_hz(const reorg::RoleId& role) const;
};

[[nodiscard]] Result<RobotConfig> parse_robot_config(std::string_view yaml_text, const std::string& file_name,
                                                     const reorg::Organization* org = nullptr);
[[nodiscard]] Result<RobotConfig> load_robot_config(const std::string& path,
                                                    const reorg::Organization* org = nullptr);

}  // namespace cadre::bridge
