# The dVRK interface table (include/surgsync/dvrk/interface.h): arm topics, message kinds, arm
# list, list splitting. No ROS; linked by the simulator's and the recorders' libraries, so it is
# built before the components (and with -DSURGSYNC_COMPONENTS=sim alone).
add_library(surgsync_dvrk src/dvrk/interface.cpp)
install(TARGETS surgsync_dvrk
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
