// robot_bridge/core health -> possesses: the table in health.hpp, by device, and the hysteresis.
#include <gtest/gtest.h>

#include "cadre/bridge/health.hpp"
#include "cadre/reorg/config/loader.hpp"

namespace cadre::bridge {
namespace {

using reorg::CapabilityId;

RobotConfig full_robot() {
  RobotConfig c;
  c.id = reorg::AgentId{"r"};
  c.devices.base = BaseDevice{};
  c.devices.camera = CameraDevice{};
  c.devices.can = CanDevice{"can0", 16, 17};
  c.software[CapabilityId{"AreaDivisionAlgorithm"}] = 1.0;
  return c;
}

HealthReadings healthy() {
  HealthReadings h;
  h.base = BaseHealth{true, false, false, false, 12.8};
  h.camera_score = 0.95;
  h.trace_detector = {true, false};
  h.gripper = {true, false};
  return h;
}

double value(const Possesses& p, std::string_view c) {
  auto it = p.find(CapabilityId{std::string{c}});
  return it == p.end() ? -1.0 : it->second;
}

struct Row {
  const char* name;
  void (*change)(HealthReadings&);
  const char* capability;
  double expected;
};

TEST(HealthModel, TheTable) {
  const Row rows[] = {
      {"healthy base", [](HealthReadings&) {}, "Movement", 1.0},
      {"disconnected base", [](HealthReadings& h) { h.base->connected = false; }, "Movement", 0.0},
      {"no base reading yet", [](HealthReadings& h) { h.base.reset(); }, "Movement", 0.0},
      {"E-stop", [](HealthReadings& h) { h.base->estop = true; }, "Movement", 0.0},
      {"left wheel stalled", [](HealthReadings& h) { h.base->left_stalled = true; }, "Movement", 0.3},
      {"battery half way down", [](HealthReadings& h) { h.base->battery_v = 11.0; }, "Movement", 0.5},
      {"battery empty", [](HealthReadings& h) { h.base->battery_v = 10.2; }, "Movement", 0.0},
      {"battery unknown", [](HealthReadings& h) { h.base->battery_v = 0.0; }, "Movement", 1.0},
      {"stalled and low", [](HealthReadings& h) { h.base->right_stalled = true; h.base->battery_v = 11.0; }, "Movement", 0.15},
      {"camera good", [](HealthReadings&) {}, "SuspiciousObjectDetection", 0.95},
      {"camera poor", [](HealthReadings& h) { h.camera_score = 0.5; }, "SuspiciousObjectDetection", 0.5},
      {"camera black", [](HealthReadings& h) { h.camera_score = 0.1; }, "SuspiciousObjectDetection", 0.0},
      {"no frame yet", [](HealthReadings& h) { h.camera_score.reset(); }, "SuspiciousObjectDetection", 0.0},
      {"trace detector alive", [](HealthReadings&) {}, "ExplosiveDeviceDetection", 1.0},
      {"trace detector silent", [](HealthReadings& h) { h.trace_detector.alive = false; }, "ExplosiveDeviceDetection", 0.0},
      {"trace detector fault", [](HealthReadings& h) { h.trace_detector.fault = true; }, "ExplosiveDeviceDetection", 0.0},
      {"gripper alive", [](HealthReadings&) {}, "ExplosiveDeviceDisposal", 1.0},
      {"gripper silent", [](HealthReadings& h) { h.gripper.alive = false; }, "ExplosiveDeviceDisposal", 0.0},
      {"gripper fault", [](HealthReadings& h) { h.gripper.fault = true; }, "ExplosiveDeviceDisposal", 0.0},
      {"comms up", [](HealthReadings&) {}, "Communication", 1.0},
      {"comms down", [](HealthReadings& h) { h.comms_quality = 0.0; }, "Communication", 0.0},
      {"software", [](HealthReadings&) {}, "AreaDivisionAlgorithm", 1.0},
  };
  const HealthModel model{full_robot()};
  for (const auto& row : rows) {
    HealthReadings h = healthy();
    row.change(h);
    EXPECT_NEAR(value(model.evaluate(h), row.capability), row.expected, 1e-9) << row.name;
  }
}

TEST(HealthModel, CapabilitiesWithoutTheirDeviceAreLeftOut) {
  RobotConfig patroller;
  patroller.devices.base = BaseDevice{};
  patroller.devices.camera = CameraDevice{};
  const auto p = HealthModel{patroller}.evaluate(healthy());
  EXPECT_EQ(p.size(), 3u);
  EXPECT_FALSE(p.contains(CapabilityId{"ExplosiveDeviceDetection"}));
  EXPECT_FALSE(p.contains(CapabilityId{"ExplosiveDeviceDisposal"}));
}

TEST(HealthModel, NamesAreTheIedOrganizationsCapabilities) {
  auto org = reorg::config::load_organization(std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml");
  ASSERT_TRUE(org.has_value()) << org.error().message;
  for (const auto& [cap, v] : HealthModel{full_robot()}.evaluate(healthy())) {
    const bool declared = std::any_of(org->capabilities.begin(), org->capabilities.end(),
                                      [&](const auto& c) { return c.id == cap; });
    EXPECT_TRUE(declared) << cap.value();
  }
}

TEST(HealthModel, UpdateReportsOnlyChangesBeyondTheHysteresis) {
  HealthModel model{full_robot()};
  HealthReadings h = healthy();
  ASSERT_TRUE(model.update(h).has_value()) << "the first call reports everything";
  h.camera_score = 0.9;  // jitter
  EXPECT_FALSE(model.update(h).has_value());
  h.camera_score = 0.8;  // 0.15 from the reported 0.95
  auto p = model.update(h);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(value(*p, "SuspiciousObjectDetection"), 0.8, 1e-12);
  h.camera_score = 0.85;
  EXPECT_FALSE(model.update(h).has_value());
  h.trace_detector.alive = false;  // a 0 is always reported
  p = model.update(h);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(value(*p, "ExplosiveDeviceDetection"), 0.0);
  EXPECT_NEAR(value(*p, "SuspiciousObjectDetection"), 0.8, 1e-12) << "unchanged values keep the reported one";
}

}  // namespace
}  // namespace cadre::bridge
