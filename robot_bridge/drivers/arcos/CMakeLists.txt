# cadre::arcos: the Pioneer P3-AT base over ARCOS/P2OS (codec, transports, connection, driver).
cadre_add_library(NAME arcos
  SRCS src/packet.cpp src/commands.cpp src/sip.cpp src/robot_params.cpp src/odometry.cpp
       src/transport.cpp src/connection.cpp src/base_driver.cpp
  PUBLIC_DEPS cadre::common Eigen3::Eigen)
