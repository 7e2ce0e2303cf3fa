// Navigator: how a role drives. The global planner (grid_planner.hpp) on the known map, pure
// pursuit along the plan (path_follower.hpp), local avoidance from the sonar ring and bumpers
// (avoidance.hpp), obstacles the sonar senses (not on the map: another robot, a box) planned
// around, and recovery when blocked or stalled, with a bounded number of tries.
//
//   Navigator nav{cfg.navigation, params.follower};
//   if (auto ok = nav.go_to(pose.head<2>(), target, now); !ok) fail(ok.error())   // no path on the map
//   nav.follow(coverage_path(area, 2.0), pose.head<2>(), now);                       // a patrol: skips obstacles
//   NavStep s = nav.step(now, perception);        // at the role's rate
//   base <- s.velocity;  s.status: kDriving | kArrived | kFailed (s.reason)
//
// Each step: fresh sonar echoes become world points ("sensed", forgotten after sensed_decay_s,
// merged within resolution); when the plan's next 3 m pass within inflation() of a sensed point
// (at most once per replan_period_s) the route is replanned around them (see replan below); the
// follower's command goes through avoid(). Recovery: a wheel stalled or a bumper pressed for
// stall_after_s, the avoidance holding the robot for blocked_after_s, or less than progress_m of
// progress along the plan in stuck_after_s of driving (only while this role owns the base) start
// one: reverse backoff_speed for backoff_s (the rear sonars and bumpers may stop it), mark a
// sensed point just ahead (what stopped it may not echo), then replan. More than max_tries
// recoveries without 2 m of progress in between: a go_to fails (kFailed, the reason names where
// and why); a patrol skips 3 m further along its route and tries again with fresh tries, and
// reports kArrived (the pass is over) when nothing further along can be reached.
// Replan: the route is the goal (go_to) or the coverage path (follow); the target is the first
// route point after the blocked stretch (the route's points within inflation of a sensed point
// ahead; after a recovery, at least 1 m ahead), free of sensed points, to which the planner
// finds a path with the sensed points (at most 8 targets tried, 0.25 m apart); the plan is that path, then the route's rest. When the
// sensed points close every way to a go_to's goal, the plan ignores them (the avoidance still
// acts; they may move away); when even the map has no path, the go_to fails.
// Deterministic given the inputs. Thread-safety: none (the owning role's).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "cadre/bridge/grid_planner.hpp"
#include "cadre/bridge/nav_map.hpp"
#include "cadre/bridge/path_follower.hpp"
#include "cadre/bridge/role_behaviour.hpp"

namespace cadre::bridge {

enum class NavStatus { kDriving, kArrived, kFailed };

struct NavStep {
  VelocityCommand velocity;
  NavStatus status = NavStatus::kDriving;
  std::string reason;                 // kFailed: why
  std::vector<std::string> notes;     // replans, recoveries, skips (for the log)
};

class Navigator {
 public:
  Navigator() = default;
  Navigator(NavigationParams params, FollowerParams follower);

  // Plans from `from` to `goal` on the map (kInfeasible: no path; the navigator is then idle).
  [[nodiscard]] Result<void> go_to(const Eigen::Vector2d& from, const Eigen::Vector2d& goal, TimePoint now);
  // Follows a coverage path, its parts inside obstacles skipped (GridPlanner::coverage).
  void follow(const Path& route, const Eigen::Vector2d& from, TimePoint now);
  // The same route again from its start (a patrol's next pass), with a planned leg to it.
  void restart(const Eigen::Vector2d& from, TimePoint now);
  [[nodiscard]] NavStep step(TimePoint now, const Perception& perception);

  [[nodiscard]] const Path& path() const { return follower_.path(); }   // the current plan
  [[nodiscard]] const Path& route() const { return route_; }
  [[nodiscard]] bool done() const { return status_ != NavStatus::kDriving; }
  [[nodiscard]] int recoveries() const { return recoveries_; }
  [[nodiscard]] int replans() const { return replans_; }
  [[nodiscard]] int tries() const { return tries_; }
  [[nodiscard]] std::vector<Eigen::Vector2d> sensed() const;
  [[nodiscard]] const GridPlanner& planner() const { return planner_; }
  [[nodiscard]] const NavigationParams& params() const { return params_; }

 private:
  enum class Phase { kFollow, kBackoff };
  struct Sensed {
    Eigen::Vector2d p;
    TimePoint stamp;
  };
  void sense(TimePoint now, const Perception& p);
  [[nodiscard]] bool near_sensed(const Eigen::Vector2d& q) const;
  [[nodiscard]] Eigen::Vector2d route_point(double s) const;
  [[nodiscard]] double route_progress() const;
  // Plans to the route beyond the blocked stretch (see the header); false: nothing reachable.
  // fresh: after a recovery (the watch starts again); else a replan for sensed obstacles.
  bool replan(const Eigen::Vector2d& from, double min_ahead, bool fresh, NavStep& out);
  void set_plan(Path leg, double route_s, TimePoint now, bool fresh);
  void start_recovery(TimePoint now, const Perception& p, const std::string& why, NavStep& out);
  void reset_watch(TimePoint now);

  NavigationParams params_;
  FollowerParams follower_params_;
  GridPlanner planner_;
  PathFollower follower_;
  bool coverage_ = false;
  Path route_;
  std::vector<double> route_s_;       // cumulative arc length of route_
  double plan_route_s_ = 0.0;         // where on the route the plan's route part starts
  double plan_leg_len_ = 0.0;         // the plan's length before it (the detour)
  double progress_base_ = 0.0;        // progress along earlier plans (for the tries' reset)
  double skip_ = 0.0;                 // a patrol's extra skip after giving up on a stretch
  NavStatus status_ = NavStatus::kArrived;
  Phase phase_ = Phase::kFollow;
  std::vector<Sensed> sensed_;
  TimePoint last_replan_{};
  bool replanned_once_ = false;
  // Recovery watch.
  double best_progress_ = 0.0;
  TimePoint progress_since_{};
  std::optional<TimePoint> held_since_, stalled_since_;
  std::optional<TimePoint> last_step_;
  TimePoint backoff_until_{};
  std::string recovery_why_;
  double progress_at_recovery_ = 0.0;
  int tries_ = 0;
  int recoveries_ = 0;
  int replans_ = 0;
};

}  // namespace cadre::bridge
