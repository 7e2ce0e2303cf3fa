#include "cadre/bridge/health.hpp"

#include <algorithm>
#include <cmath>

namespace cadre::bridge {

namespace {
double unit(double x) { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0; }
reorg::CapabilityId cap(std::string_view name) { return reorg::CapabilityId{std::string{name}}; }
}  // namespace

HealthModel::HealthModel(const RobotConfig& config)
    : params_(config.health),
      has_base_(config.devices.base.has_value()),
      has_camera_(config.devices.camera.has_value()),
      has_trace_(config.devices.has_trace_detector()),
      has_gripper_(config.devices.has_gripper()),
      software_(config.software) {}

Possesses HealthModel::evaluate(const HealthReadings& h) const {
  Possesses p = software_;
  p[cap(kCommunication)] = unit(h.comms_quality);
  if (has_base_) {
    double m = 0.0;
    if (h.base && h.base->connected && !h.base->estop) {
      m = 1.0;
      if (h.base->left_stalled || h.base->right_stalled) m *= params_.stall_factor;
      const double v = h.base->battery_v;
      if (v > 0.0 && v < params_.battery_low_v) {
        const double span = params_.battery_low_v - params_.battery_empty_v;
        m *= span > 0.0 ? unit((v - params_.battery_empty_v) / span) : 0.0;
      }
    }
    p[cap(kMovement)] = unit(m);
  }
  if (has_camera_) {
    const double s = unit(h.camera_score.value_or(0.0));
    p[cap(kSuspiciousObjectDetection)] = s < params_.camera_min_score ? 0.0 : s;
  }
  if (has_trace_) {
    p[cap(kExplosiveDeviceDetection)] = h.trace_detector.alive && !h.trace_detector.fault ? 1.0 : 0.0;
  }
  if (has_gripper_) {
    p[cap(kExplosiveDeviceDisposal)] = h.gripper.alive && !h.gripper.fault ? 1.0 : 0.0;
  }
  return p;
}

std::optional<Possesses> HealthModel::update(const HealthReadings& readings) {
  Possesses now = evaluate(readings);
  bool changed = first_;
  Possesses next = reported_;
  for (const auto& [c, v] : now) {
    auto it = reported_.find(c);
    const bool edge = (v == 0.0 || v == 1.0);
    if (it == reported_.end() || std::abs(it->second - v) >= params_.hysteresis - 1e-12 ||
        (edge && it->second != v)) {
      next[c] = v;
      changed = true;
    }
  }
  first_ = false;
  if (!changed) return std::nullopt;
  reported_ = std::move(next);
  return reported_;
}

}  // namespace cadre::bridge
