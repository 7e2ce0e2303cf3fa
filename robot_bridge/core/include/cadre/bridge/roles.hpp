// The IED organization's robot role behaviours (config/organizations/ied.yaml, paper section 3.2).
//
//   ObjectIds ids{"patroller-1.1766000000000"};   // one per bridge run, shared by its roles
//   auto b = make_behaviour(RoleId{"Patroller"}, cfg, ids);   // nullptr: not played here
//
// Patroller (PatrolArea{area_id, area}): walks a boustrophedon coverage path over its area
//   (geometry.hpp; lines along the area's longer side, the boundary walk only where the lines
//   leave part of it uncovered: PatrollerParams) with pure pursuit, starting each goal at the
//   boustrophedon start nearest the robot (either end of either outer line); for each confident detection of a camera frame it computes
//   the object's world position from the pose at the frame's capture (Perception::frame_pose),
//   camera mount, bearing and range. Left out:
//   detections within teammate_margin of a teammate's position (a robot, or what it carries),
//   detections on or within obstacle_margin of an obstacle of the known map (the map's things are
//   not suspicious; logged once per obstacle), within dedupe_radius of an object it or anyone else
//   already reported (that object), and, with only_in_area, outside its area (left to that
//   area's patroller). The rest are confirmed over frames (detection_confirm.hpp: confirm_hits of
//   the last confirm_frames within confirm_gate); a confirmed one raises identify{object, position}
//   once, at the mean of its confirming positions, and logs it with their covariance's sigma
//   (also in its ObjectNote: the identify event has no parameter for it). After a
//   pass it starts again and yields the base to a role of equal priority (repeat), or reports
//   achieved (repeat: false). What it reported stays reported across passes (not across goals).
// MachineIdentifier (MachineIdentification{object, position}): drives to `standoff` from the
//   object, holds still, takes `samples` trace readings and decides on their means:
//     confidence >= min_confidence and concentration >= defuse_ppb  -> raise defuse, achieved
//     confidence >= min_confidence and concentration <= inert_ppb   -> (inert) achieved
//     otherwise (also: faults, no reading within sample_timeout_s)  -> raise uncertain, achieved
//   Not reaching the object within approach_timeout_s of base time -> failed.
// Defuser (DefuseIED{object, position}): drives to grip_distance from the object, turns to face
//   it (face_tolerance: the jaws are ahead of the robot), opens the gripper, closes it (holding =
//   gripped; closed without an object = missed, closed again up to grip_attempts times). After
//   grip_attempts misses it backs off backoff_distance and approaches again, planning afresh to
//   the object's latest known position (the objects topic's entry for the goal's object id, which
//   later reports refine; else the goal's), up to `approaches` approaches; then -> failed. Gripped,
//   it raises identify{object, position: the robot's position} (the team's object table follows
//   the carried object by its id: nothing re-reports it as new), carries it into the safe zone,
//   opens, raises identify again where it dropped it, backs off backoff_distance, achieved. A
//   gripper fault, a drop while carrying or a timeout -> failed.
// AreaDivider (DivideArea{area}): splits the area into one vertical strip of equal area per
//   capable patroller of the team (every capability of patroller_requires > 0), or `areas`
//   strips when set, and raises patrol{area_id: A, B, ..., area} for each, then achieved.
//
// The base: MachineIdentifier and Defuser count an arrival, sample and grip only while they drive
//   the base (Perception::owns_base: a robot with both roles drives for one at a time). While
//   another role drives they claim the base with a stop command and plan afresh from wherever the
//   robot is once they have it; losing it while sampling or gripping sends them back to the
//   approach (the samples so far are dropped; no grip attempt is counted).
// Driving: every moving role drives through a Navigator (navigator.hpp) with the robot's
//   NavigationParams: plans on the known map (the patrol's coverage path skips what is inside
//   obstacles), avoids what the sonar and bumpers sense, recovers when blocked or stalled. A
//   go-to the navigator gives up on (no path on the map, or blocked after max_tries recoveries)
//   fails the identifier's or defuser's goal with the navigator's reason, so the organization
//   reorganizes instead of waiting; a patrol skips the stretch it cannot reach. The navigator's
//   notes go to Actions::log.
// Object ids come from an ObjectIds (detection_confirm.hpp): "<prefix>-<n>" with one counter for
// every role instance given copies of it (make_behaviour's), so two patrol goals of one bridge never
// reuse an id; the bridge's prefix is "<agent id>.<start time, UTC ms>" (unique across restarts).
// A Patroller given a plain prefix string has a counter of its own.
// Determinism: the same inputs give the same actions. Thread-safety: none (one owner).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cadre/bridge/detection_confirm.hpp"
#include "cadre/bridge/geometry.hpp"
#include "cadre/bridge/navigator.hpp"
#include "cadre/bridge/path_follower.hpp"
#include "cadre/bridge/robot_config.hpp"
#include "cadre/bridge/role_behaviour.hpp"

namespace cadre::bridge {

// Where the camera sees a detection, in the world frame.
[[nodiscard]] Eigen::Vector2d detection_position(const Eigen::Vector3d& pose, const Eigen::Vector3d& camera_mount,
                                                 const Detection& d);

class Patroller final : public RoleBehaviour {
 public:
  Patroller(PatrollerParams params, ObjectIds ids, NavigationParams nav = {});
  Patroller(PatrollerParams params, std::string object_prefix, NavigationParams nav = {});
  [[nodiscard]] Result<void> start(const reorg::Params& goal_params, TimePoint now) override;
  [[nodiscard]] Actions step(TimePoint now, const Perception& perception) override;
  void stop(TimePoint now) override;

