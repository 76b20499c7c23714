"""ROS messages from a bag -> raw-log samples, as the recorders' conversions.cpp converts them.

Messages come deserialized with the definitions stored in the bag, so only field names matter
(``_type`` says what a message is). Every function returns the sample or raises Rejected with the
reason (counted and reported once per stream, like the subscriber's rejected messages).
"""
from __future__ import annotations

import struct
from typing import List, Optional, Sequence, Tuple

import cv2
import numpy as np

from ..clip.calibration import CameraCalibration
from ..rawlog.writer import jpeg_length_to_end_of_image

JPEG_START_OF_IMAGE = b"\xff\xd8"
# Start-of-frame markers (baseline, extended, progressive, lossless...): they carry the image size.
SOF_MARKERS = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
# Encodings fromImage accepts -> OpenCV conversion to BGR (None: already BGR).
RAW_ENCODINGS = {"bgr8": None, "rgb8": cv2.COLOR_RGB2BGR, "bgra8": cv2.COLOR_BGRA2BGR,
                 "rgba8": cv2.COLOR_RGBA2BGR, "mono8": cv2.COLOR_GRAY2BGR}
CHANNELS = {"bgr8": 3, "rgb8": 3, "bgra8": 4, "rgba8": 4, "mono8": 1}


class Rejected(ValueError):
    """A message that cannot be a sample of its stream (wrong type, encoding, empty...)."""


def stamp_ns(message) -> int:
    try:
        return int(message.header.stamp.to_nsec())
    except AttributeError as err:
        raise Rejected(f"message type {getattr(message, '_type', '?')} has no header stamp") from err


def stamp_ns_or_zero(message) -> int:
    try:
        return stamp_ns(message)
    except Rejected:
        return 0


def check_decoded(message) -> None:
    """Rejected for a message that did not deserialize (bags.Undecodable)."""
    error = getattr(message, "error", None)
    if isinstance(error, str):
        raise Rejected(f"{message._type} message does not deserialize ({error})")


def kinematic_groups(kind: str, message) -> List[Sequence[float]]:
    """The value groups of one kinematic/contact message for a stream of `kind` (the manifest's
    joint_state, pose, twist, contact); *_cp as PoseStamped or TransformStamped (pre-2.2 dVRK)."""
    check_decoded(message)
    msg_type = getattr(message, "_type", "")
    if kind == "joint_state" and msg_type == "sensor_msgs/JointState":
        return [message.position, message.velocity, message.effort]
    if kind == "pose" and msg_type == "geometry_msgs/PoseStamped":
        p, q = message.pose.position, message.pose.orientation
        return [(p.x, p.y, p.z), (q.x, q.y, q.z, q.w)]
    if kind == "pose" and msg_type == "geometry_msgs/TransformStamped":
        p, q = message.transform.translation, message.transform.rotation
        return [(p.x, p.y, p.z), (q.x, q.y, q.z, q.w)]
    if kind == "twist" and msg_type == "geometry_msgs/TwistStamped":
        linear, angular = message.twist.linear, message.twist.angular
        return [(linear.x, linear.y, linear.z), (angular.x, angular.y, angular.z)]
    if kind == "contact" and msg_type == "sensor_msgs/Joy":
        if not message.buttons:
            raise Rejected("contact message (sensor_msgs/Joy) without buttons")
        return [(1.0 if message.buttons[0] == 1 else 0.0,)]
    raise Rejected(f"message type {msg_type or type(message).__name__} cannot be a {kind} sample")


def jpeg_size(data: bytes) -> Tuple[int, int]:
    """(width, height) from the JPEG's start-of-frame header, without decoding; Rejected when the
    data has no SOI or no SOF (the recorders' readJpegSize)."""
    if not data.startswith(JPEG_START_OF_IMAGE):
        raise Rejected(f"compressed image ({len(data)} bytes) does not start with a JPEG SOI marker")
    position = 2
    while position + 4 <= len(data):
        if data[position] != 0xFF:
            raise Rejected(f"compressed image: corrupt JPEG header at byte {position}")
        marker = data[position + 1]
        if marker == 0xFF:  # fill byte
            position += 1
            continue
        if marker in (0x01,) or 0xD0 <= marker <= 0xD7:
            position += 2
            continue
        (length,) = struct.unpack_from(">H", data, position + 2)
        if marker in SOF_MARKERS:
            if position + 9 > len(data):
                break
            height, width = struct.unpack_from(">HH", data, position + 5)
            return int(width), int(height)
        if marker == 0xDA:  # start of scan before any SOF
            break
        position += 2 + length
    raise Rejected(f"compressed image ({len(data)} bytes) has no JPEG start-of-frame header")


