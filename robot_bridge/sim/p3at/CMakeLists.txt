# cadre::p3at_emulator: a P3-AT controller speaking the robot side of ARCOS over any fd.
cadre_add_library(NAME p3at_emulator SRCS src/emulator.cpp src/pty.cpp
  PUBLIC_DEPS cadre::arcos Eigen3::Eigen)
