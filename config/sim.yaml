# Simulated dVRK and cameras: every parameter with its default. Loaded by launch/sim.launch;
# launch arguments left empty keep these values. Values shared by both nodes are written once
# (YAML anchors &name / *name) so that the rendered tools always match the published kinematics.
dvrk_sim:
  seed: &seed 20240613          # trajectory seed (ground truth: surgsync.sim.trajectory.arm_state)
  operator_profile: &operator_profile none  # how the simulated operator moves the PSMs: none (reference motion), novice, intermediate, expert (docs/skill_assessment.md)
  operator_seed: &operator_seed 0           # draws the operator's skill within the profile's level (and tremor phases)
  arms: &arms "PSM1 PSM2 ECM"   # simulated arms, any of PSM1 PSM2 PSM3 ECM (space or comma separated)
  hand_eye_dir: &hand_eye_dir "package://surgsync/config/hand_eye"  # <PSM>-registration-open-cv.json
  rate_hz: 1000.0               # publishing rate of every arm topic (dvrk_console_json -p 0.001)
  cp_message_type: PoseStamped  # PoseStamped (dVRK >= 2.2) or TransformStamped (older dVRK)
  setpoint_lead_ms: 5.0         # setpoint_* are the trajectory this much ahead of measured_*
  tissue_depth_m: &tissue_depth 0.104  # the tissue plane's depth along the left camera axis: contact while the tip is deeper
  contact_fill_stamp: false     # false: contact events have stamp 0, as the real dVRK IO (stamp on arrival)
  publish_log: ""               # file recording every published sample (surgsync.sim.publish_log); "" = off
  rate_log_period_s: 5.0        # seconds between achieved-rate log lines
  # fault injection (all off by default; times relative to the node's first sample)
  jitter_ms: 0.0                # each sample delivered up to this late (stamp unchanged)
  burst_period_s: 0.0           # every this many seconds, hold burst_samples and release them at once; 0 = off
  burst_samples: 20             # samples per burst
  pause_arm: ""                 # this arm publishes nothing during the pause window; "" = off
  pause_start_s: 0.0            # pause window start
  pause_duration_s: 0.0         # pause window length
  zero_stamp_arm: ""            # this arm publishes one sample per period with header.stamp 0; "" = off
  zero_stamp_period_s: 0.0      # period of the zero-stamp samples; 0 = off

camera_sim:
  seed: *seed
  operator_profile: *operator_profile  # tools drawn as dvrk_sim moves them
  operator_seed: *operator_seed
  arms: *arms                   # the PSMs among them are drawn
  hand_eye_dir: *hand_eye_dir
  tissue_depth_m: *tissue_depth # the textured tissue plane drawn behind the tools
  publish_log: ""               # file recording every published image (stamp, true capture time, time-code time, replay loop index); "" = off
  rate_log_period_s: 5.0        # seconds between achieved-rate log lines
  image_transport: raw          # raw: bgr8 sensor_msgs/Image on <camera>/image_raw; compressed: JPEG sensor_msgs/CompressedImage on <camera>/image_raw/compressed (an MJPEG grabber's stand-in)
  jpeg_quality: 90              # compressed: JPEG quality 1..100
  compressed_replay_frames: 60  # compressed: N > 0 renders and encodes N frames per camera once at start and replays them with fresh stamps (near-zero CPU; true capture times in the publish log); 0 = render and encode every frame (costly: ~8 ms CPU a 1080p frame, over a core at 2x60 + 30 Hz)
  enable_stereo: true           # publish the stereo endoscope
  stereo_namespace: /endoscope  # <ns>/left/image_raw, <ns>/right/image_raw, .../camera_info
  stereo_rate_hz: 60.0          # capture rate of the (genlocked) left/right pair
  stereo_width: 1920            # image size; intrinsics of the calibration files are scaled to it
  stereo_height: 1080
  stereo_latency_ms: 20.0       # header.stamp = capture time + latency + jitter (capture card delay)
  stereo_jitter_ms: 1.0         # uniform extra delay in [0, jitter], drawn per camera and frame
  left_camera_info_url: package://surgsync/config/calibration/left.yaml
  right_camera_info_url: package://surgsync/config/calibration/right.yaml
  enable_side: true             # publish the side-view camera
  side_namespace: /side         # <ns>/image_raw, <ns>/camera_info
  side_rate_hz: 30.0
  side_width: 1920
  side_height: 1080
  side_latency_ms: 30.0
  side_jitter_ms: 1.0
  side_camera_info_url: package://surgsync/config/calibration/side.yaml

topic_rates:                    # nodes/topic_rates (demo and benchmarks), rosrun-style ~params
  duration_s: 5.0               # measuring window
  settle_s: 1.0                 # time to discover and connect to the topics before measuring
  topics: ""                    # space-separated topics; "" = every advertised topic but /rosout*
  json: ""                      # write the measured rates as JSON here; "" = print only
