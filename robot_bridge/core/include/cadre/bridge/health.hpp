// Device health -> possesses: the capability values a robot announces with its agent state
// (architecture: "a stalled base lowers Movement, a silent detector node zeroes Explosive Device
// Detection, a black camera zeroes Suspicious Object Detection").
//
//   HealthModel model{robot_config};
//   HealthReadings h{.base = BaseHealth{.connected = true, .battery_v = 12.6}, .camera_score = 0.97};
//   Possesses p = model.evaluate(h);           // the raw table, pure
//   if (auto changed = model.update(h)) publish(*changed);   // with hysteresis
//
// The table (capability names as in config/organizations/ied.yaml):
//   Communication             comms_quality (1 while the bridge's DDS participant is up), for every robot
//   Movement                  base configured: 0 unless connected; 0 on E-stop; x stall_factor while a
//                             wheel is stalled; x a battery factor, 1 at or above battery_low_v falling
//                             linearly to 0 at battery_empty_v (an unknown voltage, 0, counts as full)
//   SuspiciousObjectDetection camera configured: its health score in [0, 1]; 0 below camera_min_score
//   ExplosiveDeviceDetection  trace-detector node configured: 1 when its heartbeat is alive and it reports
//                             no fault, else 0
//   ExplosiveDeviceDisposal   gripper node configured: 1 when alive and without fault, else 0
//   software capabilities     their configured constant (AreaDivisionAlgorithm on a robot that divides)
// A capability whose device the robot does not have is left out (OMACS: unlisted means 0).
// update() re-reports a value only when it moved by at least `hysteresis` from the last reported
// one, or reached exactly 0 or 1, so camera-score jitter does not make the organization
// reorganize at every frame; the first call reports everything. Deterministic (ordered map).
// Thread-safety: none (one owner).
#pragma once

#include <map>
#include <optional>

#include "cadre/bridge/robot_config.hpp"
#include "cadre/reorg/ids.hpp"

namespace cadre::bridge {

using Possesses = std::map<reorg::CapabilityId, double>;

struct BaseHealth {
  bool connected = false;
  bool left_stalled = false;
  bool right_stalled = false;
  bool estop = false;
  double battery_v = 0.0;  // 0: unknown
};

struct NodeHealthReading {
  bool alive = false;
  bool fault = false;
};

struct HealthReadings {
  std::optional<BaseHealth> base;              // nullopt: no reading yet (treated as disconnected)
  std::optional<double> camera_score;          // nullopt: no frame yet (0)
  NodeHealthReading trace_detector;
  NodeHealthReading gripper;
  double comms_quality = 1.0;                  // [0, 1]
};

class HealthModel {
 public:
  explicit HealthModel(const RobotConfig& config);

  // The table above; every value in [0, 1].
  [[nodiscard]] Possesses evaluate(const HealthReadings& readings) const;
  // The whole table when any value changed enough to be re-reported (see above), else nullopt.
  [[nodiscard]] std::optional<Possesses> update(const HealthReadings& readings);
  [[nodiscard]] const Possesses& reported() const { return reported_; }

 private:
  HealthParams params_;
  bool has_base_ = false;
  bool has_camera_ = false;
  bool has_trace_ = false;
  bool has_gripper_ = false;
  Possesses software_;
  Possesses reported_;
  bool first_ = true;
};

}  // namespace cadre::bridge
