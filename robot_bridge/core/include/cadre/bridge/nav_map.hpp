// The robot's known map and its navigation settings: the area it may drive in and the obstacles
// it knows of (NavMap, read from a world file, config/worlds/*.yaml), and how the planner, the
// local avoidance and the recovery are tuned (NavigationParams, the robot file's `navigation:`).
//
//   auto map = load_nav_map("config/worlds/ied-lab.yaml");     // area + obstacles with on_map
//   if (!map) { fmt::print(stderr, "{}\n", map.error().message); return 2; }
//   NavigationParams nav; nav.map = std::make_shared<const NavMap>(std::move(*map));
//
// A world file is cadre-sim's (schema: config/worlds/README.md); only `world`, `area` and
// `obstacles` are read here, other keys are left to the simulator's loader. An obstacle with
// `on_map: false` is in the world but not on the robots' map (the simulator's sonar still sees
// it): it is skipped. Errors are the house format "FILE:LINE:COL: error: WHAT, expected EXPECTED"
// (kInvalidInput; kIo when the file cannot be read). Thread-safety: pure functions and values.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/bridge/geometry.hpp"
#include "cadre/common/error.hpp"

namespace cadre::bridge {

struct MapObstacle {
  std::string id;
  Polygon polygon;
};

struct NavMap {
  std::string name;    // the world's name
  std::string file;    // where it was loaded from
  Polygon area;        // the robot's centre stays inside
  std::vector<MapObstacle> obstacles;   // only those on the map
  std::size_t unknown_obstacles = 0;    // on_map: false ones, skipped (for logs)
};

// Local avoidance from the sonar ring and the bumpers (avoidance.hpp), ARIA's avoid actions.
struct AvoidParams {
  bool enabled = true;
  double stop_distance = 0.30;    // m of clear space ahead of the robot's front below which it stops
  double slow_distance = 1.00;    // m: speed falls linearly from here down to stop_distance
  double avoid_distance = 1.20;   // m: an obstacle this close in the corridor ahead steers away
  double side_margin = 0.10;      // m each side of the robot's width counted as its corridor
  double creep_speed = 0.05;      // m/s: the least forward speed while slowing (above stop_distance)
  double turn_rate = 0.5;         // rad/s: the steering added at stop_distance (less farther out)
  double max_sonar_range = 3.0;   // m: readings beyond are ignored (5 m means no echo on a P3-AT)
  double sonar_max_age_s = 1.0;   // readings older than this are ignored
};

// Recovery when blocked or stalled (navigator.hpp).
struct RecoveryParams {
  double stuck_after_s = 8.0;     // no progress (progress_m along the path) for this long while driving
  double progress_m = 0.15;
  double blocked_after_s = 3.0;   // held by the avoidance (clearance under stop_distance) this long
  double stall_after_s = 1.0;     // a wheel stalled (SIP stall flags) or a bumper pressed this long
  double backoff_s = 2.0;         // reverse this long (if the rear is clear) ...
  double backoff_speed = 0.15;    // ... at this speed (m/s)
  int max_tries = 3;              // recoveries without progress before the goal is given up
  double sensed_decay_s = 15.0;   // sonar obstacles are forgotten after this long
  double replan_period_s = 1.0;   // at most one replan for sensed obstacles per period
};

struct NavigationParams {
  std::string map_file;                  // where `map` came from ("" none)
  std::shared_ptr<const NavMap> map;     // none: no known map (straight lines; sonar and recovery still act)
  double robot_radius = 0.30;            // m: the footprint's radius (P3-AT: 0.626 x 0.505 m)
  double margin = 0.15;                  // m kept clear beyond the radius (inflation = radius + margin)
  double resolution = 0.10;              // m: the planner's grid cell
  double front_extent = 0.32;            // m from the centre to the front (and rear) bumper
  double half_width = 0.26;              // m from the centre to each side
  AvoidParams avoid;
  RecoveryParams recovery;
  [[nodiscard]] double inflation() const { return robot_radius + margin; }
};

[[nodiscard]] Result<NavMap> parse_nav_map(std::string_view yaml_text, const std::string& file_name);
[[nodiscard]] Result<NavMap> load_nav_map(const std::string& path);

}  // namespace cadre::bridge
