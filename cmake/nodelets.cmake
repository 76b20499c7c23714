# nodelets: camera_sim, online_recorder and raw_logger as nodelets (src/nodelets/, plugins in
# nodelet_plugins.xml), so that a camera and a recorder share one process and images pass as
# shared pointers. Thin wrappers: the node classes and their lifecycle (recorder::runRecording)
# are the nodes'. Needs the sim, online_recorder and raw_logger components.
find_package(nodelet REQUIRED)
find_package(pluginlib REQUIRED)

if(TARGET surgsync_sim_nodes AND TARGET surgsync_online AND TARGET surgsync_raw_logger)
  add_library(surgsync_nodelets
    src/nodelets/camera_sim_nodelet.cpp
    src/nodelets/online_recorder_nodelet.cpp
    src/nodelets/raw_logger_nodelet.cpp)
  target_include_directories(surgsync_nodelets PRIVATE ${nodelet_INCLUDE_DIRS}
    ${pluginlib_INCLUDE_DIRS})
  target_link_libraries(surgsync_nodelets surgsync_sim_nodes surgsync_online surgsync_raw_logger
    ${nodelet_LIBRARIES} ${pluginlib_LIBRARIES})
  install(TARGETS surgsync_nodelets
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

  if(CATKIN_ENABLE_TESTING)
    find_package(rostest REQUIRED)
    # Both recorders as nodelets beside camera_sim in one manager: clip valid, every frame logged.
    add_rostest(test/rostest/nodelet_record.test DEPENDENCIES surgsync_nodelets)
  endif()
else()
  message(STATUS "surgsync: nodelets skipped (need the sim, online_recorder and raw_logger components)")
endif()
