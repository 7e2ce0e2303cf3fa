# can_fuzz: libFuzzer over the can-utils text parser, the CANopen/PDO decoders and PayloadBus's
# frame handling (CMakeLists.txt: how to build and run).
set(_can ${PROJECT_SOURCE_DIR}/robot_bridge/drivers/can)
cadre_add_fuzzer(NAME can_fuzz
  SRCS ${_can}/src/frame.cpp ${_can}/src/text_format.cpp ${_can}/src/canopen.cpp
       ${_can}/src/payload_objects.cpp ${_can}/src/payload_bus.cpp
  INCLUDES ${_can}/include)
