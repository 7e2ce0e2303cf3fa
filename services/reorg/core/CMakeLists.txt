# cadre::reorg_core: GMoDS, OMACS and the reorganization algorithm. Plain C++: no DDS, no I/O.
cadre_add_library(NAME reorg_core
  SRCS
    src/value.cpp
    src/goal_model.cpp
    src/validate.cpp
    src/goal_tree.cpp
    src/organization.cpp
    src/control.cpp
    src/codec.cpp
    src/replicated.cpp
    src/command_codec.cpp
    src/objects.cpp
    src/intake.cpp
    src/reorganizer.cpp
    src/reorganizer_flow.cpp
    src/reorganizer_mip.cpp
    src/reorganizer_bnb.cpp
    src/reorganizer_exhaustive.cpp
  PUBLIC_DEPS cadre::common nlohmann_json::nlohmann_json
  PRIVATE_DEPS PkgConfig::LEMON cadre::glpk)
