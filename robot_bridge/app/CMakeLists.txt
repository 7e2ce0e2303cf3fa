# cadre::bridge_app (the Bridge: drivers + core + dds in one loop) and cadre-bridge.
# cadre::bridge_base: the base link's pose anchoring, range sensing and log (no DDS; component tests use it).
cadre_add_library(NAME bridge_base SRCS src/base_link.cpp
  PUBLIC_DEPS cadre::bridge_core cadre::arcos
  PRIVATE_DEPS fmt::fmt)
cadre_add_library(NAME bridge_app SRCS src/bridge.cpp
  PUBLIC_DEPS cadre::common
  PRIVATE_DEPS cadre::bridge_base cadre::bridge_core cadre::bridge_dds cadre::arcos cadre::can cadre::camera cadre::sim_client
               cadre::reorg_config fmt::fmt)
cadre_add_executable(NAME cadre-bridge SRCS bridge_main.cpp
  DEPS cadre::bridge_app CLI11::CLI11 fmt::fmt PkgConfig::SYSTEMD)
