# cadre::bridge_app (the Bridge: drivers + core + dds in one loop) and cadre-bridge.
cadre_add_library(NAME bridge_app SRCS src/bridge.cpp
  PUBLIC_DEPS cadre::common
  PRIVATE_DEPS cadre::bridge_core cadre::bridge_dds cadre::arcos cadre::can cadre::camera cadre::sim_client
               cadre::reorg_config fmt::fmt)
cadre_add_executable(NAME cadre-bridge SRCS bridge_main.cpp
  DEPS cadre::bridge_app CLI11::CLI11 fmt::fmt PkgConfig::SYSTEMD)
