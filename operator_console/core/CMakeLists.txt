# cadre::console_core: the console's command parser, model and views (no DDS, no terminal), and
# its sender id (identity: stable per user and host, one flock per running console).
cadre_add_library(NAME console_core SRCS src/command.cpp src/model.cpp src/views.cpp src/identity.cpp
  PUBLIC_DEPS cadre::common cadre::reorg_core fmt::fmt PRIVATE_DEPS nlohmann_json::nlohmann_json)
