# cadre::console_core: the console's command parser, model and views (no DDS, no terminal).
cadre_add_library(NAME console_core SRCS src/command.cpp src/model.cpp src/views.cpp
  PUBLIC_DEPS cadre::common cadre::reorg_core fmt::fmt PRIVATE_DEPS nlohmann_json::nlohmann_json)