def compressed_jpeg(message) -> Tuple[bytes, int, int]:
    """The camera's JPEG exactly as published, SOI to its end-of-image marker (padding after it is
    not stored), and its size; PNG and other formats are Rejected (fromCompressedImage)."""
    check_decoded(message)
    if getattr(message, "_type", "") != "sensor_msgs/CompressedImage":
        raise Rejected(f"message type {getattr(message, '_type', '?')} on a compressed image topic")
    fmt = (message.format or "").lower()
    if "png" in fmt:
        raise Rejected(f"PNG-compressed image (format '{message.format}') not supported: record JPEG "
                       "(compressed_image_transport ~format jpeg) or raw images")
    if fmt and "jpeg" not in fmt and "jpg" not in fmt:
        raise Rejected(f"unsupported compressed image format '{message.format}' (expected jpeg)")
    data = bytes(message.data)
    width, height = jpeg_size(data)
    length = jpeg_length_to_end_of_image(data)
    if length == 0:
        raise Rejected(f"compressed image ({len(data)} bytes) has no JPEG end-of-image marker (cut short?)")
    return data[:length], width, height


def raw_bgr(message) -> np.ndarray:
    """A sensor_msgs/Image as BGR (bgr8, rgb8, bgra8, rgba8, mono8, as fromImage accepts)."""
    check_decoded(message)
    if getattr(message, "_type", "") != "sensor_msgs/Image":
        raise Rejected(f"message type {getattr(message, '_type', '?')} on a raw image topic")
    encoding = message.encoding
    if encoding not in RAW_ENCODINGS:
        raise Rejected(f"unsupported image encoding '{encoding}' (expected bgr8, rgb8 or mono8)")
    channels = CHANNELS[encoding]
    data = np.frombuffer(bytes(message.data), dtype=np.uint8)
    row_bytes = message.width * channels
    if message.step < row_bytes or len(data) < message.step * message.height:
        raise Rejected(f"image of {len(data)} bytes is smaller than {message.height} rows of step {message.step}")
    rows = data[:message.step * message.height].reshape(message.height, message.step)[:, :row_bytes]
    image = rows.reshape(message.height, message.width, channels)
    conversion = RAW_ENCODINGS[encoding]
    return np.ascontiguousarray(image) if conversion is None else cv2.cvtColor(image, conversion)


def encode_jpeg(image_bgr: np.ndarray, quality: int) -> bytes:
    """Baseline JPEG of a raw frame (OpenCV imencode at ~jpeg_quality), as the logger encodes it."""
    ok, encoded = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise Rejected("OpenCV could not JPEG-encode the frame")
    return encoded.tobytes()


def camera_calibration(message) -> Optional[CameraCalibration]:
    """A sensor_msgs/CameraInfo as a calibration (fromCameraInfo); None for a message without
    intrinsics (all-zero K: an uncalibrated driver)."""
    if getattr(message, "_type", "") != "sensor_msgs/CameraInfo":
        return None
    K = np.array(message.K, dtype=float).reshape(3, 3)
    if not np.any(K):
        return None
    D = np.array(message.D, dtype=float) if len(message.D) else np.zeros(5)
    return CameraCalibration(width=int(message.width), height=int(message.height),
                             camera_name=message.header.frame_id or "camera", K=K, D=D,
                             R=np.array(message.R, dtype=float).reshape(3, 3),
                             P=np.array(message.P, dtype=float).reshape(3, 4),
                             distortion_model=message.distortion_model or "plumb_bob")