  // The coverage route: the coverage path, obstacle parts skipped once the first step planned it.
  [[nodiscard]] const Path& path() const { return planned_ ? nav_.route() : coverage_; }
  [[nodiscard]] const Navigator& navigator() const { return nav_; }
  [[nodiscard]] const std::vector<KnownObject>& reported() const { return reported_; }
  [[nodiscard]] int passes() const { return passes_; }

 private:
  // True (and logged once per obstacle) when `at` is on or next to an obstacle of the map.
  bool on_map_obstacle(const Eigen::Vector2d& at, Actions& a);

  PatrollerParams params_;
  ObjectIds ids_;
  std::string area_id_;
  Polygon area_;
  Path coverage_;
  Path coverage_flipped_;   // the same area, first line swept the other way (the other starts)
  Navigator nav_;
  bool planned_ = false;
  std::vector<KnownObject> reported_;
  DetectionConfirmer confirm_;
  std::optional<std::uint64_t> last_frame_;
  std::vector<std::string> obstacles_logged_;
  int passes_ = 0;
};

class MachineIdentifier final : public RoleBehaviour {
 public:
  enum class Phase { kApproach, kSampling, kDone };
  explicit MachineIdentifier(IdentifierParams params, NavigationParams nav = {});
  [[nodiscard]] Result<void> start(const reorg::Params& goal_params, TimePoint now) override;
  [[nodiscard]] Actions step(TimePoint now, const Perception& perception) override;
  void stop(TimePoint now) override;
  [[nodiscard]] Phase phase() const { return phase_; }

 private:
  Actions decide(const std::string& why);

  IdentifierParams params_;
  std::string object_;
  Eigen::Vector2d position_ = Eigen::Vector2d::Zero();
  Phase phase_ = Phase::kApproach;
  Navigator nav_;
  bool planned_ = false;   // nav_ has the current phase's goal
  int side_ = 0;                            // sides sampled so far with a background verdict
  std::optional<Eigen::Vector2d> side_at_;  // where the next side's sample is taken (none: the first)
  Eigen::Vector2d sampled_at_ = Eigen::Vector2d::Zero();
  double base_time_s_ = 0.0;
  std::optional<TimePoint> last_step_;
  TimePoint sampling_since_{};
  std::optional<TimePoint> last_sample_stamp_;
  int good_ = 0;
  int faults_ = 0;
  double sum_ppb_ = 0.0;
  double sum_confidence_ = 0.0;
};

class Defuser final : public RoleBehaviour {
 public:
  // kRetreat: backing off after grip_attempts missed closes, before the next approach.
  enum class Phase { kApproach, kOpening, kClosing, kRetreat, kCarry, kReleasing, kBackoff, kDone };
  Defuser(DefuserParams params, SafeZone safe_zone, NavigationParams nav = {});
  [[nodiscard]] Result<void> start(const reorg::Params& goal_params, TimePoint now) override;
  [[nodiscard]] Actions step(TimePoint now, const Perception& perception) override;
  void stop(TimePoint now) override;
  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] int approaches() const { return approaches_; }   // started so far (1 after start)
  [[nodiscard]] const Eigen::Vector2d& target() const { return position_; }   // where it takes the object to be

 private:
  void enter(Phase p, TimePoint now);
  Actions fail(std::string why);
  void update_position(const Perception& perception);

  DefuserParams params_;
  SafeZone safe_zone_;
  std::string object_;
  Eigen::Vector2d position_ = Eigen::Vector2d::Zero();
  Phase phase_ = Phase::kApproach;
  Navigator nav_;
  bool planned_ = false;   // nav_ has the current phase's goal
  double base_time_s_ = 0.0;
  std::optional<TimePoint> last_step_;
  TimePoint phase_since_{};
  bool command_sent_ = false;
  int attempts_ = 0;         // closes in this approach
  int total_attempts_ = 0;
  int approaches_ = 1;
  bool facing_ = false;      // arrived at the grip point, turning to face the object
  Eigen::Vector2d backoff_from_ = Eigen::Vector2d::Zero();
};

class AreaDivider final : public RoleBehaviour {
 public:
  explicit AreaDivider(AreaDividerParams params);
  [[nodiscard]] Result<void> start(const reorg::Params& goal_params, TimePoint now) override;
  [[nodiscard]] Actions step(TimePoint now, const Perception& perception) override;
  void stop(TimePoint now) override;

  // "A".."Z", then "AA", "AB", ... (spreadsheet columns), for area index 0, 1, ...
  [[nodiscard]] static std::string area_name(std::size_t index);

 private:
  AreaDividerParams params_;
  Polygon area_;
  TimePoint since_{};
  bool done_ = false;
};

// The behaviour for `role` as this robot is configured, or nullptr when the robot has no
// behaviour for it (not configured, or a role the console plays).
[[nodiscard]] std::unique_ptr<RoleBehaviour> make_behaviour(const reorg::RoleId& role, const RobotConfig& config,
                                                            const ObjectIds& ids);

}  // namespace cadre::bridge
