# sim targets and tests (see docs/architecture.md and docs/simulator.md)
find_package(yaml-cpp REQUIRED)
find_package(roslib REQUIRED)
find_package(topic_tools REQUIRED)

# Pure simulator logic (no ROS): trajectories, kinematics, camera model, renderer, time code,
# schedules, publish log. The Python mirror (src/surgsync/sim) must reproduce the trajectory
# doubles bit for bit, so floating-point contraction (FMA) is off.
add_library(surgsync_sim
  src/sim/trajectory.cpp
  src/sim/time_code.cpp
  src/sim/camera_model.cpp
  src/sim/dvrk_topics.cpp
  src/sim/jpeg_replay.cpp
  src/sim/scene_renderer.cpp
  src/sim/schedule.cpp
  src/sim/publish_log.cpp
  src/sim/sim_clock.cpp
  src/sim/tissue_contact.cpp
  src/sim/topic_rate.cpp)
target_compile_options(surgsync_sim PRIVATE -ffp-contract=off)
target_link_libraries(surgsync_sim surgsync_dvrk ${OpenCV_LIBRARIES} yaml-cpp)

# ROS node classes and the thin mains.
add_library(surgsync_sim_nodes
  src/sim/param_helpers.cpp
  src/sim/header_stamp.cpp
  src/sim/wire_image.cpp
  src/sim/dvrk_sim_node.cpp
  src/sim/camera_sim_node.cpp)
target_include_directories(surgsync_sim_nodes PUBLIC ${roslib_INCLUDE_DIRS} ${topic_tools_INCLUDE_DIRS})
target_link_libraries(surgsync_sim_nodes surgsync_sim ${catkin_LIBRARIES} ${roslib_LIBRARIES}
  ${topic_tools_LIBRARIES}
  Threads::Threads)
add_dependencies(surgsync_sim_nodes ${catkin_EXPORTED_TARGETS})

add_executable(dvrk_sim nodes/dvrk_sim.cpp)
target_link_libraries(dvrk_sim surgsync_sim_nodes)
add_executable(camera_sim nodes/camera_sim.cpp)
target_link_libraries(camera_sim surgsync_sim_nodes)
add_executable(topic_rates nodes/topic_rates.cpp)
target_link_libraries(topic_rates surgsync_sim_nodes)
# Prints the C++ trajectory at given times; the pytest cross-language check compares Python to it.
add_executable(sim_trajectory_dump test/tools/sim_trajectory_dump.cpp)
target_link_libraries(sim_trajectory_dump surgsync_sim)

install(TARGETS surgsync_sim surgsync_sim_nodes dvrk_sim camera_sim topic_rates sim_trajectory_dump
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Unit tests of the pure library (no master).
  foreach(sim_test trajectory time_code renderer schedule topic_rate jpeg_replay)
    catkin_add_gtest(test_sim_${sim_test} test/gtest/test_sim_${sim_test}.cpp)
    if(TARGET test_sim_${sim_test})
      target_link_libraries(test_sim_${sim_test} surgsync_sim ${GTEST_MAIN_LIBRARIES})
      target_compile_definitions(test_sim_${sim_test} PRIVATE
        SURGSYNC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    endif()
  endforeach()

  # Integration tests with the real nodes on a master (rostest): topic names/types/rates, and the
  # ground truth of published frames and samples, which no unit test can see.
  find_package(rostest REQUIRED)
  add_rostest_gtest(sim_topics_checks test/rostest/sim_topics.test test/rostest/sim_topics_checks.cpp)
  target_link_libraries(sim_topics_checks surgsync_sim_nodes ${GTEST_LIBRARIES})
  # The wire-format image needs roscpp's serialization but no master.
  catkin_add_gtest(test_sim_wire_image test/gtest/test_sim_wire_image.cpp)
  if(TARGET test_sim_wire_image)
    target_link_libraries(test_sim_wire_image surgsync_sim_nodes ${GTEST_MAIN_LIBRARIES})
  endif()
  add_rostest(test/rostest/sim_ground_truth.test)
  add_rostest(test/rostest/sim_faults.test)
  # The C++ defaults of dvrk_sim and camera_sim equal config/sim.yaml, key for key.
  add_rostest(test/rostest/sim_defaults.test)
  add_rostest(test/rostest/latency_probe.test DEPENDENCIES camera_sim)  # latency_probe.py (needs a master) recovers camera_sim's latencies
endif()
