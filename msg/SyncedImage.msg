# One camera's image in a SyncedFrame, as the recorder received it (no decoding, no conversion).
string camera                         # left | right | side
bool is_compressed                    # true: `compressed` holds it; false: `image`
sensor_msgs/Image image               # raw transport (empty when compressed)
sensor_msgs/CompressedImage compressed  # compressed transport, e.g. JPEG (empty when raw)
