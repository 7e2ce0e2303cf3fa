# cadre::console_core: the console's command parser, model and views (no DDS, no terminal), and
# its sender id (identity: stable per user and host, one flock per running console). The organization's
# names it acts on come from the organization file's console: section (cadre::reorg_config).
cadre_add_library(NAME console_core SRCS src/command.cpp src/model.cpp src/views.cpp src/identity.cpp src/script.cpp
  PUBLIC_DEPS cadre::common cadre::reorg_core cadre::reorg_config fmt::fmt PRIVATE_DEPS nlohmann_json::nlohmann_json)
