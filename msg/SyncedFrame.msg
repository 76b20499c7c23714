# One synchronized packet of the online recorder, published on ~synced as it is admitted: the
# reference (left) image and, per stream, the sample matched to it (the same samples that the
# clip's frame `frame_index` holds). A stream the packet does not hold (an optional stream with no
# sample within its tolerance) is absent from `stream_ids`, and its message fields are empty.
Header header              # stamp: the reference (left image) header stamp; frame_id: the left camera's
uint64 frame_index         # admission order from 0: the clip frame index when a clip is written
SyncedImage[] images       # left first, then right and side (when recorded)
ArmSample[] arms           # in the recorder's arm order
ContactState[] contacts    # one per PSM with a contact sensor
string[] stream_ids        # every stream present in this packet ("left", "PSM1/measured_js", ...) ...
float64[] offsets_ms       # ... and its sample's stamp minus the reference stamp, in ms
