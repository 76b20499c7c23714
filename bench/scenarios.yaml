# Benchmark scenarios of `make bench` (bench/run.py; logic in src/surgsync/bench/scenarios.py).
# `sim` entries are sim.launch arguments (config/sim.yaml holds every other simulator default);
# `recorder` entries are the arguments record_online.launch and record_offline.launch share
# (arms, side_camera, image_transport raw|compressed, nodelet true|false; left out: a node).
# Per scenario also: `recorders` (default online, offline; rosbag only in node scenarios with raw
# cameras), `synced_subscriber` (an online run starts synced_echo.py on /online_recorder/synced,
# so that the recorder publishes its live packets and measures their publication latency),
# `targets` (issue #12 item 5 and #15 targets are checked on it) and `detached_match_fps`.
durations_s:
  full: 20.0      # recorded seconds per scenario and recorder (make bench)
  quick: 4.0      # bench/run.py --quick (development)
warmup_s: 3.0     # each recorder's simulator runs this long before the recorder starts (nodelet:
                  # the manager's CPU over its last 2 s is camera_sim's own)
source_rate_tolerance: 0.95   # a run where the simulator achieved less than this share of a nominal rate is marked, not counted

# `rosbag record` as a careful user runs it for 1080p raw images (see docs/performance.md, "rosbag settings"):
rosbag:
  buffsize_mb: 4096   # --buffsize: the in-memory queue between subscribers and the writer (default 256 MB
                      # holds < 0.3 s of 1080p stereo+side raw video; overflow drops messages)
  chunksize_kb: 8192  # --chunksize: one chunk holds a whole 6 MB frame instead of one per message (default 768)
  tcpnodelay: true    # --tcpnodelay: no Nagle delay on the 1 kHz kinematic topics

# What `make bench` runs (about 12 min on a 2-core machine); --scenario NAME picks others, --scenario all every one.
default_scenarios: [paper-nodelet-compressed, paper-nodelet-raw, paper-node-compressed, paper-node-raw]

# The paper's streams: stereo 1920x1080 @ 60 Hz + side 1920x1080 @ 30 Hz, PSM1+PSM2+ECM all topics @ 1 kHz.
paper_sim: &paper_sim {arms: "PSM1 PSM2 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, side_rate_hz: 30,
                       enable_side: true, rate_hz: 1000}

scenarios:
  - name: paper-nodelet-compressed
    description: paper streams, JPEG cameras (camera_sim replays 60 encoded frames per camera); camera_sim and the recorder in one nodelet manager
    sim: {<<: *paper_sim, image_transport: compressed}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true, nodelet: true, image_transport: compressed}
    synced_subscriber: true
    targets: true
    detached_match_fps: 10.0     # the paper's offline clips: 10 Hz with the side camera
  - name: paper-nodelet-raw
    description: paper streams, raw bgr8 cameras; camera_sim and the recorder in one nodelet manager
    sim: *paper_sim
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true, nodelet: true, image_transport: raw}
    synced_subscriber: true
    targets: true
    detached_match_fps: 10.0
  - name: paper-node-compressed
    description: paper streams, JPEG cameras (replayed); the recorder a node of its own (JPEG over TCP)
    sim: {<<: *paper_sim, image_transport: compressed}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true, nodelet: false, image_transport: compressed}
    synced_subscriber: true
    targets: true
    detached_match_fps: 10.0
  - name: paper-node-raw
    description: paper streams, raw bgr8 cameras; the recorder a node of its own (raw images over TCP; the path of the 2026-12-14 results)
    sim: *paper_sim
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true, nodelet: false, image_transport: raw}
    recorders: [online, offline, rosbag]
    synced_subscriber: true
    targets: true
    detached_match_fps: 10.0
  - name: no-side
    description: stereo 1920x1080 @ 60 Hz, PSM1+PSM2+ECM @ 1 kHz, no side camera (node, raw)
    sim: {arms: "PSM1 PSM2 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, enable_side: false,
          rate_hz: 1000}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: false}
    recorders: [online, offline, rosbag]
    detached_match_fps: 15.0     # the paper's offline clips without the side camera: 15 Hz
  - name: 720p
    description: stereo 1280x720 @ 60 Hz + side 1280x720 @ 30 Hz, PSM1+PSM2+ECM @ 1 kHz (node, raw)
    sim: {arms: "PSM1 PSM2 ECM", width: 1280, height: 720, stereo_rate_hz: 60, side_rate_hz: 30,
          enable_side: true, rate_hz: 1000}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true}
    recorders: [online, offline, rosbag]
    detached_match_fps: 10.0
  - name: stress
    description: PSM1+PSM2+PSM3+ECM @ 1 kHz with 2 ms delivery jitter and 20-sample bursts every 0.5 s, stereo 1920x1080 @ 60 Hz (node, raw)
    sim: {arms: "PSM1 PSM2 PSM3 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, enable_side: false,
          rate_hz: 1000, jitter_ms: 2.0, burst_period_s: 0.5, burst_samples: 20}
    recorder: {arms: "PSM1 PSM2 PSM3 ECM", side_camera: false}
    recorders: [online, offline, rosbag]
    detached_match_fps: 15.0
