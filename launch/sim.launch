<!-- Simulated dVRK (dvrk_sim) and camera rig (camera_sim). Every parameter and its default is in
     config/sim.yaml; an argument left empty keeps that value.
     Example: roslaunch surgsync sim.launch arms:="PSM1 PSM2 PSM3 ECM" width:=1280 height:=720 -->
<launch>
  <arg name="config" default="$(find surgsync)/config/sim.yaml" doc="parameter file"/>
  <arg name="seed" default="" doc="trajectory seed (both nodes)"/>
  <arg name="arms" default="" doc="arms, e.g. 'PSM1 PSM2 PSM3 ECM' (both nodes)"/>
  <arg name="operator_profile" default="" doc="none, novice, intermediate or expert (both nodes)"/>
  <arg name="operator_seed" default="" doc="the operator's skill within the profile's level (both nodes)"/>
  <arg name="rate_hz" default="" doc="arm topic rate"/>
  <arg name="cp_message_type" default="" doc="PoseStamped or TransformStamped"/>
  <arg name="stereo_rate_hz" default="" doc="endoscope frame rate"/>
  <arg name="side_rate_hz" default="" doc="side camera frame rate"/>
  <arg name="width" default="" doc="image width of every camera"/>
  <arg name="height" default="" doc="image height of every camera"/>
  <arg name="enable_side" default="" doc="true/false: side camera"/>
  <arg name="stereo_latency_ms" default=""/>
  <arg name="stereo_jitter_ms" default=""/>
  <arg name="side_latency_ms" default=""/>
  <arg name="side_jitter_ms" default=""/>
  <arg name="jitter_ms" default="" doc="kinematics delivery jitter"/>
  <arg name="burst_period_s" default=""/>
  <arg name="burst_samples" default=""/>
  <arg name="pause_arm" default=""/>
  <arg name="pause_start_s" default=""/>
  <arg name="pause_duration_s" default=""/>
  <arg name="zero_stamp_arm" default=""/>
  <arg name="zero_stamp_period_s" default=""/>
  <arg name="image_transport" default="" doc="raw (bgr8 image_raw) or compressed (JPEG image_raw/compressed); sim.yaml: raw"/>
  <arg name="compressed_replay_frames" default="" doc="compressed: JPEG frames per camera encoded once and replayed (0: encode every frame)"/>
  <arg name="publish_log" default="" doc="dvrk_sim publish log file"/>
  <arg name="camera_publish_log" default="" doc="camera_sim publish log file"/>
  <arg name="output" default="screen"/>
  <arg name="manager" default="" doc="nodelet manager to load camera_sim into (zero-copy images to recorder nodelets there); empty: a node of its own"/>

  <rosparam command="load" file="$(arg config)"/>

  <!-- One place that maps an argument onto node parameters; empty arguments set nothing. -->
  <param if="$(eval seed != '')" name="dvrk_sim/seed" type="int" value="$(arg seed)"/>
  <param if="$(eval seed != '')" name="camera_sim/seed" type="int" value="$(arg seed)"/>
  <param if="$(eval operator_profile != '')" name="dvrk_sim/operator_profile" type="str" value="$(arg operator_profile)"/>
  <param if="$(eval operator_profile != '')" name="camera_sim/operator_profile" type="str" value="$(arg operator_profile)"/>
  <param if="$(eval operator_seed != '')" name="dvrk_sim/operator_seed" type="int" value="$(arg operator_seed)"/>
  <param if="$(eval operator_seed != '')" name="camera_sim/operator_seed" type="int" value="$(arg operator_seed)"/>
  <param if="$(eval arms != '')" name="dvrk_sim/arms" type="str" value="$(arg arms)"/>
  <param if="$(eval arms != '')" name="camera_sim/arms" type="str" value="$(arg arms)"/>
  <param if="$(eval rate_hz != '')" name="dvrk_sim/rate_hz" type="double" value="$(arg rate_hz)"/>
  <param if="$(eval cp_message_type != '')" name="dvrk_sim/cp_message_type" value="$(arg cp_message_type)"/>
  <param if="$(eval jitter_ms != '')" name="dvrk_sim/jitter_ms" type="double" value="$(arg jitter_ms)"/>
  <param if="$(eval burst_period_s != '')" name="dvrk_sim/burst_period_s" type="double" value="$(arg burst_period_s)"/>
  <param if="$(eval burst_samples != '')" name="dvrk_sim/burst_samples" type="int" value="$(arg burst_samples)"/>
  <param if="$(eval pause_arm != '')" name="dvrk_sim/pause_arm" value="$(arg pause_arm)"/>
  <param if="$(eval pause_start_s != '')" name="dvrk_sim/pause_start_s" type="double" value="$(arg pause_start_s)"/>
  <param if="$(eval pause_duration_s != '')" name="dvrk_sim/pause_duration_s" type="double" value="$(arg pause_duration_s)"/>
  <param if="$(eval zero_stamp_arm != '')" name="dvrk_sim/zero_stamp_arm" value="$(arg zero_stamp_arm)"/>
  <param if="$(eval zero_stamp_period_s != '')" name="dvrk_sim/zero_stamp_period_s" type="double" value="$(arg zero_stamp_period_s)"/>
  <param if="$(eval publish_log != '')" name="dvrk_sim/publish_log" value="$(arg publish_log)"/>
  <param if="$(eval camera_publish_log != '')" name="camera_sim/publish_log" value="$(arg camera_publish_log)"/>
  <param if="$(eval image_transport != '')" name="camera_sim/image_transport" type="str" value="$(arg image_transport)"/>
  <param if="$(eval compressed_replay_frames != '')" name="camera_sim/compressed_replay_frames" type="int" value="$(arg compressed_replay_frames)"/>
  <param if="$(eval stereo_rate_hz != '')" name="camera_sim/stereo_rate_hz" type="double" value="$(arg stereo_rate_hz)"/>
  <param if="$(eval side_rate_hz != '')" name="camera_sim/side_rate_hz" type="double" value="$(arg side_rate_hz)"/>
  <param if="$(eval width != '')" name="camera_sim/stereo_width" type="int" value="$(arg width)"/>
  <param if="$(eval width != '')" name="camera_sim/side_width" type="int" value="$(arg width)"/>
  <param if="$(eval height != '')" name="camera_sim/stereo_height" type="int" value="$(arg height)"/>
  <param if="$(eval height != '')" name="camera_sim/side_height" type="int" value="$(arg height)"/>
  <param if="$(eval enable_side != '')" name="camera_sim/enable_side" type="bool" value="$(arg enable_side)"/>
  <param if="$(eval stereo_latency_ms != '')" name="camera_sim/stereo_latency_ms" type="double" value="$(arg stereo_latency_ms)"/>
  <param if="$(eval stereo_jitter_ms != '')" name="camera_sim/stereo_jitter_ms" type="double" value="$(arg stereo_jitter_ms)"/>
  <param if="$(eval side_latency_ms != '')" name="camera_sim/side_latency_ms" type="double" value="$(arg side_latency_ms)"/>
  <param if="$(eval side_jitter_ms != '')" name="camera_sim/side_jitter_ms" type="double" value="$(arg side_jitter_ms)"/>

  <node pkg="surgsync" type="dvrk_sim" name="dvrk_sim" output="$(arg output)" required="true"/>
  <!-- As a nodelet it keeps its name (camera_sim), so its parameters are the same. -->
  <node if="$(eval manager == '')" pkg="surgsync" type="camera_sim" name="camera_sim"
        output="$(arg output)" required="true"/>
  <node unless="$(eval manager == '')" pkg="nodelet" type="nodelet" name="camera_sim"
        args="load surgsync/CameraSimNodelet $(arg manager)" output="$(arg output)" required="true"/>
</launch>
