# cadre::sim_client: the bridge's side of cadre-sim's CAN and camera sockets (and the framing).
cadre_add_library(NAME sim_client SRCS src/camera_framing.cpp src/sim_client.cpp
  PUBLIC_DEPS cadre::can cadre::camera cadre::common
  PRIVATE_DEPS opencv_core opencv_imgcodecs)
