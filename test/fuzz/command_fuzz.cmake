# command_fuzz: libFuzzer over the Raft log's binary command format (decode_command_binary;
# CMakeLists.txt and README.md: how to build and run; seeds test/fuzz/corpus/command).
# Only command_codec.cpp of the core, compiled here: it needs the core's headers and nlohmann's.
set(_core ${PROJECT_SOURCE_DIR}/services/reorg/core)
cadre_add_fuzzer(NAME command_fuzz
  SRCS ${_core}/src/command_codec.cpp
  INCLUDES ${_core}/include)
