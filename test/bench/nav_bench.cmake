# nav_plan_bench: the bridge's grid planner timed on the lab and sim11 worlds (a tool, not a test;
# robot_bridge/core/README.md has its numbers).
add_executable(nav_plan_bench ${CMAKE_CURRENT_SOURCE_DIR}/nav_plan_bench.cpp)
target_link_libraries(nav_plan_bench PRIVATE cadre::bridge_core fmt::fmt)
target_compile_definitions(nav_plan_bench PRIVATE CADRE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cadre_apply_flags(nav_plan_bench)
