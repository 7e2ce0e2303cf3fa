#include "cadre/bridge/roles.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace cadre::bridge {

namespace {

Result<const reorg::Value*> find_param(const reorg::Params& p, std::string_view name) {
  auto it = p.find(name);
  if (it == p.end()) return fail(ErrorCode::kInvalidInput, "missing goal parameter '{}'", name);
  return &it->second;
}

Result<std::string> string_param(const reorg::Params& p, std::string_view name) {
  auto v = find_param(p, name);
  if (!v) return std::unexpected(v.error());
  if (const auto* s = std::get_if<std::string>(*v)) return *s;
  return fail(ErrorCode::kInvalidInput, "goal parameter '{}' is not a string", name);
}

Result<Eigen::Vector2d> point_param(const reorg::Params& p, std::string_view name) {
  auto v = find_param(p, name);
  if (!v) return std::unexpected(v.error());
  if (const auto* q = std::get_if<reorg::Point>(*v)) {
    if (!std::isfinite(q->x) || !std::isfinite(q->y)) {
      return fail(ErrorCode::kInvalidInput, "goal parameter '{}' is not finite", name);
    }
    return from_model(*q);
  }
  return fail(ErrorCode::kInvalidInput, "goal parameter '{}' is not a point", name);
}

Result<Polygon> polygon_param(const reorg::Params& p, std::string_view name) {
  auto v = find_param(p, name);
  if (!v) return std::unexpected(v.error());
  const auto* q = std::get_if<reorg::Polygon>(*v);
  if (q == nullptr) return fail(ErrorCode::kInvalidInput, "goal parameter '{}' is not a polygon", name);
  Polygon poly = from_model(*q);
  if (poly.size() > 1 && (poly.front() - poly.back()).norm() < 1e-12) poly.pop_back();  // closed ring
  // Weakly simple polygons are accepted: divide_vertical's pieces of a concave area may be
  // several parts joined by zero-width bridges.
  bool finite = poly.size() >= 3;
  for (const auto& corner : poly) finite = finite && std::isfinite(corner.x()) && std::isfinite(corner.y());
  if (!finite || area(poly) < 1e-9) {
    return fail(ErrorCode::kInvalidInput, "goal parameter '{}' is not a polygon with an area (at least 3 finite points)",
                name);
  }
  return poly;
}

RaisedEvent object_event(std::string_view cls, const std::string& object, const Eigen::Vector2d& at) {
  return RaisedEvent{reorg::EventClassId{std::string{cls}},
                     reorg::Params{{"object", reorg::Value{object}}, {"position", reorg::Value{to_model(at)}}}};
}

// Base time: only time in which this role drove the base counts against its timeouts.
void count_base_time(std::optional<TimePoint>& last, TimePoint now, bool owns_base, double& total) {
  if (last && owns_base) total += std::max(0.0, seconds_between(*last, now));
  last = now;
}

}  // namespace

Eigen::Vector2d detection_position(const Eigen::Vector3d& pose, const Eigen::Vector3d& camera_mount,
                                   const Detection& d) {
  const double c = std::cos(pose.z());
  const double s = std::sin(pose.z());
  const Eigen::Vector2d camera = pose.head<2>() + Eigen::Vector2d{c * camera_mount.x() - s * camera_mount.y(),
                                                                  s * camera_mount.x() + c * camera_mount.y()};
  const double phi = pose.z() + camera_mount.z() + d.bearing_rad;
  return camera + d.range_m * Eigen::Vector2d{std::cos(phi), std::sin(phi)};
}

// --- Patroller -------------------------------------------------------------------------------

Patroller::Patroller(PatrollerParams params, ObjectIds ids, NavigationParams nav)
    : params_(params),
      ids_(std::move(ids)),
      nav_(std::move(nav), params.follower),
      confirm_(ConfirmParams{params.confirm_frames, params.confirm_hits, params.confirm_gate}) {}

Patroller::Patroller(PatrollerParams params, std::string object_prefix, NavigationParams nav)
    : Patroller(params, ObjectIds{std::move(object_prefix)}, std::move(nav)) {}

