# Every executable Python script in nodes/ is installed as a rosrun-able node.
file(GLOB SURGSYNC_PY_NODES ${PROJECT_SOURCE_DIR}/nodes/*.py)
if(SURGSYNC_PY_NODES)
  catkin_install_python(PROGRAMS ${SURGSYNC_PY_NODES}
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
