# arcos_fuzz: libFuzzer over the ARCOS streaming decoder, the packet parsers and the handshake
# (CMakeLists.txt: how to build and run). Only the pure codec sources: no transports, no Eigen.
set(_arcos ${PROJECT_SOURCE_DIR}/robot_bridge/drivers/arcos)
cadre_add_fuzzer(NAME arcos_fuzz
  SRCS ${_arcos}/src/packet.cpp ${_arcos}/src/commands.cpp ${_arcos}/src/sip.cpp
       ${_arcos}/src/robot_params.cpp ${_arcos}/src/connection.cpp
  INCLUDES ${_arcos}/include)