Result<void> Patroller::start(const reorg::Params& goal_params, TimePoint /*now*/) {
  auto id = string_param(goal_params, "area_id");
  if (!id) return std::unexpected(id.error());
  auto area = polygon_param(goal_params, "area");
  if (!area) return std::unexpected(area.error());
  area_id_ = *id;
  area_ = std::move(*area);
  CoverageOptions cover{.along_longer_side = params_.sweep_along_longer_side, .boundary_first = params_.boundary_walk};
  coverage_ = coverage_path(area_, params_.sweep_width, cover);
  cover.first_line_reversed = true;
  coverage_flipped_ = coverage_path(area_, params_.sweep_width, cover);
  planned_ = false;
  passes_ = 0;
  confirm_.clear();
  last_frame_.reset();
  return {};
}

bool Patroller::on_map_obstacle(const Eigen::Vector2d& at, Actions& a) {
  const auto& map = nav_.params().map;
  if (!map) return false;
  for (const auto& o : map->obstacles) {
    if (!contains(o.polygon, at) && distance_to_boundary(o.polygon, at) > params_.obstacle_margin) continue;
    if (std::find(obstacles_logged_.begin(), obstacles_logged_.end(), o.id) == obstacles_logged_.end()) {
      obstacles_logged_.push_back(o.id);
      a.log.push_back(fmt::format("camera: a detection at ({:.2f}, {:.2f}) is on the map's obstacle '{}': not "
                                  "suspicious (not logged again)",
                                  at.x(), at.y(), o.id));
    }
    return true;
  }
  return false;
}

Actions Patroller::step(TimePoint now, const Perception& perception) {
  Actions a;
  const bool new_frame =
      !perception.camera_frame || (*perception.camera_frame > 0 && (!last_frame_ || *perception.camera_frame != *last_frame_));
  if (perception.camera_frame) last_frame_ = *perception.camera_frame;
  auto known = [&](const Eigen::Vector2d& at) {
    auto near = [&](const KnownObject& k) { return (k.position - at).norm() <= params_.dedupe_radius; };
    return std::any_of(reported_.begin(), reported_.end(), near) ||
           std::any_of(perception.known_objects.begin(), perception.known_objects.end(), near);
  };
  // A teammate in view, or the IED a defuser carries past: not a new object (sim11, 17 Dec: a
  // patroller reported defuser-1's load six times on its way to the safe zone).
  auto near_teammate = [&](const Eigen::Vector2d& at) {
    return std::any_of(perception.team.begin(), perception.team.end(), [&](const TeamMember& m) {
      return m.position && (*m.position - at).norm() <= params_.teammate_margin;
    });
  };
  if (new_frame) {
    const Eigen::Vector3d& seen_from = perception.frame_pose ? *perception.frame_pose : perception.pose;
    std::vector<Eigen::Vector2d> candidates;
    for (const auto& d : perception.detections) {
      if (d.confidence < params_.min_confidence || d.range_m > params_.max_range || d.range_m < 0.0) continue;
      const Eigen::Vector2d at = detection_position(seen_from, perception.camera_mount, d);
      if (params_.only_in_area && !contains(area_, at)) continue;
      if (on_map_obstacle(at, a) || known(at) || near_teammate(at)) continue;
      candidates.push_back(at);
    }
    for (const ConfirmedDetection& c : confirm_.frame(candidates)) {
      if (known(c.mean) || on_map_obstacle(c.mean, a)) continue;
      KnownObject obj{ids_.next(), c.mean};
      a.events.push_back(object_event("identify", obj.id, c.mean));
      a.notes.push_back({.object = obj.id, .position = c.mean, .status = "suspicious", .sigma_m = c.sigma_m});
      a.log.push_back(fmt::format("camera: object {} at ({:.2f}, {:.2f}) sigma {:.2f} m (rms {:.2f}, max {:.2f} m), "
                                  "seen in {} of the last {} frames",
                                  obj.id, c.mean.x(), c.mean.y(), c.sigma_m, c.spread_m, c.max_dev_m, c.hits, c.window));
      reported_.push_back(std::move(obj));
    }
  }
  if (!planned_) {
    // The pass starts where the route's start is nearest the robot, among the four boustrophedon
    // starts (either end of either outer line): a goal handed over mid-patrol, or a robot at its
    // area's far side, does not first drive across the whole area.
    const Eigen::Vector2d at = perception.pose.head<2>();
    Path best = coverage_;
    for (Path c : {coverage_, coverage_flipped_}) {
      if (c.empty()) continue;
      if ((c.back() - at).norm() < (c.front() - at).norm()) std::reverse(c.begin(), c.end());
      if (best.empty() || (c.front() - at).norm() < (best.front() - at).norm() - 1e-9) best = std::move(c);
    }
    coverage_ = std::move(best);
    nav_.follow(coverage_, at, now);
    planned_ = true;
  }
  NavStep s = nav_.step(now, perception);
  a.velocity = s.velocity;
  for (auto& note : s.notes) a.log.push_back(std::move(note));
  if (s.status != NavStatus::kDriving) {
    ++passes_;
    if (!params_.repeat) {
      a.velocity = VelocityCommand{};
      a.outcome = Outcome::kAchieved;
      return a;
    }
    nav_.restart(perception.pose.head<2>(), now);
    a.yield_base = true;
  }
  return a;
}

