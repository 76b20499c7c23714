cmake_minimum_required(VERSION 3.10)
project(surgsync)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS
  roscpp rospy std_msgs std_srvs sensor_msgs geometry_msgs cv_bridge message_generation)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Threads REQUIRED)

catkin_python_setup()

# The live synchronized packets of the online recorder (~synced): msg/*.msg, for C++ and Python.
add_message_files(FILES ArmSample.msg ContactState.msg SyncedImage.msg SyncedFrame.msg)
generate_messages(DEPENDENCIES std_msgs sensor_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp std_msgs std_srvs sensor_msgs geometry_msgs cv_bridge message_runtime)

include_directories(include ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# One file per component, so that each part's targets and tests sit beside each other.
# -DSURGSYNC_COMPONENTS=sim lets a developer build one part alone. The default is not cached, so
# an existing workspace picks up components added later.
if(NOT DEFINED SURGSYNC_COMPONENTS)
  set(SURGSYNC_COMPONENTS sim recorder_common online_recorder raw_logger nodelets)
endif()
# The fast PNG encoder: a shared library, also loaded by the Python clip writer (ctypes).
include(cmake/png.cmake)
include(cmake/dvrk.cmake)
foreach(component ${SURGSYNC_COMPONENTS})
  include(cmake/${component}.cmake)
endforeach()
include(cmake/cross_checks.cmake)
include(cmake/contact.cmake)
include(cmake/reliability.cmake)
include(cmake/python_nodes.cmake)

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
