# raft_fuzz: libFuzzer over the Raft message codec, decode_message and decode_configuration
# (CMakeLists.txt and README.md: how to build and run; dictionary test/fuzz/raft_fuzz.dict).
# Only codec.cpp, compiled here; libraft itself is Debian's build, linked as is (pkg-config raft).
set(_raft ${PROJECT_SOURCE_DIR}/services/reorg/raft)
cadre_add_fuzzer(NAME raft_fuzz
  SRCS ${_raft}/src/codec.cpp
  INCLUDES ${_raft}/include
  LIBS PkgConfig::RAFT)