void Patroller::stop(TimePoint /*now*/) {}

// --- MachineIdentifier ----------------------------------------------------------------------

MachineIdentifier::MachineIdentifier(IdentifierParams params, NavigationParams nav)
    : params_(params), nav_(std::move(nav), params.follower) {}

Result<void> MachineIdentifier::start(const reorg::Params& goal_params, TimePoint /*now*/) {
  auto object = string_param(goal_params, "object");
  if (!object) return std::unexpected(object.error());
  auto at = point_param(goal_params, "position");
  if (!at) return std::unexpected(at.error());
  object_ = *object;
  position_ = *at;
  phase_ = Phase::kApproach;
  planned_ = false;
  side_ = 0;
  side_at_.reset();
  base_time_s_ = 0.0;
  last_step_.reset();
  last_sample_stamp_.reset();
  good_ = faults_ = 0;
  sum_ppb_ = sum_confidence_ = 0.0;
  return {};
}

Actions MachineIdentifier::decide(const std::string& why) {
  Actions a;
  a.velocity = VelocityCommand{};
  const double ppb = good_ > 0 ? sum_ppb_ / good_ : 0.0;
  const double confidence = good_ > 0 ? sum_confidence_ / good_ : 0.0;
  const bool confident = good_ > 0 && confidence >= params_.min_confidence;
  if (confident && ppb <= params_.inert_ppb && side_ + 1 < params_.inert_sides) {
    // Background here: sample the opposite side too before calling it inert.
    ++side_;
    const Eigen::Vector2d away = position_ - sampled_at_;
    const Eigen::Vector2d dir = away.norm() > 1e-6 ? Eigen::Vector2d{away.normalized()} : Eigen::Vector2d{1.0, 0.0};
    side_at_ = position_ + dir * params_.standoff;
    a.log.push_back(fmt::format("object {}: background ({:.0f} ppb) at ({:.2f}, {:.2f}); sampling side {} of {} at ({:.2f}, {:.2f})",
                                object_, ppb, sampled_at_.x(), sampled_at_.y(), side_ + 1, params_.inert_sides,
                                side_at_->x(), side_at_->y()));
    phase_ = Phase::kApproach;
    planned_ = false;
    last_sample_stamp_.reset();
    good_ = faults_ = 0;
    sum_ppb_ = sum_confidence_ = 0.0;
    return a;
  }
  a.outcome = Outcome::kAchieved;
  phase_ = Phase::kDone;
  if (confident && ppb >= params_.defuse_ppb) {
    a.events.push_back(object_event("defuse", object_, position_));
    a.notes.push_back({object_, position_, "ied"});
    a.reason = fmt::format("IED: {:.0f} ppb, confidence {:.2f}", ppb, confidence);
  } else if (confident && ppb <= params_.inert_ppb) {
    a.notes.push_back({object_, position_, "inert"});
    a.reason = fmt::format("inert: {:.0f} ppb, confidence {:.2f}", ppb, confidence);
  } else {
    a.events.push_back(object_event("uncertain", object_, position_));
    a.notes.push_back({object_, position_, "uncertain"});
    a.reason = why.empty() ? fmt::format("uncertain: {:.0f} ppb, confidence {:.2f}, {} readings, {} faults", ppb,
                                         confidence, good_, faults_)
                           : why;
  }
  return a;
}

