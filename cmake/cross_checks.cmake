# Checks across components, after all of them are defined.
if(CATKIN_ENABLE_TESTING)
  # The simulator and the recorders agree on the dVRK interface: every topic the simulator
  # publishes for an arm is one the recorders subscribe, with the same message kind, and both know
  # the same arms.
  if(TARGET surgsync_sim AND TARGET surgsync_recorder_common)
    catkin_add_gtest(test_dvrk_interface test/gtest/test_dvrk_interface.cpp)
    if(TARGET test_dvrk_interface)
      target_link_libraries(test_dvrk_interface surgsync_sim surgsync_recorder_common GTest::gtest_main)
      target_compile_definitions(test_dvrk_interface PRIVATE SURGSYNC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endif()
  endif()
  # The C++ defaults of both recorders equal config/recorder.yaml, online_recorder.yaml and
  # raw_logger.yaml, key for key; renamed parameters' old names still work. No master needed.
  if(TARGET surgsync_online AND TARGET surgsync_raw_logger)
    catkin_add_gtest(test_config_defaults test/gtest/test_config_defaults.cpp)
    if(TARGET test_config_defaults)
      target_link_libraries(test_config_defaults surgsync_online surgsync_raw_logger GTest::gtest_main)
      target_compile_definitions(test_config_defaults PRIVATE SURGSYNC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endif()
  endif()
endif()
