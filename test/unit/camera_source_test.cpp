// Frame sources: image folder order and errors, video file round trip, V4L2's clear errors,
// callback sources.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <unistd.h>

#include "cadre/camera/frame_source.hpp"

namespace fs = std::filesystem;
using cadre::ErrorCode;
using namespace cadre::camera;

namespace {

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            fmt::format("cadre-camera-{}-{}-{}", ::getpid(), info->test_suite_name(), info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

cv::Mat solid(int grey) { return cv::Mat(48, 64, CV_8UC3, cv::Scalar::all(grey)); }

Clock fixed_clock(std::chrono::nanoseconds t) {
  return [t] { return t; };
}

}  // namespace

TEST(ImageFolderSource, ReadsImagesInSortedNameOrderThenEnds) {
  TempDir dir;
  ASSERT_TRUE(cv::imwrite((dir.path() / "frame_10.png").string(), solid(30)));
  ASSERT_TRUE(cv::imwrite((dir.path() / "frame_02.png").string(), solid(20)));
  ASSERT_TRUE(cv::imwrite((dir.path() / "frame_01.png").string(), solid(10)));
  std::ofstream(dir.path() / "notes.txt") << "not an image";

  auto source = open_image_folder(dir.path().string(), fixed_clock(std::chrono::seconds(5)));
  ASSERT_TRUE(source) << source.error().message;
  EXPECT_NE((*source)->describe().find("3 images"), std::string::npos);
  for (int expected : {10, 20, 30}) {
    auto frame = (*source)->next();
    ASSERT_TRUE(frame) << frame.error().message;
    ASSERT_TRUE(frame->has_value());
    EXPECT_EQ((*frame)->image.type(), CV_8UC3);
    EXPECT_EQ((*frame)->image.at<cv::Vec3b>(0, 0)[0], expected);
    EXPECT_EQ((*frame)->stamp, std::chrono::seconds(5));
  }
  auto end = (*source)->next();
  ASSERT_TRUE(end);
  EXPECT_FALSE(end->has_value());
}

TEST(ImageFolderSource, NumbersFramesFromZero) {
  TempDir dir;
  ASSERT_TRUE(cv::imwrite((dir.path() / "a.png").string(), solid(1)));
  ASSERT_TRUE(cv::imwrite((dir.path() / "b.png").string(), solid(2)));
  auto source = open_image_folder(dir.path().string());
  ASSERT_TRUE(source);
  EXPECT_EQ((**(*source)->next()).sequence, 0U);
  EXPECT_EQ((**(*source)->next()).sequence, 1U);
}

TEST(ImageFolderSource, ConvertsGreyImagesToBgr) {
  TempDir dir;
  ASSERT_TRUE(cv::imwrite((dir.path() / "grey.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(77))));
  auto source = open_image_folder(dir.path().string());
  ASSERT_TRUE(source);
  auto frame = (*source)->next();
  ASSERT_TRUE(frame && frame->has_value());
  EXPECT_EQ((*frame)->image.type(), CV_8UC3);
}

TEST(ImageFolderSource, MissingFolderIsNotFound) {
  auto source = open_image_folder("/nonexistent/cadre/images");
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kNotFound);
  EXPECT_NE(source.error().message.find("/nonexistent/cadre/images"), std::string::npos);
}

TEST(ImageFolderSource, FolderWithoutImagesIsInvalidInput) {
  TempDir dir;
  std::ofstream(dir.path() / "readme.txt") << "nothing here";
  auto source = open_image_folder(dir.path().string());
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kInvalidInput);
}

TEST(ImageFolderSource, CorruptImageIsAnErrorNamingTheFileAndTheNextOneStillReads) {
  TempDir dir;
  std::ofstream(dir.path() / "a_broken.png") << "this is not a PNG";
  ASSERT_TRUE(cv::imwrite((dir.path() / "b_good.png").string(), solid(50)));
  auto source = open_image_folder(dir.path().string());
  ASSERT_TRUE(source);
  auto broken = (*source)->next();
  ASSERT_FALSE(broken);
  EXPECT_EQ(broken.error().code, ErrorCode::kIo);
  EXPECT_NE(broken.error().message.find("a_broken.png"), std::string::npos);
  auto good = (*source)->next();
  ASSERT_TRUE(good && good->has_value());
}

TEST(VideoFileSource, ReadsBackWhatVideoWriterWrote) {
  TempDir dir;
  const std::string path = (dir.path() / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0, cv::Size(64, 48));
    if (!writer.isOpened()) GTEST_SKIP() << "no MJPG AVI encoder in this OpenCV build";
    for (int i = 0; i < 5; ++i) writer.write(solid(40 * i + 20));
  }
  auto source = open_video_file(path);
  if (!source && source.error().code == ErrorCode::kIo) {
    GTEST_SKIP() << "no backend decodes the MJPG AVI: " << source.error().message;
  }
  ASSERT_TRUE(source) << source.error().message;
  int frames = 0;
  while (true) {
    auto frame = (*source)->next();
    ASSERT_TRUE(frame) << frame.error().message;
    if (!frame->has_value()) break;
    EXPECT_EQ((*frame)->image.size(), cv::Size(64, 48));
    // JPEG is lossy; the grey level is kept to a few levels.
    EXPECT_NEAR((*frame)->image.at<cv::Vec3b>(24, 32)[1], 40 * frames + 20, 6);
    ++frames;
  }
  EXPECT_EQ(frames, 5);
}

TEST(VideoFileSource, MissingFileIsNotFound) {
  auto source = open_video_file("/nonexistent/clip.avi");
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kNotFound);
}

