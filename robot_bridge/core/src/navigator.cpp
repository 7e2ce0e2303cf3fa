#include "cadre/bridge/navigator.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace cadre::bridge {

namespace {

constexpr double kCheckAhead = 3.0;        // m of plan checked against sensed points
constexpr double kResetTriesAfter = 2.0;   // m of progress that makes the tries start again
constexpr double kAfterRecovery = 1.0;     // m: a replan after a recovery aims at least this far along
constexpr double kPatrolSkip = 3.0;        // m skipped along a patrol's route when a stretch is given up
constexpr double kCandidateStep = 0.25;    // m between the route points tried as replan targets
constexpr int kMaxPlanTries = 8;
constexpr std::size_t kMaxSensed = 800;

std::vector<double> cumulative(const Path& p) {
  std::vector<double> s;
  s.reserve(p.size());
  double acc = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i > 0) acc += (p[i] - p[i - 1]).norm();
    s.push_back(acc);
  }
  return s;
}

Eigen::Vector2d point_along(const Path& p, const std::vector<double>& cum, double s) {
  if (p.size() == 1 || s <= 0.0) return p.front();
  if (s >= cum.back()) return p.back();
  const auto it = std::upper_bound(cum.begin(), cum.end(), s);
  const auto i = static_cast<std::size_t>(it - cum.begin());
  const double seg = cum[i] - cum[i - 1];
  const double t = seg > 0.0 ? (s - cum[i - 1]) / seg : 0.0;
  return p[i - 1] + t * (p[i] - p[i - 1]);
}

std::string show(const Eigen::Vector2d& p) { return fmt::format("({:.2f}, {:.2f})", p.x(), p.y()); }

}  // namespace

Navigator::Navigator(NavigationParams params, FollowerParams follower)
    : params_(std::move(params)), follower_params_(follower) {
  planner_ = params_.map ? GridPlanner{*params_.map, params_} : GridPlanner{params_};
}

std::vector<Eigen::Vector2d> Navigator::sensed() const {
  std::vector<Eigen::Vector2d> out;
  out.reserve(sensed_.size());
  for (const auto& s : sensed_) out.push_back(s.p);
  return out;
}

void Navigator::reset_watch(TimePoint now) {
  progress_since_ = now;
  best_progress_ = follower_.progress();
  held_since_.reset();
  stalled_since_.reset();
}

void Navigator::set_plan(Path leg, double route_s, TimePoint now, bool fresh) {
  progress_base_ += follower_.progress();
  Path plan = std::move(leg);
  plan_leg_len_ = path_length(plan);
  plan_route_s_ = route_s;
  if (coverage_) {
    if (plan.empty()) plan.push_back(route_point(route_s));
    for (std::size_t i = 0; i < route_.size(); ++i) {
      if (route_s_[i] > route_s + 1e-9 && (plan.back() - route_[i]).norm() > 1e-9) plan.push_back(route_[i]);
    }
  }
  follower_ = PathFollower{std::move(plan), follower_params_};
  best_progress_ = 0.0;
  // A replan for sensed obstacles keeps the watch running: replanning is not progress.
  if (fresh) reset_watch(now);
}

Result<void> Navigator::go_to(const Eigen::Vector2d& from, const Eigen::Vector2d& goal, TimePoint now) {
  coverage_ = false;
  route_ = Path{goal};
  route_s_ = {0.0};
  phase_ = Phase::kFollow;
  tries_ = 0;
  skip_ = 0.0;
  progress_at_recovery_ = progress_base_ + follower_.progress();
  const auto pts = sensed();
  auto leg = planner_.plan(from, goal, pts);
  if (!leg && !pts.empty()) leg = planner_.plan(from, goal);
  if (!leg) {
    status_ = NavStatus::kFailed;
    return std::unexpected(leg.error());
  }
  status_ = NavStatus::kDriving;
  set_plan(std::move(*leg), 0.0, now, true);
  return {};
}

void Navigator::follow(const Path& route, const Eigen::Vector2d& from, TimePoint now) {
  coverage_ = true;
  // The route itself starts at its first free point; the leg from the robot is planned apart,
  // so that the next pass (restart) does not drive back to where this one started.
  route_ = route.empty() ? route : planner_.coverage(route, route.front());
  route_s_ = cumulative(route_);
  progress_at_recovery_ = progress_base_ + follower_.progress();
  if (route_.empty()) {
    status_ = NavStatus::kArrived;
    return;
  }
  restart(from, now);
}

