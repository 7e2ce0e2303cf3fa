# cadre::reorg_config: organization, team and scenario YAML files -> typed, validated structs.
# yaml-cpp stays private: the public header speaks only cadre types.
cadre_add_library(NAME reorg_config
  SRCS
    src/reader.cpp
    src/organization_loader.cpp
    src/team_loader.cpp
    src/scenario_loader.cpp
  PUBLIC_DEPS cadre::reorg_core
  PRIVATE_DEPS yaml-cpp)
