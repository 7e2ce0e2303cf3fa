// ScaledClock: the robot's simulated time when the world runs faster (or slower) than real time
// (cadre-sim --time-scale S, as Gazebo's real-time factor): simulated = origin + S x (real - origin).
// Every timing rule of the bridge's roles and navigation (role periods, recovery timers, no-progress
// and back-off times, identification and gripper timeouts, the camera health window, the ages of
// trace readings) is written in seconds of the world the robot moves in, so the bridge hands its
// roles simulated time; what talks to real processes (DDS liveliness leases, the outbox's resends,
// the ARCOS link's keep-alive and reconnect, the loop period) stays real time.
//
//   ScaledClock clock{3.0, Clock::now()};            // scale 3: 3 simulated seconds per real second
//   TimePoint sim = clock.at(Clock::now());          // hand this to RoleControl::tick, set_assignments
//   double age_real = clock.real_seconds(0.5);       // a 0.5 s simulated window is 0.167 s real
//
// Scale 1 is the identity (at(t) == t exactly). The scale must be finite and > 0 (make() checks;
// the constructor clamps a bad scale to 1). Exact to the nanosecond for runs of months (the
// elapsed real time is scaled in double). Pure: the caller reads the real clock. Thread-safety: const
// members from any thread.
#pragma once

#include <cmath>

#include "cadre/bridge/role_behaviour.hpp"
#include "cadre/common/error.hpp"

namespace cadre::bridge {

class ScaledClock {
 public:
  ScaledClock() = default;
  ScaledClock(double scale, TimePoint origin) : scale_(valid(scale) ? scale : 1.0), origin_(origin) {}
  // kInvalidInput unless 0 < scale and finite.
  [[nodiscard]] static Result<ScaledClock> make(double scale, TimePoint origin) {
    if (!valid(scale)) return fail(ErrorCode::kInvalidInput, "time scale {} is not a number > 0", scale);
    return ScaledClock{scale, origin};
  }

  // The simulated time at real time `real`.
  [[nodiscard]] TimePoint at(TimePoint real) const {
    if (scale_ == 1.0) return real;
    const std::chrono::duration<double, std::nano> elapsed = real - origin_;
    return origin_ + std::chrono::duration_cast<Clock::duration>(elapsed * scale_);
  }
  // A span of simulated seconds in real seconds (and back).
  [[nodiscard]] double real_seconds(double simulated_s) const { return simulated_s / scale_; }
  [[nodiscard]] double simulated_seconds(double real_s) const { return real_s * scale_; }
  [[nodiscard]] double scale() const { return scale_; }
  [[nodiscard]] TimePoint origin() const { return origin_; }

 private:
  static bool valid(double s) { return std::isfinite(s) && s > 0.0; }
  double scale_ = 1.0;
  TimePoint origin_{};
};

}  // namespace cadre::bridge