void Navigator::restart(const Eigen::Vector2d& from, TimePoint now) {
  if (!coverage_ || route_.empty()) return;
  phase_ = Phase::kFollow;
  tries_ = 0;
  skip_ = 0.0;
  status_ = NavStatus::kDriving;
  Path leg;
  if (!planner_.segment_free(from, route_.front(), sensed())) {
    if (auto l = planner_.plan(from, route_.front(), sensed())) leg = std::move(*l);
    else if (auto m = planner_.plan(from, route_.front())) leg = std::move(*m);
  }
  set_plan(std::move(leg), 0.0, now, true);
}

Eigen::Vector2d Navigator::route_point(double s) const { return point_along(route_, route_s_, s); }

double Navigator::route_progress() const {
  if (!coverage_) return 0.0;
  return plan_route_s_ + std::max(0.0, follower_.progress() - plan_leg_len_);
}

bool Navigator::near_sensed(const Eigen::Vector2d& q) const {
  const double r = params_.inflation();
  return std::any_of(sensed_.begin(), sensed_.end(), [&](const Sensed& s) { return (s.p - q).norm() < r; });
}

void Navigator::sense(TimePoint now, const Perception& p) {
  const double decay = params_.recovery.sensed_decay_s;
  std::erase_if(sensed_, [&](const Sensed& s) { return seconds_between(s.stamp, now) > decay; });
  const double c = std::cos(p.pose.z()), sn = std::sin(p.pose.z());
  const double merge = params_.resolution;
  for (const auto& q : sonar_points(p.ranges, params_.avoid)) {
    const Eigen::Vector2d w = p.pose.head<2>() + Eigen::Vector2d{c * q.x() - sn * q.y(), sn * q.x() + c * q.y()};
    auto it = std::find_if(sensed_.begin(), sensed_.end(), [&](const Sensed& s) { return (s.p - w).norm() < merge; });
    if (it != sensed_.end()) {
      it->stamp = now;
    } else {
      sensed_.push_back({w, now});
    }
  }
  if (sensed_.size() > kMaxSensed) {
    std::sort(sensed_.begin(), sensed_.end(), [](const Sensed& a, const Sensed& b) { return a.stamp > b.stamp; });
    sensed_.resize(kMaxSensed);
  }
}

bool Navigator::replan(const Eigen::Vector2d& from, double min_ahead, bool fresh, NavStep& out) {
  const auto pts = sensed();
  if (!coverage_) {
    auto leg = planner_.plan(from, route_.front(), pts);
    if (!leg) return false;
    const bool same = *leg == follower_.path();
    set_plan(std::move(*leg), 0.0, last_replan_, fresh);
    ++replans_;
    if (!same) {
      out.notes.push_back(fmt::format("replanned to {} around {} sensed points ({} waypoints)", show(route_.front()),
                                      pts.size(), path().size()));
    }
    return true;
  }
  const double s0 = route_progress();
  const double end = route_s_.back();
  // The blocked stretch ahead: from the first route point near a sensed one to the next clear one.
  double start = s0 + min_ahead;
  for (double s = s0; s <= std::min(end, s0 + kCheckAhead); s += kCandidateStep) {
    if (near_sensed(route_point(s))) {
      start = std::max(start, s);
      break;
    }
  }
  int tried = 0;
  for (double s = start; tried < kMaxPlanTries; s = std::min(end, s + kCandidateStep)) {
    const Eigen::Vector2d q = route_point(s);
    if (!near_sensed(q) && planner_.free(q)) {
      ++tried;
      if (auto leg = planner_.plan(from, q, pts)) {
        const Path before = follower_.path();
        set_plan(std::move(*leg), s, last_replan_, fresh);
        ++replans_;
        if (follower_.path() != before) {
          out.notes.push_back(fmt::format("replanned to {} ({:.1f} m along the route) around {} sensed points",
                                          show(q), s, pts.size()));
        }
        return true;
      }
    }
    if (s >= end) break;
  }
  return false;
}

void Navigator::start_recovery(TimePoint now, const Perception& p, const std::string& why, NavStep& out) {
  ++recoveries_;
  ++tries_;
  const Eigen::Vector2d pos = p.pose.head<2>();
  if (tries_ > params_.recovery.max_tries) {
    if (!coverage_) {
      status_ = NavStatus::kFailed;
      out.status = NavStatus::kFailed;
      out.velocity = {};
      out.reason = fmt::format("blocked: gave up after {} recoveries ({} at {})", tries_ - 1, why, show(pos));
      return;
    }
    tries_ = 1;
    skip_ += kPatrolSkip;
    out.notes.push_back(fmt::format("giving up on the route near {} ({}): skipping {:.0f} m", show(pos), why, skip_));
  }
  out.notes.push_back(fmt::format("recovery {} of {}: {} at {}; backing off", tries_, params_.recovery.max_tries, why,
                                  show(pos)));
  // What stopped the robot may not echo (a stall against something low): mark it just ahead.
  const Eigen::Vector2d ahead{std::cos(p.pose.z()), std::sin(p.pose.z())};
  sensed_.push_back({pos + (params_.front_extent + 0.10) * ahead, now});
  recovery_why_ = why;
  phase_ = Phase::kBackoff;
  backoff_until_ = now + std::chrono::duration_cast<Clock::duration>(Seconds{params_.recovery.backoff_s});
  progress_at_recovery_ = progress_base_ + follower_.progress();
  out.velocity = avoid(VelocityCommand{-params_.recovery.backoff_speed, 0.0}, p.ranges, params_).command;
}

