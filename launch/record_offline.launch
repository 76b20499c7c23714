<!-- Offline raw logger: every frame and every sample into <data_root>/offline_raw/<n>/, matched
     afterwards by `rosrun surgsync detached_match.py <raw_dir>`. Same arguments as
     record_online.launch, plus `codec`. Every parameter and its default: config/recorder.yaml
     (shared) and config/raw_logger.yaml; an argument left empty keeps that value.
     Example: roslaunch surgsync record_offline.launch sim:=true duration_s:=10 side_camera:=true -->
<launch>
  <arg name="arms" default="" doc="recorded arms, e.g. 'PSM1 PSM2 ECM'"/>
  <arg name="camera_ns" default="" doc="stereo rig namespace (default /endoscope)"/>
  <arg name="mono" default="" doc="true: left camera only"/>
  <arg name="side_camera" default="" doc="true: record the side camera too"/>
  <arg name="image_transport" default="raw" doc="raw (sensor_msgs/Image on image_raw) or compressed (JPEG CompressedImage on image_raw/compressed), every camera; with sim:=true camera_sim publishes that way"/>
  <arg name="data_root" default="" doc="raw logs go to DATA_ROOT/offline_raw/N/"/>
  <arg name="duration_s" default="" doc="s; stop after this long (0: until q, Ctrl-C or ~stop)"/>
  <arg name="duration" default="" doc="deprecated name of duration_s (still accepted; duration_s wins)"/>
  <arg name="latency_file" default="" doc="camera latencies measured by latency_probe.py (JSON); empty: the *_latency_ms args"/>
  <arg name="left_latency_ms" default="" doc="left camera capture latency (header stamp - capture time), ms"/>
  <arg name="right_latency_ms" default="" doc="right camera capture latency, ms"/>
  <arg name="side_latency_ms" default="" doc="side camera capture latency, ms"/>
  <arg name="user_id" default=""/>
  <arg name="skill_level" default="" doc="Expert | Intermediate | Novice | Others"/>
  <arg name="case_type" default="" doc="Clinical | Ex-vivo | Table-Top Phantom | Digital Simulation | Physical Simulation | Others"/>
  <arg name="tool_types" default="" doc="PSM1:LARGE_NEEDLE_DRIVER_400006 PSM2:... (dVRK tool definition names) into meta_data.json for process.py reproject; sim:=true sets SURGSYNC_SIM"/>
  <arg name="task" default=""/>
  <arg name="codec" default="" doc="mjpeg (fast, default) or ffv1 (lossless)"/>
  <arg name="sim" default="false" doc="true: also start the simulated dVRK, cameras and contact bridge"/>
  <arg name="sim_config" default="$(find surgsync)/config/sim.yaml" doc="parameter file of the simulator (sim:=true)"/>
  <arg name="output" default="screen"/>
  <arg name="nodelet" default="true" doc="true (default): the recorder runs as a nodelet in a manager (with sim:=true camera_sim too; on a rig gscam's nodelet, start_manager:=false): images pass as shared pointers, no copy; false: a node of its own (images over TCP)"/>
  <arg name="manager" default="surgsync_manager" doc="nodelet manager (nodelet:=true)"/>
  <arg name="start_manager" default="true" doc="false: load into a manager started elsewhere (e.g. beside gscam's nodelet)"/>

  <!-- With nodelet:=true the recorder ends the manager when its recording ends, as the node's
       exit ends this launch (required). -->
  <node if="$(eval nodelet and start_manager)" pkg="nodelet" type="nodelet" name="$(arg manager)"
        args="manager" output="$(arg output)" required="true"/>
  <include if="$(arg sim)" file="$(find surgsync)/launch/sim.launch">
    <arg name="config" value="$(arg sim_config)"/>
    <arg name="arms" value="$(arg arms)"/>
    <arg name="enable_side" value="$(arg side_camera)"/>
    <arg name="image_transport" value="$(arg image_transport)"/>
    <arg name="manager" value="$(eval manager if nodelet else '')"/>
  </include>
  <include if="$(arg sim)" file="$(find surgsync)/launch/contact_bridge.launch"/>

  <!-- One node element for both forms: the parameters below are the same. -->
  <node pkg="$(eval 'nodelet' if nodelet else 'surgsync')" type="$(eval 'nodelet' if nodelet else 'raw_logger')"
        args="$(eval ('load surgsync/RawLoggerNodelet ' + manager) if nodelet else '')"
        name="raw_logger" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find surgsync)/config/recorder.yaml"/>
    <rosparam command="load" file="$(find surgsync)/config/raw_logger.yaml"/>
    <param if="$(eval arms != '')" name="arms" type="str" value="$(arg arms)"/>
    <param if="$(eval camera_ns != '')" name="camera_ns" type="str" value="$(arg camera_ns)"/>
    <param if="$(eval mono != '')" name="mono" type="bool" value="$(arg mono)"/>
    <param if="$(eval side_camera != '')" name="side_camera" type="bool" value="$(arg side_camera)"/>
    <param name="image_transport" type="str" value="$(arg image_transport)"/>
    <param if="$(eval data_root != '')" name="data_root" type="str" value="$(arg data_root)"/>
    <param if="$(eval duration_s != '')" name="duration_s" type="double" value="$(arg duration_s)"/>
    <param if="$(eval duration_s == '' and duration != '')" name="duration_s" type="double" value="$(arg duration)"/>
    <param if="$(eval latency_file != '')" name="latency_file" type="str" value="$(arg latency_file)"/>
    <param if="$(eval left_latency_ms != '')" name="left_latency_ms" type="double" value="$(arg left_latency_ms)"/>
    <param if="$(eval right_latency_ms != '')" name="right_latency_ms" type="double" value="$(arg right_latency_ms)"/>
    <param if="$(eval side_latency_ms != '')" name="side_latency_ms" type="double" value="$(arg side_latency_ms)"/>
    <param if="$(eval user_id != '')" name="user_id" type="str" value="$(arg user_id)"/>
    <param if="$(eval skill_level != '')" name="skill_level" type="str" value="$(arg skill_level)"/>
    <param if="$(eval case_type != '')" name="case_type" type="str" value="$(arg case_type)"/>
    <!-- The simulator reports the jaw tip: its clips name the tool type the toolbox projects from. -->
    <param if="$(arg sim)" name="tool_types" type="str" value="PSM1:SURGSYNC_SIM PSM2:SURGSYNC_SIM PSM3:SURGSYNC_SIM"/>
    <param if="$(eval tool_types != '')" name="tool_types" type="str" value="$(arg tool_types)"/>
    <param if="$(eval task != '')" name="task" type="str" value="$(arg task)"/>
    <param if="$(eval codec != '')" name="codec" type="str" value="$(arg codec)"/>
  </node>
</launch>
