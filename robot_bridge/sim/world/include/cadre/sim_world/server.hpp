// SimServer: puts a World on real transports, in one thread with poll(). Per robot i (index in
// the world file):
//   base     TCP 127.0.0.1:(base_port + i), ARCOS; one client at a time, a new connection
//            replaces the old (a reconnecting bridge re-attaches);
//   CAN      <run_dir>/<robot>.can, Unix SOCK_SEQPACKET, one can_frame per record
//            (sim_client::connect_sim_can); a new connection replaces the old;
//   camera   <run_dir>/<robot>.camera, Unix SOCK_STREAM, frames in the framing of
//            sim_client/camera_framing.hpp at the world's camera rate; a frame is dropped, never
//            queued behind another, when the client has not read the previous one.
// Frames are rendered only while a camera client is connected, staggered across robots.
//
//   auto server = SimServer::create(world, ServerConfig{.run_dir = "/tmp/cadre-sim"});
//   int code = (*server)->run(STDIN_FILENO, stdout, stop_flag, [] { return Clock::now(); });
//
// run(): ticks the world every `tick` (poll() waits on every socket with the time left to the
// next tick), reads one command per line from `in_fd` and answers it on `out` (World::command;
// `quit` answers "ok quit" and returns 0), prints a status JSON line every `status_period`
// (0 = never) and returns 0 when `stop` becomes non-zero (a signal handler's flag; the signal
// makes poll() return early). End of input is not quit: the simulator keeps running.
// On startup create() prints nothing; run() first prints one line "ready {json}" naming every
// robot's port and paths. The destructor closes every socket and removes the socket files.
// Only loopback: the TCP listeners bind 127.0.0.1. Thread-safety: one thread.
#pragma once

#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/sim_world/world.hpp"

namespace cadre::sim_world {

struct ServerConfig {
  std::string run_dir = "/tmp/cadre-sim";
  int base_port = 8101;
  std::chrono::milliseconds tick{20};
  std::chrono::milliseconds status_period{0};   // 0: no periodic status
  int jpeg_quality = 85;
  // Simulated seconds per real second of the clock run() is given (cadre-sim --time-scale): tick,
  // status_period and the World's own periods are simulated time; only poll()'s wait is real.
  double time_scale = 1.0;
};

struct RobotEndpoints {
  std::string robot;
  std::optional<int> tcp_port;             // the base
  std::optional<std::string> can_path;     // trace detector and/or gripper
  std::optional<std::string> camera_path;
};

class SimServer {
 public:
  // Creates run_dir if needed, binds and listens on every endpoint (kIo naming the one that
  // failed, e.g. a port in use; kInvalidInput for a socket path over 107 bytes or a bad port).
  [[nodiscard]] static Result<std::unique_ptr<SimServer>> create(World& world, ServerConfig config);
  ~SimServer();
  SimServer(const SimServer&) = delete;
  SimServer& operator=(const SimServer&) = delete;

  [[nodiscard]] const std::vector<RobotEndpoints>& endpoints() const;
  [[nodiscard]] std::string ready_json() const;

  // Building blocks of run(), for tests that drive time themselves:
  // waits up to `max_wait` for socket activity and handles it (accepts, hang-ups, camera writes).
  void poll_io(std::chrono::milliseconds max_wait);
  // Steps the world to `now` and queues the camera frames that are due.
  void tick(TimePoint now);

  [[nodiscard]] int run(int in_fd, std::FILE* out, const volatile std::sig_atomic_t& stop,
                        const std::function<TimePoint()>& clock);

  struct Impl;

 private:
  explicit SimServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::sim_world
