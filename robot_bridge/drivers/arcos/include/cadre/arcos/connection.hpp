// The client side of the ARCOS handshake as a stepped state machine: packets and time in, frames
// out. No I/O and no clock: BaseDriver feeds it; tests can drive it directly.
//
//   Connection c(ConnectionConfig{});
//   c.start(now);                                   // queues SYNC0
//   for (auto& p : packets) c.on_packet(p, now);
//   c.on_tick(now);                                 // timeouts
//   for (auto& f : c.take_output()) transport.write(f);
//   if (c.state() == LinkState::kConnected) ...     // c.identity(), c.params(), c.config()
//
// Sequence (notes §1.5): SYNC0 -> echo 0, SYNC1 -> echo 1, SYNC2 -> reply 2 carrying name, class,
// subtype (which picks the RobotParams; an unknown subtype fails with kNotFound) -> OPEN, PULSE,
// CONFIG request -> (CONFIG 0x20, or config_timeout, tolerated) -> ENABLE 1 and SONAR 1 as
// configured -> kConnected.
// Recovery: a SIP (0x32/0x33) during SYNC0-2 means the robot is still open from an earlier
// client: send CLOSE, wait close_wait, restart at SYNC0 (ARIA, p2os). Any other out-of-sequence
// reply, or step_timeout without the reply, restarts at SYNC0. After max_attempts restarts the
// state is kFailed with an error. `silent_tries()` counts consecutive restarts with nothing heard,
// which the driver uses to walk the serial baud fallback.
// Thread-safety: one thread. Determinism: output depends only on the inputs and the times given.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cadre/arcos/packet.hpp"
#include "cadre/arcos/robot_params.hpp"
#include "cadre/arcos/sip.hpp"
#include "cadre/arcos/time.hpp"

namespace cadre::arcos {

enum class LinkState { kIdle, kSync0, kSync1, kSync2, kClosingStale, kOpening, kConnected, kFailed };
[[nodiscard]] const char* to_string(LinkState s);

struct ConnectionConfig {
  Millis step_timeout{500};     // wait for each sync reply (p2os waits 200 ms; slow links need more)
  Millis close_wait{500};       // after CLOSE to a still-open robot
  Millis config_timeout{1000};  // ARIA waits up to 1 s for CONFIG
  int max_attempts = 10;        // handshake restarts before kFailed (ARIA gives up after > 10 silent)
  bool request_config = true;
  bool enable_motors = true;    // p2os never does; the bridge wants a moving robot
  bool enable_sonar = true;
};

class Connection {
 public:
  explicit Connection(ConnectionConfig config) : config_(config) {}

  void start(TimePoint now);   // from any state: back to SYNC0; attempts, identity, params reset
  void on_packet(const Packet& packet, TimePoint now);
  void on_tick(TimePoint now);
  // Queues STOP, ENABLE 0, CLOSE (ARIA's disconnect, p2os's Shutdown) and goes kIdle.
  void shutdown();
  [[nodiscard]] std::vector<std::vector<std::uint8_t>> take_output();

  [[nodiscard]] LinkState state() const { return state_; }
  [[nodiscard]] const std::optional<RobotIdentity>& identity() const { return identity_; }
  [[nodiscard]] const std::optional<RobotParams>& params() const { return params_; }
  [[nodiscard]] const std::optional<RobotConfig>& config() const { return robot_config_; }
  [[nodiscard]] const std::optional<Error>& failure() const { return failure_; }
  [[nodiscard]] int attempts() const { return attempts_; }
  [[nodiscard]] int silent_tries() const { return silent_tries_; }
  void reset_silent_tries() { silent_tries_ = 0; }
  [[nodiscard]] int stale_closes() const { return stale_closes_; }   // since construction
  // Human-readable notes (recoveries, guessed parameters), oldest first; taking clears them.
  [[nodiscard]] std::vector<std::string> take_notes();

 private:
  void send(std::vector<std::uint8_t> frame) { output_.push_back(std::move(frame)); }
  void enter(LinkState s, TimePoint now, Millis timeout);
  void restart(TimePoint now, const std::string& why);
  void finish_opening(TimePoint now);

  ConnectionConfig config_;
  LinkState state_ = LinkState::kIdle;
  TimePoint deadline_{};
  bool heard_since_restart_ = false;
  bool heard_while_opening_ = false;
  int attempts_ = 0;
  int silent_tries_ = 0;
  int stale_closes_ = 0;
  std::optional<RobotIdentity> identity_;
  std::optional<RobotParams> params_;
  std::optional<RobotConfig> robot_config_;
  std::optional<Error> failure_;
  std::vector<std::vector<std::uint8_t>> output_;
  std::vector<std::string> notes_;
};

}  // namespace cadre::arcos
