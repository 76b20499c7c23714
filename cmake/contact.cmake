# contact component: contact-sensor firmware logic test, contact bridge and camera node rostests.
# The nodes themselves are Python (installed by cmake/python_nodes.cmake); nothing to compile here.
if(CATKIN_ENABLE_TESTING)
  # The firmware's threshold rule, compiled for the host (the sketch itself is compile-checked for
  # the UNO by test/python/test_contact_firmware.py).
  catkin_add_gtest(test_contact_logic test/gtest/test_contact_logic.cpp)
  if(TARGET test_contact_logic)
    target_link_libraries(test_contact_logic ${GTEST_MAIN_LIBRARIES})
    target_include_directories(test_contact_logic PRIVATE ${PROJECT_SOURCE_DIR}/firmware/contact_sensor)
    target_compile_definitions(test_contact_logic PRIVATE
      SURGSYNC_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data")
  endif()

  find_package(rostest REQUIRED)
  # rostest, not pytest: these check the real nodes' topics, latching and exit codes on a master.
  file(GLOB SURGSYNC_CONTACT_ROSTESTS RELATIVE ${PROJECT_SOURCE_DIR}
    ${PROJECT_SOURCE_DIR}/test/rostest/contact_*.test ${PROJECT_SOURCE_DIR}/test/rostest/camera_*.test)
  # contact_sim.test runs the simulator's nodes: only when the sim component is built.
  list(REMOVE_ITEM SURGSYNC_CONTACT_ROSTESTS test/rostest/contact_sim.test)
  if("sim" IN_LIST SURGSYNC_COMPONENTS)
    list(APPEND SURGSYNC_CONTACT_ROSTESTS test/rostest/contact_sim.test)
  endif()
  foreach(rostest_file ${SURGSYNC_CONTACT_ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()
endif()
