# camera_eval: the suspicious-object detector measured on seeded synthetic frames (a tool, not a
# test; robot_bridge/drivers/camera/README.md has its numbers).
add_executable(camera_eval ${CMAKE_CURRENT_SOURCE_DIR}/camera_eval.cpp)
target_link_libraries(camera_eval PRIVATE cadre::camera cadre::camera_sim opencv_imgcodecs opencv_imgproc fmt::fmt)
cadre_apply_flags(camera_eval)
