# recorder_common: the layer both recorders share (stream table, configuration, subscriptions,
# stop handling, sample types and conversions, calibration and file helpers).
# See docs/recorder_common.md for the API.
find_package(topic_tools REQUIRED)  # ShapeShifter: *_cp as PoseStamped or TransformStamped
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)  # checking calibration_dir files at start

# The sample types, the JPEG helpers and crash-safe file output (no ROS): also linked by the raw
# logger's pure library, so that both recorders write files and judge a full disk one way.
add_library(surgsync_image_frame
  src/recorder/file_io.cpp
  src/recorder/jpeg.cpp
  src/recorder/samples.cpp)
find_package(JPEG REQUIRED)  # libjpeg-turbo: compressed frames decoded straight to BGR
target_include_directories(surgsync_image_frame PRIVATE ${JPEG_INCLUDE_DIRS})
target_link_libraries(surgsync_image_frame PUBLIC ${OpenCV_LIBRARIES} PRIVATE ${JPEG_LIBRARIES})

add_library(surgsync_recorder_common
  src/recorder/calibration_io.cpp
  src/recorder/camera_latency.cpp
  src/recorder/conversions.cpp
  src/recorder/meta_data.cpp
  src/recorder/param_reader.cpp
  src/recorder/recording.cpp
  src/recorder/recorder_config.cpp
  src/recorder/stop_control.cpp
  src/recorder/stream_table.cpp
  src/recorder/subscriber_set.cpp)
target_include_directories(surgsync_recorder_common PUBLIC ${topic_tools_INCLUDE_DIRS})
target_link_libraries(surgsync_recorder_common PUBLIC surgsync_dvrk surgsync_image_frame
  ${catkin_LIBRARIES} ${topic_tools_LIBRARIES} ${OpenCV_LIBRARIES} nlohmann_json::nlohmann_json yaml-cpp
  Threads::Threads)
add_dependencies(surgsync_recorder_common ${catkin_EXPORTED_TARGETS})
# Both recorders' executables load these shared libraries at run time.
install(TARGETS surgsync_image_frame surgsync_recorder_common
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # Unit tests of the table, configuration validation, message conversions and the JPEG helpers:
  # no master needed.
  catkin_add_gtest(test_recorder_common
    test/gtest/test_recorder_stream_table.cpp
    test/gtest/test_recorder_config.cpp
    test/gtest/test_recorder_camera_latency.cpp
    test/gtest/test_recorder_conversions.cpp
    test/gtest/test_recorder_jpeg.cpp
    test/gtest/test_recorder_file_io.cpp)
  if(TARGET test_recorder_common)
    target_link_libraries(test_recorder_common surgsync_recorder_common GTest::gtest_main)
  endif()
endif()
