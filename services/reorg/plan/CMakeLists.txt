# cadre::reorg_plan: the scenario runner and renderers behind cadre-plan (no DDS).
cadre_add_library(NAME reorg_plan
  SRCS src/runner.cpp src/cli.cpp
  PUBLIC_DEPS cadre::reorg_core cadre::reorg_config nlohmann_json::nlohmann_json
  PRIVATE_DEPS CLI11::CLI11)
