# online_recorder: nearest-sample matching at record time into an online raw clip.
# Needs recorder_common (the shared subscription/config layer).
find_path(LIBDEFLATE_INCLUDE_DIR libdeflate.h REQUIRED)
find_library(LIBDEFLATE_LIBRARY deflate REQUIRED)

add_library(surgsync_online
  src/online/clip_frame.cpp
  src/online/clip_writer.cpp
  src/online/latency_stats.cpp
  src/online/online_config.cpp
  src/online/online_recorder.cpp
  src/online/online_recorder_finish.cpp
  src/online/png_effort_control.cpp
  src/online/png_encoder.cpp
  src/online/recording_report.cpp
  src/online/synced_frame.cpp
  src/online/synced_publisher.cpp
  src/online/thread_priority.cpp)
add_dependencies(surgsync_online ${PROJECT_NAME}_generate_messages_cpp)
target_include_directories(surgsync_online PUBLIC ${LIBDEFLATE_INCLUDE_DIR})
target_compile_definitions(surgsync_online PRIVATE SURGSYNC_VERSION="${surgsync_VERSION}")
target_link_libraries(surgsync_online PUBLIC surgsync_recorder_common surgsync_png
  ${LIBDEFLATE_LIBRARY})

add_executable(online_recorder nodes/online_recorder.cpp)
target_link_libraries(online_recorder surgsync_online)

install(TARGETS surgsync_online online_recorder
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# PNG encoder timing at 1080p (prints numbers; not a test): rosrun surgsync png_encode_bench
add_executable(png_encode_bench bench/png_encode_bench.cpp)
target_link_libraries(png_encode_bench surgsync_online)
# Writer-pool packets/s at 1080p without ROS: rosrun surgsync online_writer_bench
add_executable(online_writer_bench bench/online_writer_bench.cpp)
target_link_libraries(online_writer_bench surgsync_online)

if(CATKIN_ENABLE_TESTING)
  # Matching policy, queue, PNG encoder, clip writer and report: no master needed.
  catkin_add_gtest(test_online_recorder
    test/gtest/test_online_sync_policy.cpp
    test/gtest/test_online_packet_queue.cpp
    test/gtest/test_online_clip.cpp
    test/gtest/test_png_effort_control.cpp
    test/gtest/test_online_thread_priority.cpp)
  if(TARGET test_online_recorder)
    target_link_libraries(test_online_recorder surgsync_online GTest::gtest_main)
  endif()
  # Real nodes: the recorder against the simulator (dvrk_sim, camera_sim); asserts on the clip.
  find_package(rostest REQUIRED)
  add_rostest(test/rostest/online_record_sim.test)
  add_rostest(test/rostest/online_stop_under_load.test)
  # Live packets on ~synced equal the clip's frames; a slow subscriber costs the clip nothing.
  add_rostest(test/rostest/synced_publish.test)
  # latency_probe.py's file applied by both recorders: true error <= 1 ms mean (simulator truth).
  add_rostest(test/rostest/latency_record.test)
  # Bad parameters: needs a master only to hold them.
  add_rostest(test/rostest/online_bad_config.test)
endif()
