# Programs of the reorganization service. main.cpp files stay short: flags, load, wire, run.
cadre_add_executable(NAME cadre-plan SRCS plan_main.cpp DEPS cadre::reorg_plan CLI11::CLI11)
cadre_add_executable(NAME cadre-reorgd SRCS reorgd_main.cpp
  DEPS cadre::reorg_node cadre::reorg_config CLI11::CLI11 PkgConfig::SYSTEMD)
