#include "cadre/camera_sim/sim_camera.hpp"

namespace cadre::camera_sim {

Result<std::optional<cv::Mat>> SimCamera::produce() {
  if (failing_) return fail(ErrorCode::kIo, "simulated camera: read failed (fault knob)");
  if (!frozen_ || last_.bgr.empty()) last_ = renderer_.render(pose_, objects_, options_, seed_ + frames_++);
  // A copy, so a consumer that writes into its frame cannot change the next "frozen" one.
  return std::optional<cv::Mat>(last_.bgr.clone());
}

std::unique_ptr<camera::FrameSource> SimCamera::make_source(camera::Clock clock) {
  return camera::make_callback_source("sim", [this] { return produce(); }, std::move(clock));
}

}  // namespace cadre::camera_sim
