<!-- surgsync nodelets (library: surgsync_nodelets). Load them into one manager with the camera
     nodelet so that images pass as shared pointers: see docs/online_recording.md, "Zero-copy with nodelets". -->
<library path="lib/libsurgsync_nodelets">
  <class name="surgsync/CameraSimNodelet" type="surgsync::nodelets::CameraSimNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Simulated stereo endoscope and side camera (camera_sim), publishing shared image pointers.</description>
  </class>
  <class name="surgsync/OnlineRecorderNodelet" type="surgsync::nodelets::OnlineRecorderNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Online-matching recorder (online_recorder) into an online raw clip.</description>
  </class>
  <class name="surgsync/RawLoggerNodelet" type="surgsync::nodelets::RawLoggerNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Offline raw logger (raw_logger): every frame and every sample.</description>
  </class>
</library>
