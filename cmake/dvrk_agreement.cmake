# The simulator and the recorders agree on the dVRK interface: every topic the simulator publishes
# for an arm is one the recorders subscribe, with the same message kind, and both know the same
# arms. Needs both components.
if(CATKIN_ENABLE_TESTING AND TARGET surgsync_sim AND TARGET surgsync_recorder_common)
  catkin_add_gtest(test_dvrk_interface test/gtest/test_dvrk_interface.cpp)
  if(TARGET test_dvrk_interface)
    target_link_libraries(test_dvrk_interface surgsync_sim surgsync_recorder_common GTest::gtest_main)
    target_compile_definitions(test_dvrk_interface PRIVATE SURGSYNC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()
