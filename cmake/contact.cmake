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
  # Tests that also run other components' nodes, registered only when those are built:
  # <test file>:<component>[,<component>...]
  set(SURGSYNC_CONTACT_ROSTEST_NEEDS
    "test/rostest/contact_sim.test:sim"
    "test/rostest/camera_record_online.test:sim,online_recorder")
  foreach(entry ${SURGSYNC_CONTACT_ROSTEST_NEEDS})
    string(REPLACE ":" ";" entry "${entry}")
    list(GET entry 0 rostest_file)
    list(GET entry 1 needed)
    string(REPLACE "," ";" needed "${needed}")
    list(REMOVE_ITEM SURGSYNC_CONTACT_ROSTESTS ${rostest_file})
    set(have_all TRUE)
    foreach(component ${needed})
      if(NOT component IN_LIST SURGSYNC_COMPONENTS)
        set(have_all FALSE)
      endif()
    endforeach()
    if(have_all)
      list(APPEND SURGSYNC_CONTACT_ROSTESTS ${rostest_file})
    endif()
  endforeach()
  foreach(rostest_file ${SURGSYNC_CONTACT_ROSTESTS})
    add_rostest(${rostest_file})
  endforeach()
endif()