NavStep Navigator::step(TimePoint now, const Perception& p) {
  NavStep out;
  out.status = status_;
  if (status_ != NavStatus::kDriving) return out;
  sense(now, p);
  const Eigen::Vector2d pos = p.pose.head<2>();
  const RecoveryParams& rp = params_.recovery;

  if (phase_ == Phase::kBackoff) {
    if (now < backoff_until_) {
      out.velocity = avoid(VelocityCommand{-rp.backoff_speed, 0.0}, p.ranges, params_).command;
      return out;
    }
    phase_ = Phase::kFollow;
    last_replan_ = now;
    replanned_once_ = true;
    if (!replan(pos, kAfterRecovery + skip_, true, out)) {
      if (coverage_) {
        status_ = out.status = NavStatus::kArrived;
        out.notes.push_back(fmt::format("nothing further along the route is reachable from {}", show(pos)));
        return out;
      }
      auto leg = planner_.plan(pos, route_.front());   // the sensed points may move away
      if (!leg) {
        status_ = out.status = NavStatus::kFailed;
        out.reason = fmt::format("blocked ({}): {}", recovery_why_, leg.error().message);
        return out;
      }
      set_plan(std::move(*leg), 0.0, now, true);
      out.notes.push_back("no way around the sensed obstacles: the map's plan again");
    }
    skip_ = 0.0;
  }

  // Sensed obstacles on the plan ahead: replan around them.
  if (!sensed_.empty() && (!replanned_once_ || seconds_between(last_replan_, now) >= rp.replan_period_s)) {
    const Path& plan = follower_.path();
    const auto cum = cumulative(plan);
    const double s0 = follower_.progress();
    bool blocked = false;
    for (double s = s0; s <= std::min(cum.back(), s0 + kCheckAhead) && !blocked; s += 0.5 * params_.resolution) {
      blocked = near_sensed(point_along(plan, cum, s));
    }
    if (blocked) {
      last_replan_ = now;
      replanned_once_ = true;
      (void)replan(pos, 0.0, false, out);
    }
  }

  const VelocityCommand want = follower_.step(p.pose);
  if (follower_.done()) {
    status_ = out.status = NavStatus::kArrived;
    out.velocity = {};
    return out;
  }
  const AvoidResult a = avoid(want, p.ranges, params_);
  out.velocity = a.command;
  const bool moving_wanted = want.v != 0.0 || want.w != 0.0;
  if (!p.owns_base || !moving_wanted) {
    reset_watch(now);
    return out;
  }

  // Recovery watch (only while this role drives).
  const double cum_progress = progress_base_ + follower_.progress();
  if (cum_progress - progress_at_recovery_ > kResetTriesAfter) tries_ = 0;
  if (follower_.progress() > best_progress_ + rp.progress_m) {
    best_progress_ = follower_.progress();
    progress_since_ = now;
  }
  const bool stalled = p.ranges.stalled || p.ranges.front_bumpers != 0 || p.ranges.rear_bumpers != 0;
  if (stalled) {
    if (!stalled_since_) stalled_since_ = now;
  } else {
    stalled_since_.reset();
  }
  if (a.stopped) {
    if (!held_since_) held_since_ = now;
  } else {
    held_since_.reset();
  }
  if (stalled_since_ && seconds_between(*stalled_since_, now) >= rp.stall_after_s) {
    start_recovery(now, p, p.ranges.stalled ? "stalled" : "bumper pressed", out);
  } else if (held_since_ && seconds_between(*held_since_, now) >= rp.blocked_after_s) {
    start_recovery(now, p, fmt::format("held by an obstacle {:.2f} m ahead", a.front_clearance), out);
  } else if (seconds_between(progress_since_, now) >= rp.stuck_after_s) {
    start_recovery(now, p, fmt::format("no progress for {:.0f} s", rp.stuck_after_s), out);
  }
  return out;
}

}  // namespace cadre::bridge
