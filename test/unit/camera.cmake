# The camera driver (sources, health, detector) and its simulator renderer.
cadre_add_test(NAME camera_test
  SRCS camera_source_test.cpp camera_health_test.cpp camera_detector_test.cpp camera_sim_test.cpp
  DEPS cadre::camera cadre::camera_sim opencv_imgcodecs opencv_videoio opencv_imgproc LABELS unit)
