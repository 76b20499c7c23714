# Offline raw logger (nodes/raw_logger.cpp); the stream selection and meta data parameters are
# shared with the online recorder and live in config/recorder.yaml. Formats: docs/raw_log_format.md.
codec: mjpeg           # mjpeg: concatenated JPEGs, fast, survives kill -9 frame by frame | ffv1: lossless Matroska (slow)
jpeg_quality: 90       # mjpeg only, 1..100; raw cameras only (a compressed camera's JPEG is stored as received)
queue_size: 30         # frames per camera waiting for its encoder thread; a frame that finds it full is dropped (counted)
flush_period_ms: 100   # kinematic logs are handed to the kernel at least this often (0 < value <= 100)
container_fps: 60.0    # frame rate written into the ffv1 container header (playback only; matching uses the timetable)
status_period_s: 5.0   # s between status lines while recording (0: none); was status_period (still read, with a warning)
