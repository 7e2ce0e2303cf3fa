// WorldSpec: a cadre-sim world file (config/worlds/*.yaml) parsed into typed, validated values.
//
//   auto spec = load_world_file("config/worlds/ied-lab.yaml");
//   if (!spec) { fmt::print(stderr, "{}\n", spec.error().message); return 2; }
//   for (const RobotSpec& r : spec->robots) ...
//
// The schema is in config/worlds/README.md. Every error is one line
// "FILE:LINE:COL: error: WHAT, expected EXPECTED" (1-based), kInvalidInput (kIo when the file
// cannot be read, kTooLarge above 1 MiB). Unknown keys are errors (a typo must not pass silently).
// Validation: polygons have >= 3 finite vertices; ids are unique and non-empty; objects and robot
// start positions lie inside the area; robots do not start inside an obstacle; every robot has at
// least one device. yaml-cpp exceptions never escape. Thread-safety: plain functions and values.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "cadre/common/error.hpp"

namespace cadre::sim_world {

using Polygon = std::vector<Eigen::Vector2d>;   // metres, world frame; either winding

enum class ObjectKind { kIed, kInert };
[[nodiscard]] std::string_view to_string(ObjectKind kind);

struct ObjectSpec {
  std::string id;
  ObjectKind kind = ObjectKind::kIed;
  Eigen::Vector2d position{0.0, 0.0};
  double width_m = 0.30;    // the camera-facing side (what the detector's TargetSpec expects)
  double height_m = 0.20;
};

struct ObstacleSpec {
  std::string id;
  Polygon polygon;
  bool on_map = true;   // false: in the world (robots hit it, the sonar sees it) but not on the robots' map
};

struct Devices {
  bool base = false;
  bool trace_detector = false;
  bool gripper = false;
  bool camera = false;
};

struct RobotSpec {
  std::string id;
  Eigen::Vector3d start{0.0, 0.0, 0.0};   // x m, y m, theta rad (CCW from +x)
  Devices devices;
};

struct CameraSpec {
  int width = 640;
  int height = 480;
  double hfov_deg = 60.0;
  double rate_hz = 5.0;
  double mount_height_m = 0.40;
};

struct WorldSpec {
  std::string name;
  std::string file;                      // where it was loaded from ("" if parsed from text)
  Polygon area;
  Polygon safe_zone;
  std::vector<ObjectSpec> objects;
  std::vector<ObstacleSpec> obstacles;
  std::vector<RobotSpec> robots;
  CameraSpec camera;
  double trace_reach_m = 1.0;            // the trace detector smells an IED closer than this
  double grip_reach_m = 0.6;             // the gripper takes an object this close to its jaws
  double gripper_offset_m = 0.45;        // the jaws, ahead of the robot's centre
  double robot_radius_m = 0.30;          // for obstacle contact
};

[[nodiscard]] Result<WorldSpec> load_world_file(const std::string& path);
// `file` names the text in messages.
[[nodiscard]] Result<WorldSpec> parse_world(std::string_view text, const std::string& file);

// Geometry used by the loader and the world.
[[nodiscard]] bool inside(const Polygon& polygon, const Eigen::Vector2d& p);
[[nodiscard]] double distance_to_boundary(const Polygon& polygon, const Eigen::Vector2d& p);

}  // namespace cadre::sim_world
