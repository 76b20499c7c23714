# reliability tests (fault injection); owner: reliability part. Test list and what each proves:
# docs/reliability.md. The Python tests (test/python/test_reliability_*.py, test_fuzz_*.py) are
# run by pytest; here only the rostests, which need the recorders (and the simulator) built.
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  if(TARGET online_recorder AND TARGET raw_logger)
    add_rostest(test/rostest/reliability_bad_config.test DEPENDENCIES online_recorder raw_logger)
    if(TARGET dvrk_sim AND TARGET camera_sim)
      foreach(reliability_test faults stop resources)
        add_rostest(test/rostest/reliability_${reliability_test}.test
          DEPENDENCIES online_recorder raw_logger dvrk_sim camera_sim)
      endforeach()
    endif()
  endif()
endif()
