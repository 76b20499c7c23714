<?xml version="1.0"?>
<package format="2">
  <name>surgsync</name>
  <version>0.1.0</version>
  <description>
    Time-synchronized multi-modal data recording for the da Vinci Research Kit (dVRK):
    online-matching recorder, offline raw logger with detached matching, contact-sensor bridge,
    simulated dVRK and cameras with ground truth, and post-collection tools.
  </description>
  <maintainer email="surgsync@example.org">surgsync developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <!-- msg/: the live synchronized packets (~synced) -->
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>cv_bridge</depend>
  <depend>libopencv-dev</depend>
  <depend>roslib</depend>
  <depend>yaml-cpp</depend>
  <depend>topic_tools</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <!-- recorders: JSON files, PNG deflate/CRC (deps/debian-packages.txt is the install list) -->
  <build_depend>nlohmann-json-dev</build_depend>
  <depend>libdeflate-dev</depend>
  <depend>libjpeg</depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-h5py</exec_depend>
  <exec_depend>python3-av</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-pyqt5</exec_depend>
  <!-- contact bridge serial source, camera node (GStreamer) -->
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-gi</exec_depend>
  <exec_depend>gstreamer1.0-plugins-base</exec_depend>
  <exec_depend>gstreamer1.0-plugins-good</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
