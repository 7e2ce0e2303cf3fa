# cadre::camera: frame sources (V4L2, video file, image folder, callback), camera health and the
# suspicious-object detector. An adapter over OpenCV: the bridge's core sees only its results.
cadre_add_library(NAME camera
  SRCS src/intrinsics.cpp src/frame_source.cpp src/health.cpp src/detector.cpp
  PUBLIC_DEPS cadre::common opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs opencv_videoio)
target_include_directories(cadre_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
