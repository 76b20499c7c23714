# Stream selection and clip meta data shared by the online recorder and the offline raw logger
# (read by surgsync::recorder::readRecorderConfig from the node's private namespace).
# Lists may also be given as one string ("PSM1 PSM2 ECM"), as roslaunch args do.
arms: [PSM1, PSM2, ECM]     # any of PSM1 PSM2 PSM3 ECM; topics /<ARM>/measured_js, ... (docs/recorder_common.md)
camera_ns: /endoscope       # stereo rig: <camera_ns>/{left,right}/{image_raw,camera_info}
mono: false                 # true: left camera only
side_camera: false          # record <side_ns>/image_raw too (optional stream)
side_ns: /side
image_transport: raw        # every camera: raw = sensor_msgs/Image on <camera>/image_raw; compressed = JPEG sensor_msgs/CompressedImage on <camera>/image_raw/compressed (MJPEG grabbers; stored undecoded by the raw logger's mjpeg codec)
side_image_transport: ""    # the side camera's, when it differs (raw | compressed); "": as image_transport
contact: true               # record the latched contact state /<PSM>/contact
contact_arms: []            # PSMs with a contact sensor; empty list = every recorded PSM
data_root: ~/surgsync_data  # clips go to <data_root>/online/<n>/ (offline: offline_raw/<n>/)
calibration_dir: ""         # folder with left.yaml, right.yaml[, stereo_calib_params.json]; "": from camera_info
hand_eye_dir: ""            # every *.json in it is copied to hand_eye_calibration/; "": folder left empty
duration_s: 0.0             # s; stop after this long (0: until q, Ctrl-C or ~stop); was duration (still read, with a warning)
no_data_warning_s: 3.0      # s; warn about each topic that received nothing this long after start; was no_data_warning (still read, with a warning)
# Capture latency of each camera (header stamp - time the frame was taken; a grabber stamps on
# arrival). The online recorder matches on stamp - latency; the raw logger keeps raw stamps and
# records the latency for detached_match.py. 0 = uncalibrated (said in the log and the report).
left_latency_ms: 0.0
right_latency_ms: 0.0
side_latency_ms: 0.0
latency_file: ""            # latency_probe.py's JSON ({camera: {latency_ms, ...}}): overrides the three above for the cameras it names
nodelet_exit_when_done: true  # nodelet only: when the recording ends (~duration_s, ~stop) shut the manager down, as the node exits; false: leave it and its other nodelets (cameras) running
# meta_data.json ("" is written as null)
user_id: ""
skill_level: ""             # Expert | Intermediate | Novice | Others
case_type: ""               # Clinical | Ex-vivo | Table-Top Phantom | Digital Simulation | Physical Simulation | Others
tools: ""                   # "PSM1:Large_Needle_Driver PSM2:Prograsp_Forceps" or a dict {PSM1: ..., PSM2: ...}
tool_types: ""              # "PSM1:LARGE_NEEDLE_DRIVER_400006 ..." or a dict: dVRK tool definition names for reproject (sim:=true: SURGSYNC_SIM); "": the toolbox's default
task: ""
