// FrameSource: where camera frames come from, behind one interface.
//
//   auto cam = open_v4l2("/dev/video0", {.width = 640, .height = 480});
//   if (!cam) { log(cam.error().message); /* no camera: the capability's possesses value is 0 */ }
//   while (auto f = (*cam)->next()) {        // Result<std::optional<Frame>>
//     if (!f->has_value()) break;            // end of stream (files, folders)
//     detector.detect((*f)->image);
//   }
//
// Implementations: a V4L2 device (cv::VideoCapture with CAP_V4L2), a video file, an image folder
// (files in sorted name order) and a callback (the simulator, tests, fault injection).
// next() returns
//   - a Frame: image is 8-bit BGR (CV_8UC3), non-empty; sequence counts frames from 0; stamp is
//     the injected clock's reading when the frame was taken from the source;
//   - std::nullopt: the stream has ended (files and folders; a device never ends);
//   - an Error: the frame could not be read (device unplugged, corrupt file); the source stays
//     usable and the next call tries again.
// Grey or BGRA inputs are converted to BGR. OpenCV exceptions never escape: they become kInternal.
// Thread-safety: one thread per source; sources are movable only through the unique_ptr.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core/mat.hpp>

#include "cadre/common/error.hpp"

namespace cadre::camera {

// Monotonic time in nanoseconds; injected so tests and the simulator decide what "now" is.
using Clock = std::function<std::chrono::nanoseconds()>;
[[nodiscard]] Clock steady_clock();

struct Frame {
  cv::Mat image;                  // CV_8UC3, BGR
  std::uint64_t sequence = 0;     // 0, 1, 2, ... per source
  std::chrono::nanoseconds stamp{0};
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual Result<std::optional<Frame>> next() = 0;
  // "v4l2:/dev/video0", "file:/tmp/a.avi", "folder:/data/run3 (120 images)", "callback:sim".
  [[nodiscard]] virtual std::string describe() const = 0;
};

struct V4l2Options {
  int width = 640;     // requested; the driver may pick another size
  int height = 480;
  double fps = 15.0;
};

// `device` is a path (/dev/video0). Fails with kNotFound when the path does not exist, kIo when
// it is not a character device or V4L2 cannot open it, and names the device and the cause.
[[nodiscard]] Result<std::unique_ptr<FrameSource>> open_v4l2(const std::string& device,
                                                             const V4l2Options& options = {},
                                                             Clock clock = steady_clock());

// Any container/codec the Debian OpenCV build reads through FFmpeg, else its built-in MJPEG AVI
// reader. kNotFound when the file is missing, kIo when no backend can open it.
[[nodiscard]] Result<std::unique_ptr<FrameSource>> open_video_file(const std::string& path,
                                                                   Clock clock = steady_clock());

// Image files (.png .jpg .jpeg .bmp .ppm .pgm .tif .tiff, case-insensitive) directly in `folder`,
// read in byte-wise sorted file-name order; other files are ignored. kNotFound when the folder
// is missing, kInvalidInput when it holds no image. An unreadable image is an error for that
// frame (naming the file); the next call moves on to the following file.
[[nodiscard]] Result<std::unique_ptr<FrameSource>> open_image_folder(const std::string& folder,
                                                                     Clock clock = steady_clock());

// The producer returns an image, std::nullopt for end of stream, or an error (fault injection).
using FrameProducer = std::function<Result<std::optional<cv::Mat>>()>;
[[nodiscard]] std::unique_ptr<FrameSource> make_callback_source(std::string name, FrameProducer producer,
                                                                Clock clock = steady_clock());

}  // namespace cadre::camera