Actions MachineIdentifier::step(TimePoint now, const Perception& perception) {
  count_base_time(last_step_, now, perception.owns_base, base_time_s_);
  Actions a;
  if (phase_ == Phase::kSampling && !perception.owns_base) {
    // Another role took the base (it may drive the robot away): the samples so far do not count.
    phase_ = Phase::kApproach;
    planned_ = false;
    good_ = faults_ = 0;
    sum_ppb_ = sum_confidence_ = 0.0;
    a.log.push_back("lost the base while sampling: approaching again");
  }
  if (phase_ == Phase::kApproach) {
    const Eigen::Vector2d pos = perception.pose.head<2>();
    if (!perception.owns_base) {
      // Another role drives: where it takes the robot is no arrival. Claim the base (a velocity
      // command) and plan from wherever the robot is once this role has it.
      planned_ = false;
      a.velocity = VelocityCommand{};
      return a;
    }
    if (!planned_) {
      planned_ = true;
      const Eigen::Vector2d at = side_at_ ? *side_at_ : standoff_point(pos, position_, params_.standoff);
      if (auto ok = nav_.go_to(pos, at, now); !ok) {
        a.velocity = VelocityCommand{};
        a.outcome = Outcome::kFailed;
        a.reason = fmt::format("cannot reach object {}: {}", object_, ok.error().message);
        phase_ = Phase::kDone;
        return a;
      }
    }
    NavStep s = nav_.step(now, perception);
    a.velocity = s.velocity;
    a.log = std::move(s.notes);
    if (s.status == NavStatus::kFailed) {
      a.velocity = VelocityCommand{};
      a.outcome = Outcome::kFailed;
      a.reason = fmt::format("cannot reach object {}: {}", object_, s.reason);
      phase_ = Phase::kDone;
      return a;
    }
    // The first side: anywhere this close to the object; another side: at its own point.
    const bool close = side_at_ ? (pos - *side_at_).norm() <= params_.follower.goal_tolerance
                                : (pos - position_).norm() <= params_.standoff + params_.follower.goal_tolerance;
    if (s.status == NavStatus::kArrived || close) {
      phase_ = Phase::kSampling;
      sampled_at_ = pos;
      sampling_since_ = now;
      a.velocity = VelocityCommand{};
      a.request_trace = true;
      return a;
    }
    if (base_time_s_ > params_.approach_timeout_s) {
      a.velocity = VelocityCommand{};
      a.outcome = Outcome::kFailed;
      a.reason = fmt::format("did not reach object {} within {:.0f} s", object_, params_.approach_timeout_s);
      phase_ = Phase::kDone;
    }
    return a;
  }
  if (phase_ == Phase::kSampling) {
    a.velocity = VelocityCommand{};  // hold still where the sample is taken
    const auto& t = perception.trace;
    const bool fresh = t && t->stamp >= sampling_since_ && (!last_sample_stamp_ || t->stamp > *last_sample_stamp_);
    if (fresh) {
      last_sample_stamp_ = t->stamp;
      sampling_since_ = std::max(sampling_since_, now);
      if (t->fault) {
        ++faults_;
      } else {
        ++good_;
        sum_ppb_ += t->concentration_ppb;
        sum_confidence_ += t->confidence;
      }
      if (good_ >= params_.samples) return decide("");
      if (faults_ >= params_.samples) return decide(fmt::format("the trace detector reported {} faults", faults_));
      a.request_trace = true;
      return a;
    }
    if (seconds_between(sampling_since_, now) > params_.sample_timeout_s) {
      return decide(good_ == 0 ? std::string{"no trace reading"} : std::string{});
    }
    return a;
  }
  return a;
}

void MachineIdentifier::stop(TimePoint /*now*/) { phase_ = Phase::kDone; }

// --- Defuser --------------------------------------------------------------------------------

Defuser::Defuser(DefuserParams params, SafeZone safe_zone, NavigationParams nav)
    : params_(params), safe_zone_(safe_zone), nav_(std::move(nav), params.follower) {}

