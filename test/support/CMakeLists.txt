# cadre::testing: fakes and model builders shared by the test tiers.
add_library(cadre_testing INTERFACE)
add_library(cadre::testing ALIAS cadre_testing)
target_include_directories(cadre_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cadre_testing INTERFACE cadre::reorg_core)
