# Benchmark scenarios of `make bench` (bench/run.py; logic in src/surgsync/bench/scenarios.py).
# `sim` entries are sim.launch arguments (config/sim.yaml holds every other simulator default);
# `recorder` entries are the arguments record_online.launch and record_offline.launch share.
durations_s:
  full: 20.0      # recorded seconds per scenario and recorder (make bench)
  quick: 4.0      # bench/run.py --quick (development)
warmup_s: 3.0     # the simulator runs this long before the first recorder starts
source_rate_tolerance: 0.95   # a run where the simulator achieved less than this share of a nominal rate is marked, not counted

# `rosbag record` as a careful user runs it for 1080p raw images (see the README, section benchmarks):
rosbag:
  buffsize_mb: 4096   # --buffsize: the in-memory queue between subscribers and the writer (default 256 MB
                      # holds < 0.3 s of 1080p stereo+side raw video; overflow drops messages)
  chunksize_kb: 8192  # --chunksize: one chunk holds a whole 6 MB frame instead of one per message (default 768)
  tcpnodelay: true    # --tcpnodelay: no Nagle delay on the 1 kHz kinematic topics

scenarios:
  - name: paper
    description: stereo 1920x1080 @ 60 Hz + side 1920x1080 @ 30 Hz, PSM1+PSM2+ECM all topics @ 1 kHz
    sim: {arms: "PSM1 PSM2 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, side_rate_hz: 30,
          enable_side: true, rate_hz: 1000}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true}
    detached_match_fps: 10.0     # the paper's offline clips: 10 Hz with the side camera
  - name: no-side
    description: stereo 1920x1080 @ 60 Hz, PSM1+PSM2+ECM @ 1 kHz, no side camera
    sim: {arms: "PSM1 PSM2 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, enable_side: false,
          rate_hz: 1000}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: false}
    detached_match_fps: 15.0     # the paper's offline clips without the side camera: 15 Hz
  - name: 720p
    description: stereo 1280x720 @ 60 Hz + side 1280x720 @ 30 Hz, PSM1+PSM2+ECM @ 1 kHz
    sim: {arms: "PSM1 PSM2 ECM", width: 1280, height: 720, stereo_rate_hz: 60, side_rate_hz: 30,
          enable_side: true, rate_hz: 1000}
    recorder: {arms: "PSM1 PSM2 ECM", side_camera: true}
    detached_match_fps: 10.0
  - name: stress
    description: PSM1+PSM2+PSM3+ECM @ 1 kHz with 2 ms delivery jitter and 20-sample bursts every 0.5 s, stereo 1920x1080 @ 60 Hz
    sim: {arms: "PSM1 PSM2 PSM3 ECM", width: 1920, height: 1080, stereo_rate_hz: 60, enable_side: false,
          rate_hz: 1000, jitter_ms: 2.0, burst_period_s: 0.5, burst_samples: 20}
    recorder: {arms: "PSM1 PSM2 PSM3 ECM", side_camera: false}
    detached_match_fps: 15.0
