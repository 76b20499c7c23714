"""A camera message's pixels as an 8-bit grey numpy image (all the code decoder needs).

``raw_image`` takes the fields of a sensor_msgs/Image, ``jpeg_image`` the data of a
sensor_msgs/CompressedImage; neither imports ROS. Colour order does not matter for a black and
white code, so rgb/bgr and Bayer mosaics are read as grey levels.
"""
from __future__ import annotations

import cv2
import numpy as np

# encoding -> (bytes per pixel, how the grey level is taken)
_RAW_ENCODINGS = {
    "mono8": (1, "mono"), "8UC1": (1, "mono"),
    "bayer_rggb8": (1, "mono"), "bayer_bggr8": (1, "mono"), "bayer_gbrg8": (1, "mono"),
    "bayer_grbg8": (1, "mono"),
    "mono16": (2, "mono16"), "16UC1": (2, "mono16"),
    "bgr8": (3, "bgr"), "rgb8": (3, "bgr"), "8UC3": (3, "bgr"),
    "bgra8": (4, "bgra"), "rgba8": (4, "bgra"), "8UC4": (4, "bgra"),
    "yuv422": (2, "uyvy"), "uyvy": (2, "uyvy"), "yuv422_yuy2": (2, "yuyv"), "yuyv": (2, "yuyv"),
}
RAW_ENCODINGS = tuple(_RAW_ENCODINGS)


class ImageError(ValueError):
    """A message whose pixels cannot be read (unknown encoding, wrong size, bad JPEG)."""


def raw_image(encoding: str, height: int, width: int, step: int, data, is_bigendian: int = 0) -> np.ndarray:
    """Grey image (height x width, uint8) of a sensor_msgs/Image."""
    if encoding not in _RAW_ENCODINGS:
        raise ImageError(f"image encoding {encoding!r} is not supported: use one of {', '.join(RAW_ENCODINGS)}")
    bytes_per_pixel, kind = _RAW_ENCODINGS[encoding]
    if height <= 0 or width <= 0 or step < width * bytes_per_pixel:
        raise ImageError(f"bad {encoding} image: {width}x{height} px with a row step of {step} bytes")
    buffer = np.frombuffer(data, np.uint8)
    if buffer.size < height * step:
        raise ImageError(f"{encoding} image {width}x{height}: {buffer.size} bytes of data, "
                         f"{height * step} expected")
    rows = buffer[:height * step].reshape(height, step)[:, :width * bytes_per_pixel]
    if kind == "mono":
        return rows
    if kind == "mono16":
        pixels = rows.reshape(height, width, 2)
        return np.ascontiguousarray(pixels[:, :, 0 if is_bigendian else 1])  # the high byte
    if kind == "uyvy":
        return np.ascontiguousarray(rows[:, 1::2])
    if kind == "yuyv":
        return np.ascontiguousarray(rows[:, 0::2])
    pixels = np.ascontiguousarray(rows).reshape(height, width, bytes_per_pixel)
    return cv2.cvtColor(pixels, cv2.COLOR_BGR2GRAY if kind == "bgr" else cv2.COLOR_BGRA2GRAY)


def jpeg_image(data) -> np.ndarray:
    """Grey image of a sensor_msgs/CompressedImage (JPEG or PNG)."""
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
    if image is None:
        raise ImageError(f"compressed image of {len(data)} bytes could not be decoded")
    return image
