# annotate.py (the annotation GUI): every option with its default. The GUI needs no ROS master,
# so these are command-line options (--name value), not ~parameters.
vocabulary: ""              # workflow vocabulary JSON; "" = config/workflow_vocabulary.json
autosave_interval_s: 30     # save changed labels this often; 0 turns autosave off
prefetch_ahead_frames: 24   # frames decoded ahead of the cursor in the playback direction
prefetch_threads: 2         # decoding threads
display_height_px: 540      # each camera image is scaled down to this height for display
all_cameras: false          # start with right and side beside left (toggle with V)
