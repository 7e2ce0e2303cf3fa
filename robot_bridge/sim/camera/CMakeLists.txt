# cadre::camera_sim: synthetic camera frames (renderer, fault knobs as a FrameSource) and the
# seeded scenes and scoring that measure the detector.
cadre_add_library(NAME camera_sim
  SRCS src/renderer.cpp src/scenario.cpp src/sim_camera.cpp
  PUBLIC_DEPS cadre::camera Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc)
