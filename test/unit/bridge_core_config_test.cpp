// robot_bridge/core robot config loader: the shipped files, and errors with file:line:col.
#include <gtest/gtest.h>

#include "cadre/bridge/robot_config.hpp"
#include "cadre/reorg/config/loader.hpp"

namespace cadre::bridge {
namespace {

const std::string kSrc = CADRE_SOURCE_DIR;

const reorg::Organization& ied() {
  static const reorg::Organization org = [] {
    auto o = reorg::config::load_organization(kSrc + "/config/organizations/ied.yaml");
    EXPECT_TRUE(o.has_value());
    return *o;
  }();
  return org;
}

std::string error_of(const std::string& yaml, bool with_org = true) {
  auto r = parse_robot_config(yaml, "robot.yaml", with_org ? &ied() : nullptr);
  EXPECT_FALSE(r.has_value()) << yaml;
  return r ? std::string{} : r.error().message;
}

TEST(RobotConfig, ShippedRobotsLoadAgainstTheIedOrganization) {
  for (const char* name : {"patroller", "identifier", "defuser"}) {
    auto r = load_robot_config(kSrc + "/config/robots/" + name + ".yaml", &ied());
    ASSERT_TRUE(r.has_value()) << r.error().message;
  }
  auto p = *load_robot_config(kSrc + "/config/robots/patroller.yaml", &ied());
  EXPECT_EQ(p.id.value(), "patroller-1");
  ASSERT_TRUE(p.devices.base);
  EXPECT_EQ(p.devices.base->transport, BaseDevice::Transport::kTcp);
  EXPECT_EQ(p.devices.base->host, "127.0.0.1");
  EXPECT_EQ(p.devices.base->port, 8101);
  ASSERT_TRUE(p.patroller);
  EXPECT_DOUBLE_EQ(p.patroller->sweep_width, 2.0);
  EXPECT_EQ(p.rate_hz(reorg::RoleId{"Patroller"}), 10.0);
  EXPECT_FALSE(p.rate_hz(reorg::RoleId{"Defuser"}).has_value());

  auto i = *load_robot_config(kSrc + "/config/robots/identifier.yaml", &ied());
  EXPECT_EQ(i.devices.base->transport, BaseDevice::Transport::kSerial);
  EXPECT_EQ(i.devices.base->serial_path, "/dev/ttyS0");
  EXPECT_TRUE(i.devices.has_trace_detector());
  EXPECT_FALSE(i.devices.has_gripper());

  auto d = *load_robot_config(kSrc + "/config/robots/defuser.yaml", &ied());
  ASSERT_TRUE(d.safe_zone);
  EXPECT_EQ(d.safe_zone->center, Eigen::Vector2d(18.25, 1.75));  // config/worlds/ied-lab.yaml's safe zone
  EXPECT_EQ(d.safe_zone->radius, 1.0);
  EXPECT_TRUE(d.defuser && d.identifier && d.area_divider);
  EXPECT_EQ(d.defuser->approaches, 3);
  EXPECT_EQ(d.defuser->grip_attempts, 2);
  ASSERT_TRUE(d.devices.can);
  EXPECT_EQ(d.devices.can->heartbeat_grace_s, 2.0);
  EXPECT_EQ(d.software.at(reorg::CapabilityId{"AreaDivisionAlgorithm"}), 1.0);
}

TEST(RobotConfig, UnknownKeyIsNamedWithLineAndColumn) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\nrobts: 3\n");
  EXPECT_NE(e.find("robot.yaml:3:1: error:"), std::string::npos) << e;
  EXPECT_NE(e.find("robts"), std::string::npos) << e;
}

TEST(RobotConfig, UnknownAgentTypeSuggestsTheClosest) {
  const auto e = error_of("robot: r1\nagent_types: [Patroler]\n");
  EXPECT_NE(e.find("robot.yaml:2:15: error: unknown agent type 'Patroler'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'Patroller'"), std::string::npos) << e;
}

TEST(RobotConfig, MalformedTcpAddress) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\ndevices:\n  base: {tcp: \"localhost\"}\n");
  EXPECT_NE(e.find("robot.yaml:4:15: error: the TCP address 'localhost' is not host:port"), std::string::npos) << e;
}

TEST(RobotConfig, BaseNeedsExactlyOneTransport) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\ndevices:\n  base: {serial: /dev/ttyS0, tcp: \"h:1\"}\n");
  EXPECT_NE(e.find("robot.yaml:4:9: error:"), std::string::npos) << e;
  EXPECT_NE(e.find("exactly one"), std::string::npos) << e;
}

