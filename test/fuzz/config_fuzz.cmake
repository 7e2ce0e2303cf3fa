# config_fuzz: libFuzzer over parse_organization / parse_team / parse_scenario (CMakeLists.txt: how
# to build and run; add -dict=test/fuzz/config_fuzz.dict and the seed corpus test/fuzz/corpus/config).
# Of the core only what the loader calls: values, the goal model, validate, the organization.
# yaml-cpp is Debian's build: its crashes and hangs are caught, its memory errors only by ASan's
# allocator checks.
set(_src ${PROJECT_SOURCE_DIR}/services)
cadre_add_fuzzer(NAME config_fuzz
  SRCS ${_src}/reorg/config/src/reader.cpp ${_src}/reorg/config/src/organization_loader.cpp
       ${_src}/reorg/config/src/team_loader.cpp ${_src}/reorg/config/src/scenario_loader.cpp
       ${_src}/reorg/core/src/value.cpp ${_src}/reorg/core/src/goal_model.cpp
       ${_src}/reorg/core/src/validate.cpp ${_src}/reorg/core/src/organization.cpp
  INCLUDES ${_src}/reorg/config/include ${_src}/reorg/core/include
  LIBS yaml-cpp)
target_compile_definitions(config_fuzz PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
