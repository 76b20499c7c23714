"""GStreamer buffers to image rows, and frame stamps. Times are int64 nanoseconds."""
from __future__ import annotations

from typing import Tuple


class FrameError(ValueError):
    """A buffer whose size does not fit its caps."""


def row_stride(width: int, bytes_per_pixel: int) -> int:
    """GStreamer's default stride for packed RGB/BGR/GRAY8: rows padded to 4 bytes."""
    return (width * bytes_per_pixel + 3) // 4 * 4


def packed_rows(data: bytes, width: int, height: int, bytes_per_pixel: int) -> Tuple[bytes, int]:
    """Image bytes without row padding, and the step (bytes per row) of sensor_msgs/Image."""
    step = width * bytes_per_pixel
    if len(data) == step * height:
        return data, step
    stride = row_stride(width, bytes_per_pixel)
    if len(data) != stride * height:
        raise FrameError(f"buffer of {len(data)} bytes does not fit {width}x{height} at "
                         f"{bytes_per_pixel} bytes per pixel (expected {step * height} or {stride * height})")
    view = memoryview(data)
    return b"".join(view[r * stride:r * stride + step] for r in range(height)), step


def gst_stamp_ns(pts_ns: int, base_time_ns: int, ros_minus_clock_ns: int) -> int:
    """use_gst_timestamps: the buffer's capture time on the ROS clock, as gscam computes it
    (running time + element base time = pipeline clock time, shifted by the ROS-minus-pipeline-clock
    offset measured when the pipeline started)."""
    if pts_ns < 0:
        raise FrameError("buffer has no timestamp; set ~use_gst_timestamps false to stamp on arrival")
    return pts_ns + base_time_ns + ros_minus_clock_ns
