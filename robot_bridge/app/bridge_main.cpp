// cadre-bridge: one robot's Execution Component (robot_bridge/app Bridge). Flags -> Bridge::create
// (robot config, organization, devices, DDS) -> READY=1 -> loop until SIGTERM/SIGINT.
// Exit codes: 0 stopped by a signal, 1 DDS or outbox failure while running, 2 bad flags or config,
// a state dir that cannot be created or written, an outbox state in use by another bridge, or a
// device that cannot be opened at all (a missing CAN interface, camera or sim socket).
#include <atomic>
#include <csignal>
#include <cstdlib>

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <systemd/sd-daemon.h>

#include "cadre/bridge_app/bridge.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }
}  // namespace

int main(int argc, char** argv) {
  cadre::bridge_app::BridgeOptions o;
  std::string base, can, camera, pose, map;
  CLI::App app{"cadre-bridge: one robot's Execution Component: drives its P3-AT base (ARCOS), CAN payload\n"
               "nodes and camera, plays the roles the organization assigns it, raises their events."};
  app.add_option("--robot", o.robot_config, "robot config (config/robots/*.yaml)")->required();
  app.add_option("--org", o.org, "organization file (config/organizations/*.yaml)")->required();
  app.add_option("--id", o.agent_id, "agent id (default: the robot config's)");
  app.add_option("--base", base, "base: HOST:PORT (TCP: cadre-sim, MobileSim) or a serial device");
  app.add_option("--can", can, "CAN payload bus: an interface (can0), sim:PATH (cadre-sim), or none");
  app.add_option("--camera", camera, "camera: /dev/videoN, a video file, sim:PATH (cadre-sim), or none");
  app.add_option("--map", map,
                 "the known map: a world file (config/worlds/*.yaml; its area and on-map obstacles) instead of\n"
                 "the robot config's navigation.map, or none");
  app.add_option("--start-pose", pose, "x,y,theta (m, m, rad): where odometry starts in the world")
      ->default_str("0,0,0");
  app.add_option("--state-dir", o.state_dir,
                 "folder of the outbox state (incarnation, sequence numbers, unacknowledged events); it must\n"
                 "survive a reboot (systemd: StateDirectory=cadre); created if missing")
      ->capture_default_str();
  app.add_option("--state-file", o.state_file,
                 "the outbox state file (default: the robot config's state_file, else <id>.outbox.json);\n"
                 "relative: under --state-dir");
  app.add_option("--domain", o.domain_id, "DDS domain id (the Cyclone config comes from CYCLONEDDS_URI)")
      ->capture_default_str()->check(CLI::Range(0u, 232u));
  app.add_option("--lease-ms", o.lease_ms, "liveliness lease")->capture_default_str()
      ->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--tick-ms", o.tick_ms, "loop period, real time (at --time-scale S a tick is S x this simulated)")
      ->capture_default_str()
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1000}));
  app.add_option("--time-scale", o.time_scale,
                 "simulated seconds per real second, as cadre-sim --time-scale (1: a real robot). The roles'\n"
                 "rates, navigation recovery timers (stalled, blocked, no progress, back-off), role timeouts\n"
                 "(approach, sampling, gripper) and trace and sonar ages hold in simulated time; the loop period\n"
                 "(--tick-ms), the liveliness lease, event resends, the base link's keep-alive and reconnect, CAN\n"
                 "heartbeats and the camera's freshness stay real time")
      ->capture_default_str()->check(CLI::Range(0.01, 100.0));
  app.footer("Exit codes: 0 stopped by SIGTERM/SIGINT, 1 DDS or outbox failure while running, 2 bad flags,\n"
             "config, state dir or device. Example (with cadre-sim running):\n"
             "  cadre-bridge --robot config/robots/patroller.yaml --org config/organizations/ied.yaml \\\n"
             "    --id patroller-1 --base 127.0.0.1:8101 --camera sim:/tmp/cadre-sim/patroller-1.camera \\\n"
             "    --state-dir /var/lib/cadre");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    fmt::print(stderr, "cadre-bridge: {} (see --help)\n", e.what());
    return 2;
  }
  if (!base.empty()) o.base = base;
  if (!can.empty()) o.can = can;
  if (!camera.empty()) o.camera = camera;
  if (!map.empty()) o.map = map;
  if (!pose.empty() && std::sscanf(pose.c_str(), "%lf,%lf,%lf", &o.start_x, &o.start_y, &o.start_theta) != 3) {
    fmt::print(stderr, "cadre-bridge: --start-pose '{}': expected x,y,theta\n", pose);
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  auto bridge = cadre::bridge_app::Bridge::create(std::move(o));
  if (!bridge) {
    fmt::print(stderr, "cadre-bridge: {}\n", bridge.error().message);
    return 2;
  }
  (void)sd_notify(0, "READY=1");
  const bool watchdog = std::getenv("WATCHDOG_USEC") != nullptr;
  auto ok = (*bridge)->run(g_stop, [watchdog] {
    if (watchdog) (void)sd_notify(0, "WATCHDOG=1");
  });
  (void)sd_notify(0, "STOPPING=1");
  if (!ok) {
    fmt::print(stderr, "cadre-bridge: {}\n", ok.error().message);
    return 1;
  }
  return 0;
}
