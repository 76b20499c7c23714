# online_recorder parameters beyond the shared ones of config/recorder.yaml (both are loaded into
# the node's private namespace by launch/record_online.launch). Every parameter with its default.
tolerance_ms: 10.0        # a packet is admitted only if every required stream has a sample this close to the left image stamp
side_tolerance_ms: 20.0   # the side camera's own tolerance (30 Hz: frames 33 ms apart)
contact_max_age_ms: 500.0 # held contact state: the latest at or before the left stamp, if no older than this
arrival_wait_ms: 900.0    # a stream with no sample after the left stamp yet: wait this long past stamp + tolerance before deciding (a simulated dVRK on a saturated 2-core machine lagged up to 0.37 s, and its samples then arrived later still)
buffer_span_s: 1.0        # s of stamps kept per stream (1 kHz kinematics: ~1000 samples); was buffer_span (still read, with a warning)
max_stamp_lead_ms: 500.0  # a sample stamped further ahead of its arrival time is a clock jump: never used, counted
queue_size: 16            # matched packets waiting for the writers; when full the oldest is dropped (counted)
writer_threads: 2         # PNG/JSON writer threads: one per core (4 on 2 cores wrote 25 packets/s where 2 wrote 30: more threads only contend for the caches)
png_encoder: fast         # fast (surgsync's own, default: 8 ms per 1080p frame) | libdeflate (30 ms) | opencv (cv::imencode, ~130 ms)
png_effort: 2             # fast encoder: 2 best filter per row (ratio ~3.3) | 1 Up filter (~2.9, 1.5x faster) | 0 stored (ratio 1, 4x faster)
adaptive_png_effort: true # fast encoder: while the writer queue is over half full, lower the effort one step (counted in the report); raise it back once it drains
min_png_effort: 1         # adaptive effort never goes below this: stored PNGs (0) triple the bytes, and the kernel's copying and writeback of them cost more CPU than the encoding they save
jpeg_decode: accurate     # compressed cameras, decoded once per written frame: accurate (libjpeg defaults: the pixels cv2.imdecode gives, 6.5 ms per 1080p frame) | fast (fast integer DCT, chroma replicated: 5.3 ms, but ~15x the mean error against the camera image)
png_compression: 1        # libdeflate / opencv only: zlib level 0 (stored) .. 9 (smallest, slowest)
dataset: online           # clips go to <data_root>/<dataset>/<n>/; must start with "online"
write: true               # false: match and publish on ~synced only (live use, e.g. inference): no clip is written
publish_synced: true      # publish every admitted packet live on ~synced (surgsync/SyncedFrame; converted only while somebody subscribes)
synced_queue_size: 4      # packets waiting for the ~synced publisher; full: the oldest is dropped (counted), matching and writing never wait
realtime_priority: 0      # SCHED_FIFO priority (1-99) of the matching and ~synced threads where the system grants it (RLIMIT_RTPRIO / CAP_SYS_NICE), else normal with a warning; 0 (default): normal scheduling. Shortens the handoff/publish tails but costs the writers ~17 % on 2 cores (docs/online_recording.md#thread-priorities)
status_period_s: 1.0      # s between live status lines (0: none); was status_period (still read, with a warning)