TEST(VideoFileSource, UndecodableFileIsAnIoError) {
  TempDir dir;
  const fs::path path = dir.path() / "garbage.avi";
  std::ofstream(path) << "definitely not a video container";
  auto source = open_video_file(path.string());
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kIo);
}

TEST(V4l2Source, MissingDeviceFailsWithAClearError) {
  // This machine has no camera; a robot without one must say so, not hang or crash.
  std::string device = "/dev/video0";
  for (int i = 0; fs::exists(device) && i < 64; ++i) device = fmt::format("/dev/video{}", 90 + i);
  auto source = open_v4l2(device);
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kNotFound);
  EXPECT_NE(source.error().message.find(device), std::string::npos);
  EXPECT_NE(source.error().message.find("does not exist"), std::string::npos);
}

TEST(V4l2Source, RegularFileIsNotADevice) {
  TempDir dir;
  const fs::path path = dir.path() / "video0";
  std::ofstream(path) << "x";
  auto source = open_v4l2(path.string());
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kIo);
  EXPECT_NE(source.error().message.find("not a character device"), std::string::npos);
}

TEST(V4l2Source, CharacterDeviceThatIsNotACameraIsAnIoError) {
  if (!fs::is_character_file("/dev/null")) GTEST_SKIP() << "/dev/null is not a character device here";
  auto source = open_v4l2("/dev/null");
  ASSERT_FALSE(source);
  EXPECT_EQ(source.error().code, ErrorCode::kIo);
  EXPECT_NE(source.error().message.find("/dev/null"), std::string::npos);
}

TEST(CallbackSource, PassesFramesErrorsAndTheEndThrough) {
  int calls = 0;
  auto source = make_callback_source(
      "test",
      [&]() -> cadre::Result<std::optional<cv::Mat>> {
        ++calls;
        if (calls == 1) return std::optional<cv::Mat>(solid(9));
        if (calls == 2) return cadre::fail(ErrorCode::kIo, "injected");
        return std::optional<cv::Mat>{};
      },
      fixed_clock(std::chrono::milliseconds(3)));
  EXPECT_EQ(source->describe(), "callback:test");
  auto first = source->next();
  ASSERT_TRUE(first && first->has_value());
  EXPECT_EQ((*first)->stamp, std::chrono::milliseconds(3));
  auto second = source->next();
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().message, "injected");
  auto third = source->next();
  ASSERT_TRUE(third);
  EXPECT_FALSE(third->has_value());
}

TEST(CallbackSource, EmptyImageIsAnError) {
  auto source = make_callback_source("empty", []() -> cadre::Result<std::optional<cv::Mat>> {
    return std::optional<cv::Mat>(cv::Mat());
  });
  auto frame = source->next();
  ASSERT_FALSE(frame);
  EXPECT_EQ(frame.error().code, ErrorCode::kIo);
}
