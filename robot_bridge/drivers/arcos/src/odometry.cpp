#include "cadre/arcos/odometry.hpp"

#include <cmath>
#include <numbers>

namespace cadre::arcos {

double normalize_angle(double rad) {
  double a = std::remainder(rad, 2.0 * std::numbers::pi);   // [-pi, pi]
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

namespace {
int wrap_15(int delta) {
  if (delta > 0x1000) delta -= 0x8000;
  if (delta < -0x1000) delta += 0x8000;
  return delta;
}
int wrap_theta(int delta) {
  delta %= 4096;
  if (delta >= 2048) delta -= 4096;
  if (delta < -2048) delta += 4096;
  return delta;
}
int signed_15(int raw) { return raw >= 0x4000 ? raw - 0x8000 : raw; }
}  // namespace

void Odometry::update(std::uint16_t raw_x, std::uint16_t raw_y, std::int16_t raw_theta) {
  const Raw now{raw_x & 0x7FFF, raw_y & 0x7FFF, raw_theta};
  if (!last_) {
    pose_ = {signed_15(now.x) * params_.dist_conv, signed_15(now.y) * params_.dist_conv,
             normalize_angle(now.theta * params_.angle_conv)};
  } else {
    const double dx = wrap_15(now.x - last_->x) * params_.dist_conv;
    const double dy = wrap_15(now.y - last_->y) * params_.dist_conv;
    const double dth = wrap_theta(now.theta - last_->theta) * params_.angle_conv;
    pose_.x() += dx;
    pose_.y() += dy;
    pose_.z() = normalize_angle(pose_.z() + dth);
    distance_ += std::hypot(dx, dy);
  }
  last_ = now;
}

void Odometry::reset() {
  last_.reset();
  pose_.setZero();
  distance_ = 0.0;
}

}  // namespace cadre::arcos
