# raw_logger: the offline raw logger (every frame into one video per camera, every sample into a
# binary log per topic) and its tests. Formats: docs/raw_log_format.md. Node: nodes/raw_logger.cpp.
find_package(nlohmann_json 3 REQUIRED)

# Pure logic, no ROS: log/video writers and the per-camera encoding pipeline.
add_library(surgsync_offline
  src/offline/camera_recorder.cpp
  src/offline/json_lines_writer.cpp
  src/offline/kinematic_stream_log.cpp
  src/offline/posix_file.cpp
  src/offline/raw_kinematics_writer.cpp
  src/offline/video_encoder.cpp)
target_link_libraries(surgsync_offline PUBLIC surgsync_dvrk surgsync_image_frame ${OpenCV_LIBRARIES}
  nlohmann_json::nlohmann_json Threads::Threads)

if(CATKIN_ENABLE_TESTING)
  # Writers and the camera pipeline against real files: no master needed.
  catkin_add_gtest(test_raw_logger_lib
    test/gtest/test_raw_kinematics_writer.cpp
    test/gtest/test_camera_recorder.cpp
    test/gtest/test_kinematic_stream_log.cpp)
  if(TARGET test_raw_logger_lib)
    target_link_libraries(test_raw_logger_lib surgsync_offline ${GTEST_MAIN_LIBRARIES})
  endif()
endif()

# The node class (ROS side) and the thin executable.
add_library(surgsync_raw_logger src/offline/raw_logger.cpp src/offline/raw_logger_params.cpp)
target_link_libraries(surgsync_raw_logger PUBLIC surgsync_offline surgsync_recorder_common ${catkin_LIBRARIES})
add_dependencies(surgsync_raw_logger ${catkin_EXPORTED_TARGETS})
add_executable(raw_logger nodes/raw_logger.cpp)
target_link_libraries(raw_logger surgsync_raw_logger)
# The stream table as JSON (no master): bag_to_raw.py chooses its topics with it.
add_executable(stream_table nodes/stream_table.cpp)
target_link_libraries(stream_table surgsync_raw_logger)
install(TARGETS raw_logger stream_table surgsync_offline surgsync_raw_logger
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # rostest, not pytest: the logger must run against the simulator's real topics (and be killed).
  file(GLOB SURGSYNC_OFFLINE_ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/test/rostest/offline_*.test)
  foreach(rostest_file ${SURGSYNC_OFFLINE_ROSTESTS})
    add_rostest(${rostest_file} DEPENDENCIES raw_logger)
  endforeach()
  # Compressed (JPEG) cameras end to end: camera_sim replays JPEGs, both recorders record them;
  # the checks compare stored bytes and decoded pixels with what was published.
  if(TARGET online_recorder AND TARGET camera_sim AND TARGET dvrk_sim)
    add_rostest(test/rostest/compressed_record.test
      DEPENDENCIES raw_logger online_recorder camera_sim dvrk_sim)
  endif()
  # rosbag record of the simulator -> bag_to_raw.py -> detached_match.py, against ground truth.
  if(TARGET dvrk_sim AND TARGET camera_sim)
    add_rostest(test/rostest/bag_import.test DEPENDENCIES stream_table dvrk_sim camera_sim)
  endif()
endif()

# Benchmark of the video path alone (no ROS): bench/raw_logger_encode_bench.cpp.
add_executable(raw_logger_encode_bench bench/raw_logger_encode_bench.cpp)
target_link_libraries(raw_logger_encode_bench surgsync_offline)
