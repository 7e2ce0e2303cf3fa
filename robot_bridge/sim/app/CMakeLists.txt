# cadre-sim (the simulator) and cadre-sim-load (a client per device, to measure it).
cadre_add_executable(NAME cadre-sim SRCS sim_main.cpp DEPS cadre::sim_world CLI11::CLI11)
cadre_add_executable(NAME cadre-sim-load SRCS sim_load_main.cpp
  DEPS cadre::sim_world cadre::sim_client cadre::arcos cadre::can CLI11::CLI11 nlohmann_json::nlohmann_json)
# cadre-mission-report: the timeline, summary and picture of a team run (deploy/sim-team.sh).
cadre_add_executable(NAME cadre-mission-report SRCS mission_report_main.cpp
  DEPS cadre::sim_world CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs)
