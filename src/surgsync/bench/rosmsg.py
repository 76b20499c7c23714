"""Fields of serialized ROS 1 messages read straight from their bytes (as a bag stores them), so a
benchmark can scan gigabytes of raw images without deserializing each one. Every message type the
recorders subscribe to starts with std_msgs/Header: uint32 seq, uint32 sec, uint32 nsec, string frame_id
(uint32 length + bytes), little-endian.
"""
from __future__ import annotations

import struct
from typing import Tuple

import numpy as np

from ..units import NS_PER_S

_HEADER = struct.Struct("<III")
_UINT32 = struct.Struct("<I")


class MessageFormatError(ValueError):
    """The bytes are not the serialized message they were taken for."""


def _string_end(data, offset: int) -> int:
    if offset + 4 > len(data):
        raise MessageFormatError("message truncated inside a string length")
    (length,) = _UINT32.unpack_from(data, offset)
    end = offset + 4 + length
    if end > len(data):
        raise MessageFormatError("message truncated inside a string")
    return end


def header_stamp_ns(data) -> int:
    """header.stamp of a serialized message that starts with std_msgs/Header, in ns."""
    if len(data) < _HEADER.size:
        raise MessageFormatError("message shorter than a std_msgs/Header")
    _, sec, nsec = _HEADER.unpack_from(data, 0)
    return sec * NS_PER_S + nsec


def image_bgr8(data) -> Tuple[int, np.ndarray]:
    """(header stamp ns, H x W x 3 uint8 view of the pixels) of a serialized sensor_msgs/Image in bgr8."""
    stamp_ns = header_stamp_ns(data)
    offset = _string_end(data, _HEADER.size)  # after frame_id
    if offset + 8 > len(data):
        raise MessageFormatError("image truncated before height/width")
    height, width = struct.unpack_from("<II", data, offset)
    encoding_end = _string_end(data, offset + 8)
    encoding = bytes(data[offset + 12:encoding_end]).decode("ascii", "replace")
    if encoding != "bgr8":
        raise MessageFormatError(f"image encoding {encoding!r}, expected bgr8")
    if encoding_end + 9 > len(data):
        raise MessageFormatError("image truncated before step")
    (step,) = _UINT32.unpack_from(data, encoding_end + 1)  # after is_bigendian (uint8)
    pixels_at = encoding_end + 5
    (size,) = _UINT32.unpack_from(data, pixels_at)
    if size != step * height or pixels_at + 4 + size > len(data) or step < 3 * width:
        raise MessageFormatError(f"image data of {size} bytes does not match {width}x{height}, step {step}")
    rows = np.frombuffer(data, dtype=np.uint8, count=size, offset=pixels_at + 4).reshape(height, step)
    return stamp_ns, rows[:, :3 * width].reshape(height, width, 3)
