# raw_logger: the offline raw logger (every frame into one video per camera, every sample into a
# binary log per topic) and its tests. Formats: docs/raw_log_format.md. Node: nodes/raw_logger.cpp.
find_package(nlohmann_json 3 REQUIRED)

# Pure logic, no ROS: log/video writers and the per-camera encoding pipeline.
add_library(surgsync_offline
  src/offline/camera_recorder.cpp
  src/offline/json_lines_writer.cpp
  src/offline/posix_file.cpp
  src/offline/raw_kinematics_writer.cpp
  src/offline/video_encoder.cpp)
target_link_libraries(surgsync_offline PUBLIC ${OpenCV_LIBRARIES} nlohmann_json::nlohmann_json
  Threads::Threads)

if(CATKIN_ENABLE_TESTING)
  # Writers and the camera pipeline against real files: no master needed.
  catkin_add_gtest(test_raw_logger_lib
    test/gtest/test_raw_kinematics_writer.cpp
    test/gtest/test_camera_recorder.cpp)
  if(TARGET test_raw_logger_lib)
    target_link_libraries(test_raw_logger_lib surgsync_offline ${GTEST_MAIN_LIBRARIES})
  endif()
endif()