Result<void> Defuser::start(const reorg::Params& goal_params, TimePoint now) {
  auto object = string_param(goal_params, "object");
  if (!object) return std::unexpected(object.error());
  auto at = point_param(goal_params, "position");
  if (!at) return std::unexpected(at.error());
  object_ = *object;
  position_ = *at;
  planned_ = false;
  base_time_s_ = 0.0;
  last_step_.reset();
  attempts_ = 0;
  total_attempts_ = 0;
  approaches_ = 1;
  facing_ = false;
  enter(Phase::kApproach, now);
  return {};
}

void Defuser::update_position(const Perception& perception) {
  // The team's table follows the object (later reports merged into it): its latest position.
  for (const auto& k : perception.known_objects) {
    if (k.id == object_ && std::isfinite(k.position.x()) && std::isfinite(k.position.y())) position_ = k.position;
  }
}

void Defuser::enter(Phase p, TimePoint now) {
  phase_ = p;
  phase_since_ = now;
  command_sent_ = false;
}

Actions Defuser::fail(std::string why) {
  Actions a;
  a.velocity = VelocityCommand{};
  a.gripper = GripperCommand::kStop;
  a.outcome = Outcome::kFailed;
  a.reason = std::move(why);
  phase_ = Phase::kDone;
  return a;
}

