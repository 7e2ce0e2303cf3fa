#include "cadre/arcos/base_driver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "cadre/arcos/commands.hpp"

namespace cadre::arcos {

BaseDriver::BaseDriver(DriverConfig config, TransportFactory factory)
    : config_(config), factory_(std::move(factory)), connection_(config.connection), backoff_(config.backoff_initial) {}

Result<void> BaseDriver::connect(TimePoint now) {
  wanted_ = true;
  next_open_ = now;
  open_link(now);
  if (!transport_) return fail(ErrorCode::kIo, "{}", state_.last_error);
  return {};
}

void BaseDriver::open_link(TimePoint now) {
  auto t = factory_();
  if (!t) {
    state_.last_error = t.error().message;
    events_.push_back(fmt::format("open failed: {}; retry in {} ms", t.error().message, backoff_.count()));
    next_open_ = now + backoff_;
    backoff_ = std::min(backoff_ * 2, config_.backoff_max);
    return;
  }
  transport_ = std::move(*t);
  baud_index_ = 0;
  decoder_.reset();
  pending_.clear();
  odometry_.reset();
  last_rx_ = now;
  last_sent_command_.reset();
  last_sent_values_.reset();
  connection_.start(now);
  state_.link = connection_.state();
  events_.push_back(fmt::format("opened {}; syncing", transport_->describe()));
  flush(now);
}

void BaseDriver::lose_link(TimePoint now, const std::string& why) {
  if (!transport_) return;
  ++state_.links_lost;
  state_.last_error = why;
  state_.connected = false;
  state_.link = LinkState::kIdle;
  events_.push_back(fmt::format("link lost: {}; reopening in {} ms", why, backoff_.count()));
  transport_.reset();
  next_open_ = now + backoff_;
  backoff_ = std::min(backoff_ * 2, config_.backoff_max);
}

void BaseDriver::step(TimePoint now) {
  if (!wanted_) return;
  if (!transport_) {
    if (now >= next_open_) open_link(now);
    if (!transport_) return;
  }
  // Read what is there.
  std::array<std::uint8_t, 512> buf{};
  for (int i = 0; i < 64; ++i) {
    auto n = transport_->read(buf, i == 0 ? config_.read_timeout : Millis{0});
    if (!n) {
      lose_link(now, n.error().message);
      return;
    }
    if (*n == 0) break;
    decoder_.feed(std::span(buf).first(*n));
  }
  while (auto r = decoder_.next()) {
    if (!*r) {
      events_.push_back(r->error().message);
      continue;
    }
    const Packet& p = **r;
    last_rx_ = now;
    connection_.on_packet(p, now);
    const auto link = connection_.state();
    if (is_standard_sip(p.type) && (link == LinkState::kOpening || link == LinkState::kConnected)) {
      auto sip = parse_sip(p);
      if (sip) handle_sip(*sip, now);
      else events_.push_back("SIP ignored: " + sip.error().message);
    }
  }
  state_.decoder = decoder_.stats();
  connection_.on_tick(now);
  for (auto& note : connection_.take_notes()) events_.push_back(std::move(note));
  if (connection_.state() == LinkState::kFailed) {
    const std::string why = connection_.failure() ? connection_.failure()->message : "handshake failed";
    flush(now);
    lose_link(now, why);
    return;
  }
  // Serial baud fallback while nothing answers.
  if (transport_->is_serial() && connection_.silent_tries() >= config_.tries_per_baud) {
    baud_index_ = (baud_index_ + 1) % kBaudFallback.size();
    if (auto r = transport_->set_baud(kBaudFallback[baud_index_]); !r) events_.push_back(r.error().message);
    else events_.push_back(fmt::format("no answer; trying {} baud", kBaudFallback[baud_index_]));
    connection_.reset_silent_tries();
  }
  const bool was_connected = state_.connected;
  state_.link = connection_.state();
  state_.connected = state_.link == LinkState::kConnected;
  state_.identity = connection_.identity();
  if (state_.connected && !was_connected) {
    ++state_.connects;
    backoff_ = config_.backoff_initial;
    events_.push_back(fmt::format("connected to {} ({} {})", state_.identity->name, state_.identity->robot_class,
                                  state_.identity->subtype));
    last_enable_ = now;
  }
  if (state_.connected) {
    if (now - last_rx_ > config_.link_timeout) {
      flush(now);
      lose_link(now, fmt::format("no packet for {} ms", std::chrono::duration_cast<Millis>(now - last_rx_).count()));
      return;
    }
    watchdog(now);
  } else if (state_.link == LinkState::kOpening || state_.link == LinkState::kConnected) {
    // nothing: the handshake drives the output
  }
  flush(now);
}

void BaseDriver::handle_sip(const StandardSip& sip, TimePoint now) {
  const RobotParams& params = *connection_.params();
  if (!odometry_) odometry_.emplace(params);
  odometry_->update(sip.x, sip.y, sip.theta);
  const Eigen::Vector3d& p = odometry_->pose();
  state_.pose = {p.x() / 1000.0, p.y() / 1000.0, p.z()};
  const double left = sip.left_vel * params.vel_conv, right = sip.right_vel * params.vel_conv;   // mm/s
  const double w = sip.rot_vel ? *sip.rot_vel * 0.1 * std::numbers::pi / 180.0 : (right - left) / 2.0 * params.diff_conv;
  state_.velocity = {(left + right) / 2000.0, w};
  if (state_.sonar.size() < static_cast<std::size_t>(params.sonar_count)) {
    state_.sonar.resize(static_cast<std::size_t>(params.sonar_count));
  }
  for (const auto& s : sip.sonars) {
    if (s.number < state_.sonar.size()) state_.sonar[s.number] = SonarRange{s.range * params.range_conv / 1000.0, now};
  }
  state_.front_bumpers = sip.front_bumpers();
  state_.rear_bumpers = sip.rear_bumpers();
  state_.left_stalled = sip.left_stalled();
  state_.right_stalled = sip.right_stalled();
  state_.estop = sip.estop();
  state_.motors_enabled = sip.motors_enabled();
  state_.battery_v = sip.battery_x10 ? *sip.battery_x10 / 10.0 : sip.battery / 10.0;
  state_.last_sip = now;
  ++state_.sips;
}

void BaseDriver::set_velocity(double v, double w, TimePoint now) {
  command_ = std::pair{v, w};
  command_time_ = now;
}

void BaseDriver::clear_command(TimePoint) { command_.reset(); }

void BaseDriver::watchdog(TimePoint now) {
  const RobotParams& params = *connection_.params();
  double max_v = params.max_velocity, max_w = params.max_rot_velocity;   // mm/s, deg/s
  if (const auto& c = connection_.config(); c && c->trans_vel_max > 0 && c->rot_vel_max > 0) {
    max_v = std::min(max_v, static_cast<double>(c->trans_vel_max));
    max_w = std::min(max_w, static_cast<double>(c->rot_vel_max));
  }
  const bool fresh = command_ && now - command_time_ <= config_.command_max_age && !state_.estop;
  int vel = 0, rvel = 0;
  if (fresh) {
    vel = static_cast<int>(std::lround(std::clamp(command_->first * 1000.0, -max_v, max_v)));
    rvel = static_cast<int>(std::lround(std::clamp(command_->second * 180.0 / std::numbers::pi, -max_w, max_w)));
  }
  const std::pair values{vel, rvel};
  const bool due = !last_sent_command_ || now - *last_sent_command_ >= config_.refresh_period;
  if (due || last_sent_values_ != values) {
    send(*encode_command_int(Command::kVel, vel));
    send(*encode_command_int(Command::kRVel, rvel));
    last_sent_command_ = now;
    last_sent_values_ = values;
  }
  state_.commanding_stop = !fresh;
  // A released E-stop leaves the motors off: enable again, at most once a second.
  if (config_.connection.enable_motors && state_.last_sip && !state_.motors_enabled && !state_.estop &&
      (!last_enable_ || now - *last_enable_ >= Millis{1000})) {
    send(*encode_command_int(Command::kEnable, 1));
    last_enable_ = now;
  }
}

void BaseDriver::flush(TimePoint now) {
  for (auto& f : connection_.take_output()) pending_.push_back(std::move(f));
  if (!transport_) {
    pending_.clear();
    return;
  }
  for (const auto& f : pending_) {
    if (auto r = transport_->write(f); !r) {
      pending_.clear();
      lose_link(now, r.error().message);
      return;
    }
  }
  pending_.clear();
}

void BaseDriver::disconnect() {
  wanted_ = false;
  if (transport_) {
    connection_.shutdown();
    for (const auto& f : connection_.take_output()) (void)transport_->write(f);
    transport_.reset();
  }
  state_.connected = false;
  state_.link = LinkState::kIdle;
}

std::vector<std::string> BaseDriver::take_events() { return std::exchange(events_, {}); }

}  // namespace cadre::arcos