TEST(RobotConfig, ARoleNeedsItsDevices) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\ndevices:\n  base: {tcp: \"h:1\"}\nroles:\n  Patroller: {}\n");
  EXPECT_NE(e.find("robot.yaml:6:3: error: role 'Patroller' needs a camera"), std::string::npos) << e;
}

TEST(RobotConfig, UnknownRoleSuggestsTheClosest) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\nroles:\n  Patroler: {}\n", false);
  EXPECT_NE(e.find("robot.yaml:4:3: error: unknown role behaviour 'Patroler'"), std::string::npos) << e;
  const auto console = error_of("robot: r1\nagent_types: [Patroller]\nroles:\n  HumanIdentifier: {}\n");
  EXPECT_NE(console.find("unknown role behaviour 'HumanIdentifier'"), std::string::npos) << console;
}

TEST(RobotConfig, OutOfRangeAndContradictoryValues) {
  const std::string head =
      "robot: r1\nagent_types: [Identifier]\ndevices:\n  base: {tcp: \"h:1\"}\n  can: {interface: can0, trace_detector: 16}\n";
  const auto rate = error_of(head + "roles:\n  MachineIdentifier: {rate_hz: 0}\n");
  EXPECT_NE(rate.find("robot.yaml:7:32: error: 'rate_hz' of role 'MachineIdentifier' is '0', which is out of range"),
            std::string::npos)
      << rate;
  const auto thresholds = error_of(head + "roles:\n  MachineIdentifier: {defuse_ppb: 40, inert_ppb: 50}\n");
  EXPECT_NE(thresholds.find("robot.yaml:7:22: error:"), std::string::npos) << thresholds;
  EXPECT_NE(thresholds.find("inert_ppb < defuse_ppb"), std::string::npos) << thresholds;
  const auto node = error_of("robot: r1\nagent_types: [Identifier]\ndevices:\n  can: {interface: can0, trace_detector: 200}\n");
  EXPECT_NE(node.find("robot.yaml:4:42: error:"), std::string::npos) << node;
  EXPECT_EQ(node.find("no payload node"), std::string::npos) << "one problem, one line: " << node;
}

// The Defuser's re-approaches and the CAN nodes' heartbeat grace (issue 13): read, defaulted, bounded.
TEST(RobotConfig, DefuserApproachesAndCanHeartbeatGrace) {
  const std::string head =
      "robot: d1\nagent_types: [Defuser]\nsafe_zone: {center: [0, 0], radius: 1}\ndevices:\n  base: {tcp: "
      "\"127.0.0.1:8101\"}\n";
  auto r = parse_robot_config(head + "  can: {interface: can0, gripper: 17, heartbeat_grace_s: 0.5}\nroles:\n  Defuser: "
                                     "{approaches: 5, face_tolerance: 0.1}\n",
                              "robot.yaml", &ied());
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->defuser->approaches, 5);
  EXPECT_EQ(r->defuser->face_tolerance, 0.1);
  EXPECT_EQ(r->devices.can->heartbeat_grace_s, 0.5);
  auto defaults = parse_robot_config(head + "  can: {interface: can0, gripper: 17}\nroles:\n  Defuser: {}\n",
                                     "robot.yaml", &ied());
  ASSERT_TRUE(defaults.has_value()) << defaults.error().message;
  EXPECT_EQ(defaults->defuser->approaches, 3);
  EXPECT_EQ(defaults->devices.can->heartbeat_grace_s, 2.0);
  EXPECT_NE(error_of(head + "  can: {interface: can0, gripper: 17, heartbeat_grace_s: 61}\n").find("heartbeat_grace_s"),
            std::string::npos);
  EXPECT_NE(error_of(head + "  can: {interface: can0, gripper: 17}\nroles:\n  Defuser: {approaches: 0}\n")
                .find("approaches"),
            std::string::npos);
}

TEST(RobotConfig, QuotedNumberIsNotANumber) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller]\nhealth: {stall_factor: '0.3'}\n");
  EXPECT_NE(e.find("robot.yaml:3:24: error:"), std::string::npos) << e;
}

TEST(RobotConfig, MissingFileIsAnIoError) {
  auto r = load_robot_config(kSrc + "/config/robots/no-such-robot.yaml");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
}

TEST(RobotConfig, YamlSyntaxErrorHasALocation) {
  const auto e = error_of("robot: r1\nagent_types: [Patroller\n");
  EXPECT_NE(e.find("robot.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("error:"), std::string::npos) << e;
}

}  // namespace
}  // namespace cadre::bridge
