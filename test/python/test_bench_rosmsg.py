"""surgsync.bench.rosmsg: header stamps and bgr8 pixels from serialized ROS 1 messages."""
import struct

import numpy as np
import pytest

from surgsync.bench.rosmsg import MessageFormatError, header_stamp_ns, image_bgr8
from surgsync.sim.ground_truth import decode_capture_time_ns, encode_time_code


def ros_string(text: str) -> bytes:
    raw = text.encode()
    return struct.pack("<I", len(raw)) + raw


def serialized_image(pixels: np.ndarray, sec=12, nsec=345, encoding="bgr8", pad=0) -> bytes:
    """sensor_msgs/Image as roscpp serializes it (rows may be padded to a longer step)."""
    height, width = pixels.shape[:2]
    step = 3 * width + pad
    rows = np.zeros((height, step), dtype=np.uint8)
    rows[:, :3 * width] = pixels.reshape(height, 3 * width)
    data = rows.tobytes()
    return (struct.pack("<III", 7, sec, nsec) + ros_string("left_camera") + struct.pack("<II", height, width)
            + ros_string(encoding) + struct.pack("<BI", 0, step) + struct.pack("<I", len(data)) + data)


def test_header_stamp():
    assert header_stamp_ns(struct.pack("<III", 1, 1_700_000_000, 5) + ros_string("x")) == 1_700_000_000_000_000_005
    with pytest.raises(MessageFormatError, match="shorter"):
        header_stamp_ns(b"\0" * 8)


@pytest.mark.parametrize("pad", [0, 4])
def test_image_pixels_carry_the_simulator_time_code(pad):
    pixels = np.full((120, 256, 3), 90, dtype=np.uint8)
    encode_time_code(1_234_567_890_123, pixels)
    stamp_ns, view = image_bgr8(serialized_image(pixels, pad=pad))
    assert stamp_ns == 12 * 1_000_000_000 + 345
    assert view.shape == (120, 256, 3) and np.array_equal(view, pixels)
    assert decode_capture_time_ns(view) == 1_234_567_890_123


def test_wrong_encoding_and_truncation_are_refused():
    pixels = np.zeros((4, 200, 3), dtype=np.uint8)
    with pytest.raises(MessageFormatError, match="mono8"):
        image_bgr8(serialized_image(pixels, encoding="mono8"))
    with pytest.raises(MessageFormatError, match="does not match"):
        image_bgr8(serialized_image(pixels)[:-10])