Actions Defuser::step(TimePoint now, const Perception& perception) {
  count_base_time(last_step_, now, perception.owns_base, base_time_s_);
  const Eigen::Vector2d pos = perception.pose.head<2>();
  const double in_phase = seconds_between(phase_since_, now);
  const GripperPhase g = perception.gripper;
  if (g == GripperPhase::kFault && phase_ != Phase::kApproach && phase_ != Phase::kRetreat && phase_ != Phase::kDone) {
    return fail("gripper fault");
  }
  Actions a;
  if ((phase_ == Phase::kOpening || phase_ == Phase::kClosing) && !perception.owns_base) {
    // Another role took the base before the object was gripped: approach again once it is back.
    a.log.push_back("lost the base at the object: approaching again");
    enter(Phase::kApproach, now);
  }
  switch (phase_) {
    case Phase::kApproach: {
      if (!perception.owns_base) {
        // As MachineIdentifier: another role's driving is no arrival; claim the base, wait.
        planned_ = false;
        a.velocity = VelocityCommand{};
        return a;
      }
      if (!planned_) {
        planned_ = true;
        facing_ = false;
        update_position(perception);
        if (auto ok = nav_.go_to(pos, standoff_point(pos, position_, params_.grip_distance), now); !ok) {
          return fail(fmt::format("cannot reach object {}: {}", object_, ok.error().message));
        }
      }
      if (facing_) {
        // At the grip point: the jaws are ahead of the robot, so it turns to face the object (a
        // path that ends round an obstacle, or a re-approach, may leave it side-on).
        const Eigen::Vector2d to = position_ - pos;
        const double err = to.norm() < 1e-6 ? 0.0 : wrap_angle(std::atan2(to.y(), to.x()) - perception.pose.z());
        if (std::abs(err) <= params_.face_tolerance) {
          a.velocity = VelocityCommand{};
          enter(Phase::kOpening, now);
          return a;
        }
        const double w = std::clamp(params_.follower.heading_gain * err, -params_.follower.max_turn_rate,
                                    params_.follower.max_turn_rate);
        a.velocity = VelocityCommand{0.0, w};
        if (base_time_s_ > params_.approach_timeout_s) {
          return fail(fmt::format("did not reach object {} within {:.0f} s", object_, params_.approach_timeout_s));
        }
        return a;
      }
      NavStep s = nav_.step(now, perception);
      a.velocity = s.velocity;
      a.log = std::move(s.notes);
      if (s.status == NavStatus::kFailed) {
        Actions f = fail(fmt::format("cannot reach object {}: {}", object_, s.reason));
        f.log = std::move(a.log);
        return f;
      }
      if (s.status == NavStatus::kArrived) {
        a.velocity = VelocityCommand{};
        facing_ = true;
      } else if (base_time_s_ > params_.approach_timeout_s) {
        return fail(fmt::format("did not reach object {} within {:.0f} s", object_, params_.approach_timeout_s));
      }
      return a;
    }
    case Phase::kOpening:
      a.velocity = VelocityCommand{};
      if (!command_sent_) {
        a.gripper = GripperCommand::kOpen;
        command_sent_ = true;
        return a;
      }
      if (g == GripperPhase::kOpen) {
        enter(Phase::kClosing, now);
      } else if (in_phase > params_.gripper_timeout_s) {
        return fail("gripper did not open");
      }
      return a;
    case Phase::kClosing:
      a.velocity = VelocityCommand{};
      if (!command_sent_) {
        a.gripper = GripperCommand::kClose;
        command_sent_ = true;
        return a;
      }
      if (g == GripperPhase::kHolding) {
        if (auto ok = nav_.go_to(pos, safe_zone_.center, now); !ok) {
          return fail(fmt::format("cannot reach the safe zone: {}", ok.error().message));
        }
        enter(Phase::kCarry, now);
        base_time_s_ = 0.0;
        // The object is on the robot now: the team's table follows it (a report naming the table's
        // id is that object wherever it is), so no patroller reports it again as a new one.
        a.events.push_back(object_event("identify", object_, pos));
        a.notes.push_back({object_, pos, "gripped"});
      } else if (g == GripperPhase::kClosed || in_phase > params_.gripper_timeout_s) {
        ++attempts_;
        ++total_attempts_;
        if (attempts_ < params_.grip_attempts) {
          enter(Phase::kOpening, now);
        } else if (approaches_ >= params_.approaches) {
          return fail(fmt::format("could not grip object {} ({} attempts in {} approaches)", object_, total_attempts_,
                                  approaches_));
        } else {
          // Missed here: back off and drive to the object's latest known position again.
          a.log.push_back(fmt::format("missed object {} {} times at ({:.2f}, {:.2f}): backing off, approach {} of {}",
                                      object_, attempts_, pos.x(), pos.y(), approaches_ + 1, params_.approaches));
          backoff_from_ = pos;
          enter(Phase::kRetreat, now);
        }
      }
      return a;
    case Phase::kRetreat: {
      const double limit = std::max(1.0, 3.0 * params_.backoff_distance / std::max(params_.backoff_speed, 1e-3));
      if ((pos - backoff_from_).norm() >= params_.backoff_distance || in_phase > limit || !perception.owns_base) {
        // Backed off (or held by what is behind it: the approach plans from where it is).
        a.velocity = VelocityCommand{};
        ++approaches_;
        attempts_ = 0;
        planned_ = false;
        enter(Phase::kApproach, now);
        return a;
      }
      a.velocity = avoid(VelocityCommand{-params_.backoff_speed, 0.0}, perception.ranges, nav_.params()).command;
      return a;
    }
    case Phase::kCarry: {
      if (g != GripperPhase::kHolding && g != GripperPhase::kClosing) {
        return fail(fmt::format("object {} dropped while carrying", object_));
      }
      NavStep s = nav_.step(now, perception);
      a.velocity = s.velocity;
      a.log = std::move(s.notes);
      if (s.status == NavStatus::kFailed) {
        Actions f = fail(fmt::format("cannot reach the safe zone with object {}: {}", object_, s.reason));
        f.log = std::move(a.log);
        return f;
      }
      if (s.status == NavStatus::kArrived) {
        a.velocity = VelocityCommand{};
        enter(Phase::kReleasing, now);
      } else if (base_time_s_ > params_.approach_timeout_s) {
        return fail(fmt::format("did not reach the safe zone within {:.0f} s", params_.approach_timeout_s));
      }
      return a;
    }
    case Phase::kReleasing:
      a.velocity = VelocityCommand{};
      if (!command_sent_) {
        a.gripper = GripperCommand::kOpen;
        command_sent_ = true;
        return a;
      }
      if (g == GripperPhase::kOpen) {
        backoff_from_ = pos;
        enter(Phase::kBackoff, now);
        a.events.push_back(object_event("identify", object_, pos));   // dropped here, in the safe zone
        a.notes.push_back({object_, pos, "disposed"});
      } else if (in_phase > params_.gripper_timeout_s) {
        return fail("gripper did not release");
      }
      return a;
    case Phase::kBackoff: {
      if ((pos - backoff_from_).norm() >= params_.backoff_distance) {
        a.velocity = VelocityCommand{};
        a.outcome = Outcome::kAchieved;
        a.reason = fmt::format("object {} carried to the safe zone", object_);
        phase_ = Phase::kDone;
        return a;
      }
      const double limit = std::max(1.0, 3.0 * params_.backoff_distance / std::max(params_.backoff_speed, 1e-3));
      if (in_phase > limit) return fail("could not back off from the object");
      // Reversing: the rear sonars and bumpers may stop it (then the phase's time limit fails it).
      a.velocity = avoid(VelocityCommand{-params_.backoff_speed, 0.0}, perception.ranges, nav_.params()).command;
      return a;
    }
    case Phase::kDone:
      return a;
  }
  return a;
}

