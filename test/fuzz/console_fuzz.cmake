# console_fuzz: libFuzzer over the console's command parser (parse_command, split_commands)
# (CMakeLists.txt: how to build and run). command.cpp needs only value.hpp's types.
cadre_add_fuzzer(NAME console_fuzz
  SRCS ${PROJECT_SOURCE_DIR}/operator_console/core/src/command.cpp
  INCLUDES ${PROJECT_SOURCE_DIR}/operator_console/core/include ${PROJECT_SOURCE_DIR}/services/reorg/core/include)
