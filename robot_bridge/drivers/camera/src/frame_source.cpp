#include "cadre/camera/frame_source.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <filesystem>
#include <system_error>
#include <utility>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "opencv_error.hpp"

namespace cadre::camera {
namespace {

namespace fs = std::filesystem;

// Every source hands out 8-bit BGR; grey, BGRA and 16-bit inputs are converted here.
Result<cv::Mat> to_bgr(cv::Mat image, std::string_view origin) {
  if (image.empty()) return fail(ErrorCode::kIo, "{}: empty image", origin);
  return detail::opencv_call("converting a frame to BGR", [&] {
    cv::Mat out = image;
    if (out.depth() != CV_8U) {
      const double scale = out.depth() == CV_16U ? 1.0 / 256.0 : 1.0;
      out.convertTo(out, CV_8U, scale);
    }
    if (out.channels() == 1) {
      cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
    } else if (out.channels() == 4) {
      cv::cvtColor(out, out, cv::COLOR_BGRA2BGR);
    }
    return out;
  });
}

// Shared bookkeeping: sequence numbers and stamps.
class SourceBase : public FrameSource {
 protected:
  explicit SourceBase(Clock clock) : clock_(std::move(clock)) {}
  Result<std::optional<Frame>> deliver(cv::Mat image, std::string_view origin) {
    auto bgr = to_bgr(std::move(image), origin);
    if (!bgr) return std::unexpected(bgr.error());
    return Frame{std::move(*bgr), next_sequence_++, clock_()};
  }

 private:
  Clock clock_;
  std::uint64_t next_sequence_ = 0;
};

class CaptureSource final : public SourceBase {
 public:
  CaptureSource(std::string description, cv::VideoCapture capture, bool ends, Clock clock)
      : SourceBase(std::move(clock)), description_(std::move(description)), capture_(std::move(capture)),
        ends_(ends) {}

  Result<std::optional<Frame>> next() override {
    cv::Mat image;
    auto ok = detail::opencv_call("VideoCapture::read", [&] { return capture_.read(image); });
    if (!ok) return std::unexpected(ok.error());
    if (!*ok || image.empty()) {
      if (ends_) return std::optional<Frame>{};
      return fail(ErrorCode::kIo, "{}: no frame (device stopped delivering)", description_);
    }
    return deliver(std::move(image), description_);
  }
  std::string describe() const override { return description_; }

 private:
  std::string description_;
  cv::VideoCapture capture_;
  bool ends_;
};

class FolderSource final : public SourceBase {
 public:
  FolderSource(std::string description, std::vector<fs::path> files, Clock clock)
      : SourceBase(std::move(clock)), description_(std::move(description)), files_(std::move(files)) {}

  Result<std::optional<Frame>> next() override {
    if (index_ >= files_.size()) return std::optional<Frame>{};
    const fs::path& file = files_[index_++];
    auto image = detail::opencv_call("imread", [&] { return cv::imread(file.string(), cv::IMREAD_COLOR); });
    if (!image) return std::unexpected(image.error());
    if (image->empty()) return fail(ErrorCode::kIo, "{}: cannot read or decode image", file.string());
    return deliver(std::move(*image), file.string());
  }
  std::string describe() const override { return description_; }

 private:
  std::string description_;
  std::vector<fs::path> files_;
  std::size_t index_ = 0;
};

class CallbackSource final : public SourceBase {
 public:
  CallbackSource(std::string name, FrameProducer producer, Clock clock)
      : SourceBase(std::move(clock)), description_("callback:" + std::move(name)),
        producer_(std::move(producer)) {}

  Result<std::optional<Frame>> next() override {
    auto produced = producer_();
    if (!produced) return std::unexpected(produced.error());
    if (!produced->has_value()) return std::optional<Frame>{};
    return deliver(std::move(**produced), description_);
  }
  std::string describe() const override { return description_; }

