# cadre-sim (the simulator) and cadre-sim-load (a client per device, to measure it).
cadre_add_executable(NAME cadre-sim SRCS sim_main.cpp DEPS cadre::sim_world CLI11::CLI11)
cadre_add_executable(NAME cadre-sim-load SRCS sim_load_main.cpp
  DEPS cadre::sim_world cadre::sim_client cadre::arcos cadre::can CLI11::CLI11 nlohmann_json::nlohmann_json)
