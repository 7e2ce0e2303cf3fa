// cadre-sim: a 2-D world with simulated P3-AT bases, CAN payloads and cameras on loopback TCP and
// Unix sockets, for unchanged bridges. Flags and the stdin protocol: robot_bridge/sim/README.md.
#include <csignal>
#include <cstdio>
#include <unistd.h>

#include <CLI/CLI.hpp>

#include "cadre/sim_world/server.hpp"
#include "cadre/sim_world/world.hpp"
#include "cadre/sim_world/world_spec.hpp"

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  using namespace cadre::sim_world;
  CLI::App app{
      "cadre-sim: a 2-D world of simulated P3-AT robots for unchanged cadre bridges.\n"
      "Robot i of the world file serves ARCOS on TCP 127.0.0.1:(base-port + i), its CAN payload nodes on\n"
      "RUN-DIR/ROBOT.can (Unix seqpacket) and camera frames on RUN-DIR/ROBOT.camera (Unix stream).\n"
      "stdin, one command a line, each answered 'ok ...' or 'error ...' on stdout: kill|revive ROBOT,\n"
      "stall|unstall ROBOT, silence|unsilence ROBOT trace|gripper, blackout|unblackout ROBOT,\n"
      "cut|uncut ROBOT, status, quit. The first stdout line is 'ready {json}' with every endpoint.\n"
      "--time-scale S runs the world S times faster than real time (SIP period, watchdog, motion, camera\n"
      "rate, --tick-ms and --status-ms are simulated time), as Gazebo's real-time factor.\n"
      "Exit: 0 on quit, SIGTERM or SIGINT; 1 if a socket cannot be opened; 2 on a bad flag or world file."};
  std::string world_file;
  ServerConfig cfg;
  int tick_ms = 20;
  int status_ms = 0;
  double time_scale = 1.0;
  double camera_rate_hz = 0.0;
  app.add_option("--world", world_file, "world file (config/worlds/*.yaml)")->required();
  app.add_option("--run-dir", cfg.run_dir, "directory for the Unix sockets")->capture_default_str();
  app.add_option("--base-port", cfg.base_port, "TCP port of robot 0; robot i uses base-port + i")
      ->capture_default_str()->check(CLI::Range(1, 65535));
  app.add_option("--tick-ms", tick_ms, "simulation step, ms")->capture_default_str()->check(CLI::Range(1, 1000));
  app.add_option("--status-ms", status_ms, "print a status JSON line this often, ms (0 = never)")
      ->capture_default_str()->check(CLI::Range(0, 3'600'000));
  app.add_option("--time-scale", time_scale, "simulated seconds per real second (1: real time)")
      ->capture_default_str()->check(CLI::Range(0.1, 10.0));
  app.add_option("--camera-rate-hz", camera_rate_hz,
                 "every camera's frame rate, simulated time (default: the world file's camera rate_hz)")
      ->check(CLI::Range(0.1, 60.0));
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "cadre-sim: %s (see --help)\n", e.what());
    return 2;
  }
  cfg.tick = std::chrono::milliseconds(tick_ms);
  cfg.status_period = std::chrono::milliseconds(status_ms);
  cfg.time_scale = time_scale;

  auto spec = load_world_file(world_file);
  if (!spec) {
    const auto& m = spec.error().message;
    std::fprintf(stderr, "cadre-sim: %s\n", m.substr(0, m.find('\n')).c_str());
    return 2;
  }
  if (camera_rate_hz > 0.0) spec->camera.rate_hz = camera_rate_hz;
  World world(std::move(*spec), Clock::now());   // t0 below is taken after: scaled time never precedes it
  auto server = SimServer::create(world, cfg);
  if (!server) {
    std::fprintf(stderr, "cadre-sim: %s\n", server.error().message.c_str());
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;   // no SA_RESTART: poll() returns at once
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  // Simulated time: t0 + (real time since t0) * time_scale.
  const TimePoint t0 = Clock::now();
  return (*server)->run(STDIN_FILENO, stdout, g_stop, [t0, time_scale] {
    const auto real = std::chrono::duration<double, std::nano>(Clock::now() - t0);
    return t0 + std::chrono::duration_cast<Clock::duration>(real * time_scale);
  });
}
