// SimCamera: the renderer as a camera::FrameSource, with the simulator's fault knobs.
//
//   SimCamera cam(renderer, /*seed=*/42);
//   cam.set_scene(pose, objects);
//   auto source = cam.make_source(clock);       // camera::FrameSource, never ends
//   cam.set_blackout(true);                     // frames go black (health score falls to 0)
//   cam.set_frozen(true);                       // the last frame is repeated (health goes stale)
//   cam.set_failing(true);                      // reads fail (unreadable frames)
//
// Frame n is rendered with seed (seed + n), so a run is a deterministic replay.
// The source keeps a pointer to the SimCamera, which must outlive it. Thread-safety: one thread
// drives both the knobs and the source.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "cadre/camera/frame_source.hpp"
#include "cadre/camera_sim/renderer.hpp"

namespace cadre::camera_sim {

class SimCamera {
 public:
  SimCamera(CameraRenderer renderer, std::uint64_t seed) : renderer_(std::move(renderer)), seed_(seed) {}

  void set_scene(const Pose2D& pose, std::vector<WorldObject> objects) {
    pose_ = pose;
    objects_ = std::move(objects);
  }
  void set_render_options(const RenderOptions& options) { options_ = options; }
  void set_blackout(bool on) { options_.blackout = on; }
  void set_frozen(bool on) { frozen_ = on; }
  void set_failing(bool on) { failing_ = on; }

  // Renders the next frame now (also what the source calls).
  [[nodiscard]] Result<std::optional<cv::Mat>> produce();

  [[nodiscard]] std::unique_ptr<camera::FrameSource> make_source(camera::Clock clock = camera::steady_clock());

  // Ground truth of the last rendered frame.
  [[nodiscard]] const std::vector<RenderedObject>& last_truth() const noexcept { return last_.objects; }

 private:
  CameraRenderer renderer_;
  std::uint64_t seed_;
  std::uint64_t frames_ = 0;
  Pose2D pose_;
  std::vector<WorldObject> objects_;
  RenderOptions options_;
  bool frozen_ = false;
  bool failing_ = false;
  RenderedFrame last_;
};

}  // namespace cadre::camera_sim
