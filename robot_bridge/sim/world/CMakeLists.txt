# cadre::sim_world: cadre-sim's world (file loader, physics, devices) and its socket server.
cadre_add_library(NAME sim_world SRCS src/world_spec.cpp src/world.cpp src/server.cpp
  PUBLIC_DEPS cadre::p3at_emulator cadre::can_emulator cadre::can cadre::arcos cadre::common Eigen3::Eigen opencv_core
  PRIVATE_DEPS cadre::camera_sim cadre::camera cadre::sim_client yaml-cpp nlohmann_json::nlohmann_json opencv_imgcodecs)