 private:
  std::string description_;
  FrameProducer producer_;
};

bool is_image_name(const fs::path& p) {
  static constexpr std::array<std::string_view, 8> kExtensions = {".png", ".jpg", ".jpeg", ".bmp",
                                                                  ".ppm", ".pgm", ".tif", ".tiff"};
  std::string ext = p.extension().string();
  std::ranges::transform(ext, ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return std::ranges::find(kExtensions, ext) != kExtensions.end();
}

}  // namespace

Clock steady_clock() {
  return [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::steady_clock::now().time_since_epoch());
  };
}

Result<std::unique_ptr<FrameSource>> open_v4l2(const std::string& device, const V4l2Options& options,
                                               Clock clock) {
  std::error_code ec;
  const fs::file_status st = fs::status(device, ec);
  if (ec || !fs::exists(st)) {
    return fail(ErrorCode::kNotFound, "camera {} does not exist (no V4L2 device; is the camera plugged in?)",
                device);
  }
  if (!fs::is_character_file(st)) {
    return fail(ErrorCode::kIo, "camera {} is not a character device, so not a V4L2 device", device);
  }
  auto capture = detail::opencv_call("opening a V4L2 device", [&] {
    cv::VideoCapture cap;
    if (cap.open(device, cv::CAP_V4L2)) {
      cap.set(cv::CAP_PROP_FRAME_WIDTH, options.width);
      cap.set(cv::CAP_PROP_FRAME_HEIGHT, options.height);
      cap.set(cv::CAP_PROP_FPS, options.fps);
    }
    return cap;
  });
  if (!capture) return std::unexpected(capture.error());
  if (!capture->isOpened()) {
    return fail(ErrorCode::kIo, "camera {}: V4L2 cannot open it as a video capture device", device);
  }
  return std::make_unique<CaptureSource>("v4l2:" + device, std::move(*capture), /*ends=*/false,
                                         std::move(clock));
}

Result<std::unique_ptr<FrameSource>> open_video_file(const std::string& path, Clock clock) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return fail(ErrorCode::kNotFound, "video file {} does not exist or is not a regular file", path);
  }
  // FFmpeg first, then OpenCV's own MJPEG-in-AVI reader (present in every build). Not CAP_ANY:
  // it also tries the image-sequence backend, which reads "clip.avi" as a file-name pattern.
  auto capture = detail::opencv_call("opening a video file", [&] {
    cv::VideoCapture cap;
    for (const int backend : {cv::CAP_FFMPEG, cv::CAP_OPENCV_MJPEG}) {
      if (cap.open(path, backend)) break;
    }
    return cap;
  });
  if (!capture) return std::unexpected(capture.error());
  if (!capture->isOpened()) {
    return fail(ErrorCode::kIo, "video file {}: no OpenCV backend can decode it", path);
  }
  return std::make_unique<CaptureSource>("file:" + path, std::move(*capture), /*ends=*/true, std::move(clock));
}

Result<std::unique_ptr<FrameSource>> open_image_folder(const std::string& folder, Clock clock) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    return fail(ErrorCode::kNotFound, "image folder {} does not exist or is not a directory", folder);
  }
  std::vector<fs::path> files;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_regular_file(ec) && is_image_name(it->path())) files.push_back(it->path());
  }
  if (ec) return fail(ErrorCode::kIo, "image folder {}: {}", folder, ec.message());
  if (files.empty()) return fail(ErrorCode::kInvalidInput, "image folder {} holds no image file", folder);
  std::ranges::sort(files, [](const fs::path& a, const fs::path& b) {
    return a.filename().string() < b.filename().string();
  });
  std::string description = fmt::format("folder:{} ({} images)", folder, files.size());
  return std::make_unique<FolderSource>(std::move(description), std::move(files), std::move(clock));
}

std::unique_ptr<FrameSource> make_callback_source(std::string name, FrameProducer producer, Clock clock) {
  CADRE_EXPECTS(producer != nullptr);
  return std::make_unique<CallbackSource>(std::move(name), std::move(producer), std::move(clock));
}

}  // namespace cadre::camera
