#include "cadre/p3at_emulator/emulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/odometry.hpp"

namespace cadre::p3at_emulator {

using arcos::Command;

P3atEmulator::P3atEmulator(EmulatorConfig config, TimePoint now)
    : config_(std::move(config)),
      params_(arcos::params_for_subtype(config_.identity.subtype).value_or(arcos::RobotParams{})),
      last_integrate_(now),
      next_sip_(now),
      last_command_(now),
      sonar_ranges_(static_cast<std::size_t>(params_.sonar_count), 5000) {
  pose_ = config_.start_pose;
  odo_origin_ = config_.start_pose;
  if (config_.start_open) {
    open_ = true;
    sync_stage_ = 3;
    ++sessions_;
  }
}

void P3atEmulator::attach(arcos::UniqueFd fd) {
  link_ = std::make_unique<arcos::FdTransport>(std::move(fd), "p3at-emulator link");
  decoder_.reset();
}

void P3atEmulator::detach() { link_.reset(); }

void P3atEmulator::set_stall(bool left, bool right) {
  stall_left_ = left;
  stall_right_ = right;
}
void P3atEmulator::set_link_cut(bool cut) { link_cut_ = cut; }
void P3atEmulator::set_estop(bool pressed) {
  estop_ = pressed;
  if (pressed) {
    stop();
    motors_ = false;
  }
}
void P3atEmulator::set_sonar_range(int number, std::uint16_t range_mm) {
  if (number >= 0 && static_cast<std::size_t>(number) < sonar_ranges_.size()) {
    sonar_ranges_[static_cast<std::size_t>(number)] = range_mm;
  }
}

int P3atEmulator::commands_received(std::uint8_t number) const {
  const auto it = received_.find(number);
  return it == received_.end() ? 0 : it->second;
}

void P3atEmulator::send_raw(const std::vector<std::uint8_t>& frame) {
  if (!link_ || link_cut_) return;
  if (!link_->write(frame)) link_.reset();   // the cable is gone; the controller carries on
}

void P3atEmulator::send(const arcos::Packet& p) {
  auto frame = arcos::encode_packet(p);
  CADRE_EXPECTS(frame.has_value());
  send_raw(*frame);
}

void P3atEmulator::close_session() {
  open_ = false;
  sync_stage_ = 0;
  motors_ = false;
  sonar_ = false;
  stop();
}

void P3atEmulator::handle(const arcos::Packet& packet, TimePoint now) {
  auto cmd = arcos::parse_client_command(packet);
  if (!cmd) return;   // a real controller drops a malformed command too
  ++received_[cmd->number];
  if (!open_) {
    switch (cmd->number) {
      case arcos::kSync0:
        send_raw(arcos::encode_command_raw(arcos::kSync0));
        sync_stage_ = 1;
        return;
      case arcos::kSync1:
        if (sync_stage_ == 1) {
          send_raw(arcos::encode_command_raw(arcos::kSync1));
          sync_stage_ = 2;
        } else if (sync_stage_ == 3) {   // OPEN
          open_ = true;
          ++sessions_;
          next_sip_ = now;
          last_command_ = now;
          last_integrate_ = now;
        }
        return;
      case arcos::kSync2:
        if (sync_stage_ == 2) {
          send(arcos::encode_sync2_reply(config_.identity));
          sync_stage_ = 3;
        }
        return;
      default: return;   // nothing else before OPEN
    }
  }
  longest_gap_ = std::max(longest_gap_, std::chrono::duration_cast<Millis>(now - last_command_));
  last_command_ = now;
  const int arg = cmd->int_arg.value_or(0);
  switch (static_cast<Command>(cmd->number)) {
    case Command::kPulse: return;
    case Command::kClose: close_session(); return;
    case Command::kEnable: motors_ = arg != 0 && !estop_; return;
    case Command::kSonar: sonar_ = arg != 0; return;
    case Command::kVel: v_ = std::clamp(static_cast<double>(arg), -params_.max_velocity, params_.max_velocity); return;
    case Command::kRVel:
    case Command::kRotate:
      w_ = std::clamp(static_cast<double>(arg), -params_.max_rot_velocity, params_.max_rot_velocity) * std::numbers::pi / 180.0;
      return;
    case Command::kVel2: {
      const auto packed = static_cast<std::uint16_t>(static_cast<std::int16_t>(arg));
      const double left = static_cast<std::int8_t>(packed >> 8) * params_.vel2_divisor;
      const double right = static_cast<std::int8_t>(packed & 0xFF) * params_.vel2_divisor;
      v_ = (left + right) / 2.0;
      w_ = (right - left) / 2.0 * params_.diff_conv;
      return;
    }
    case Command::kStop:
    case Command::kEStop: stop(); return;
    case Command::kSetO: odo_origin_ = pose_; return;
    case Command::kConfig: {
      arcos::RobotConfig c;
      c.robot_type = config_.identity.robot_class;
      c.subtype = config_.identity.subtype;
      c.serial = "SIM";
      c.name = config_.identity.name;
      c.rot_vel_top = c.rot_vel_max = static_cast<std::uint16_t>(params_.max_rot_velocity);
      c.trans_vel_top = c.trans_vel_max = static_cast<std::uint16_t>(params_.max_velocity);
      c.sip_cycle = static_cast<std::uint8_t>(config_.sip_period.count());
      c.watchdog = static_cast<std::uint16_t>(config_.watchdog.count());
      c.front_sonar = 1;
      c.rear_sonar = 1;
      c.reset_baud = 2;
      send(*arcos::encode_config(c));
      return;
    }
    default: return;   // understood by a real P3-AT, not emulated (counted in received_)
  }
}

void P3atEmulator::integrate(TimePoint now) {
  const bool moving = open_ && motors_ && !estop_ && !stall_left_ && !stall_right_;
  while (last_integrate_ < now) {
    const auto dt_d = std::min<TimePoint::duration>(now - last_integrate_, Millis{10});
    last_integrate_ += dt_d;
    if (!moving) continue;
    const double dt = std::chrono::duration<double>(dt_d).count();
    const double mid = pose_.z() + w_ * dt / 2.0;
    pose_.x() += v_ * dt * std::cos(mid);
    pose_.y() += v_ * dt * std::sin(mid);
    pose_.z() = arcos::normalize_angle(pose_.z() + w_ * dt);
  }
}

void P3atEmulator::send_sip() {
  const double c = std::cos(-odo_origin_.z()), s = std::sin(-odo_origin_.z());
  const double dx = pose_.x() - odo_origin_.x(), dy = pose_.y() - odo_origin_.y();
  const double ox = c * dx - s * dy, oy = s * dx + c * dy;
  double oth = arcos::normalize_angle(pose_.z() - odo_origin_.z());
  if (oth < 0) oth += 2.0 * std::numbers::pi;
  const auto wrap16 = [](double units) {
    return static_cast<std::uint16_t>(static_cast<std::uint32_t>(static_cast<std::int64_t>(std::lround(units))) & 0xFFFFu);
  };
  const bool moving = open_ && motors_ && !estop_ && !stall_left_ && !stall_right_;
  const double v = moving ? v_ : 0.0, w = moving ? w_ : 0.0;
  arcos::StandardSip sip;
  sip.moving = v != 0.0 || w != 0.0;
  sip.x = wrap16(ox / params_.dist_conv);
  sip.y = wrap16(oy / params_.dist_conv);
  sip.theta = static_cast<std::int16_t>(std::lround(oth / params_.angle_conv) % 4096);
  const double half_diff = w / params_.diff_conv;   // (R - L) / 2 in mm/s
  sip.left_vel = static_cast<std::int16_t>(std::lround((v - half_diff) / params_.vel_conv));
  sip.right_vel = static_cast<std::int16_t>(std::lround((v + half_diff) / params_.vel_conv));
  sip.battery = static_cast<std::uint8_t>(std::lround(config_.battery_v * 10.0));
  sip.stall_bumpers = static_cast<std::uint16_t>((stall_left_ ? arcos::kStallLeft : 0) | (stall_right_ ? arcos::kStallRight : 0));
  sip.flags = static_cast<std::uint16_t>((motors_ ? arcos::kFlagMotorsEnabled : 0) | (sonar_ ? 0x0006 : 0) |
                                         (estop_ ? arcos::kFlagEStop : 0));
  if (sonar_) {
    for (int i = 0; i < config_.sonars_per_sip && !sonar_ranges_.empty(); ++i) {
      sip.sonars.push_back({static_cast<std::uint8_t>(next_sonar_), sonar_ranges_[next_sonar_]});
      next_sonar_ = (next_sonar_ + 1) % sonar_ranges_.size();
    }
  }
  sip.battery_x10 = static_cast<std::uint16_t>(std::lround(config_.battery_v * 10.0));
  sip.charge_state = 0;
  sip.rot_vel = static_cast<std::int16_t>(std::lround(w * 180.0 / std::numbers::pi * 10.0));
  sip.fault_flags = 0;
  sip.lat_vel = 0;
  sip.temperature = -127;
  sip.state_of_charge = 0;
  send(*arcos::encode_sip(sip));
  ++sips_sent_;
}

void P3atEmulator::step(TimePoint now) {
  integrate(now);
  if (link_ && !link_cut_) {
    std::array<std::uint8_t, 512> buf{};
    for (int i = 0; i < 64 && link_; ++i) {
      auto n = link_->read(buf, Millis{0});
      if (!n) {   // EOF on a socket, EIO on a hung-up pty: the cable is gone
        link_.reset();
        break;
      }
      if (*n == 0) break;
      decoder_.feed(std::span(buf).first(*n));
    }
    while (auto r = decoder_.next()) {
      if (*r) handle(**r, now);
    }
  }
  if (open_ && now - last_command_ > config_.watchdog && (v_ != 0.0 || w_ != 0.0)) {
    stop();
    ++watchdog_trips_;
  }
  if (open_ && now >= next_sip_) {
    send_sip();
    next_sip_ += config_.sip_period;
    if (next_sip_ <= now) next_sip_ = now + config_.sip_period;   // after a long gap, no burst
  }
}

}  // namespace cadre::p3at_emulator