void Defuser::stop(TimePoint /*now*/) { phase_ = Phase::kDone; }

// --- AreaDivider -----------------------------------------------------------------------------

AreaDivider::AreaDivider(AreaDividerParams params) : params_(std::move(params)) {}

std::string AreaDivider::area_name(std::size_t index) {
  std::string s;
  std::size_t n = index + 1;
  while (n > 0) {
    const std::size_t r = (n - 1) % 26;
    s.insert(s.begin(), static_cast<char>('A' + r));
    n = (n - 1) / 26;
  }
  return s;
}

Result<void> AreaDivider::start(const reorg::Params& goal_params, TimePoint now) {
  auto area = polygon_param(goal_params, "area");
  if (!area) return std::unexpected(area.error());
  area_ = std::move(*area);
  since_ = now;
  done_ = false;
  return {};
}

Actions AreaDivider::step(TimePoint now, const Perception& perception) {
  Actions a;
  if (done_) return a;
  std::size_t count = 0;
  if (params_.areas > 0) {
    count = static_cast<std::size_t>(params_.areas);
  } else {
    // The team's announcements settle first (a patroller's Movement comes with its base's
    // handshake): count the capable patrollers team_wait_s after the start, not at once.
    if (seconds_between(since_, now) < params_.team_wait_s) return a;
    for (const auto& m : perception.team) {
      const bool capable = std::all_of(params_.patroller_requires.begin(), params_.patroller_requires.end(),
                                       [&](const std::string& c) {
                                         auto it = m.possesses.find(reorg::CapabilityId{c});
                                         return it != m.possesses.end() && it->second > 0.0;
                                       });
      if (capable) ++count;
    }
    if (count == 0) count = 1;
  }
  const auto strips = divide_vertical(area_, count);
  for (std::size_t i = 0; i < strips.size(); ++i) {
    Polygon strip;
    for (const auto& q : strips[i]) {
      if (strip.empty() || (strip.back() - q).norm() > 1e-9) strip.push_back(q);
    }
    if (strip.size() > 1 && (strip.front() - strip.back()).norm() <= 1e-9) strip.pop_back();
    a.events.push_back(RaisedEvent{reorg::EventClassId{"patrol"},
                                   reorg::Params{{"area_id", reorg::Value{area_name(i)}},
                                                 {"area", reorg::Value{to_model(strip)}}}});
  }
  a.outcome = Outcome::kAchieved;
  a.reason = fmt::format("{} areas", strips.size());
  done_ = true;
  return a;
}

void AreaDivider::stop(TimePoint /*now*/) { done_ = true; }

// --- factory --------------------------------------------------------------------------------

std::unique_ptr<RoleBehaviour> make_behaviour(const reorg::RoleId& role, const RobotConfig& config,
                                              const ObjectIds& ids) {
  const std::string& r = role.value();
  const NavigationParams& nav = config.navigation;
  if (r == kPatroller && config.patroller) return std::make_unique<Patroller>(*config.patroller, ids, nav);
  if (r == kMachineIdentifier && config.identifier) {
    return std::make_unique<MachineIdentifier>(*config.identifier, nav);
  }
  if (r == kDefuser && config.defuser && config.safe_zone) {
    return std::make_unique<Defuser>(*config.defuser, *config.safe_zone, nav);
  }
  if (r == kAreaDivider && config.area_divider) return std::make_unique<AreaDivider>(*config.area_divider);
  return nullptr;
}

}  // namespace cadre::bridge
