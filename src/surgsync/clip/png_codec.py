"""Fast PNG encoding of BGR frames through the native surgsync_png library (ctypes).

The library (``libsurgsync_png.so``, built by ``cmake/png.cmake`` into the catkin ``devel/lib``
folder, installed beside the package's other libraries) is looked for, in this order:

1. the file named by the environment variable ``SURGSYNC_PNG_LIB`` (nothing else when it is set);
2. each folder of ``LD_LIBRARY_PATH`` (``source devel/setup.bash`` puts ``devel/lib`` there);
3. ``<prefix>/lib`` for each prefix of ``CMAKE_PREFIX_PATH`` (the catkin devel and install spaces);
4. ``ctypes.util.find_library("surgsync_png")`` (the system's library folders).

``encode_png_bgr(image, effort)`` writes an 8-bit RGB PNG (as ``cv2.imencode`` writes a BGR
array) that ``cv2.imdecode`` reads back to the same pixels. ``effort`` (see ``fast_png.h`` for
the measured figures): 0 stored (no compression, fastest), 1 Up filter, 2 best filter per row.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import pathlib
import threading
from typing import List, Optional

import numpy as np

from .errors import ClipError

LIBRARY_ENV = "SURGSYNC_PNG_LIB"
LIBRARY_FILE = "libsurgsync_png.so"
EFFORT_STORED = 0
EFFORT_FAST = 1
EFFORT_BEST = 2
DEFAULT_EFFORT = EFFORT_BEST


class PngCodecError(ClipError):
    """The native PNG encoder could not be used or refused an image."""


class PngLibraryNotFoundError(PngCodecError):
    """libsurgsync_png.so is not where it is looked for; the message lists the places searched."""


class PngEncodeError(PngCodecError):
    """The native encoder rejected the image (the message is the library's reason)."""


def _search_dirs(ld_library_path: str, cmake_prefix_path: str) -> List[pathlib.Path]:
    dirs = []
    for value, suffix in ((ld_library_path, ""), (cmake_prefix_path, "lib")):
        for entry in value.split(os.pathsep):
            if entry:
                folder = pathlib.Path(entry) / suffix if suffix else pathlib.Path(entry)
                if folder not in dirs:
                    dirs.append(folder)
    return dirs


def find_library() -> pathlib.Path:
    """The library file to load, or PngLibraryNotFoundError saying where it was looked for."""
    found = _find_library_cached(os.environ.get(LIBRARY_ENV, ""), os.environ.get("LD_LIBRARY_PATH", ""),
                                 os.environ.get("CMAKE_PREFIX_PATH", ""))
    if isinstance(found, PngLibraryNotFoundError):
        raise found
    return found


@functools.lru_cache(maxsize=16)  # per environment: no file-system search per frame, found or not
def _find_library_cached(override: str, ld_library_path: str, cmake_prefix_path: str):
    try:
        return _find_library(override, ld_library_path, cmake_prefix_path)
    except PngLibraryNotFoundError as err:
        return err


def _find_library(override: str, ld_library_path: str, cmake_prefix_path: str) -> pathlib.Path:
    if override:
        path = pathlib.Path(override)
        if not path.is_file():
            raise PngLibraryNotFoundError(
                f"{LIBRARY_ENV}={override} is not a file; point it at the built {LIBRARY_FILE} "
                "(catkin devel/lib) or unset it")
        return path
    dirs = _search_dirs(ld_library_path, cmake_prefix_path)
    for folder in dirs:
        candidate = folder / LIBRARY_FILE
        if candidate.is_file():
            return candidate
    system = ctypes.util.find_library("surgsync_png")
    if system:
        return pathlib.Path(system)
    searched = ", ".join(str(d) for d in dirs) or "(LD_LIBRARY_PATH and CMAKE_PREFIX_PATH are empty)"
    raise PngLibraryNotFoundError(
        f"{LIBRARY_FILE} not found in {searched} nor by ctypes.util.find_library; build the "
        f"package (cmake/png.cmake) and source devel/setup.bash, or set {LIBRARY_ENV}")


@functools.lru_cache(maxsize=None)
def _load(path: str) -> ctypes.CDLL:
    try:
        lib = ctypes.CDLL(path)
    except OSError as err:
        raise PngLibraryNotFoundError(f"{path} could not be loaded: {err}") from err
    lib.surgsync_png_encode_bgr.argtypes = [
        ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_size_t, ctypes.c_int,
        ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_size_t)]
    lib.surgsync_png_encode_bgr.restype = ctypes.c_int
    lib.surgsync_png_free.argtypes = [ctypes.c_void_p]
    lib.surgsync_png_free.restype = None
    lib.surgsync_png_encode_bgr_into.argtypes = [
        ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_size_t, ctypes.c_int,
        ctypes.c_void_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_size_t)]
    lib.surgsync_png_encode_bgr_into.restype = ctypes.c_int
    lib.surgsync_png_max_encoded_size.argtypes = [ctypes.c_int, ctypes.c_int]
    lib.surgsync_png_max_encoded_size.restype = ctypes.c_size_t
    lib.surgsync_png_last_error.argtypes = []
    lib.surgsync_png_last_error.restype = ctypes.c_char_p
    return lib


_lock = threading.Lock()
_buffers = threading.local()  # per thread: the encoder's output buffer, reused (no page faults)


def library() -> ctypes.CDLL:
    """The loaded library; PngLibraryNotFoundError when it cannot be found or loaded."""
    with _lock:
        return _load(str(find_library()))


def available() -> bool:
    """True when the native library can be found and loaded."""
    try:
        library()
    except PngLibraryNotFoundError:
        return False
    return True


def unavailable_reason() -> Optional[str]:
    """Why the library cannot be used, or None when it can."""
    try:
        library()
    except PngLibraryNotFoundError as err:
        return str(err)
    return None


def encode_png_bgr(image: np.ndarray, effort: int = DEFAULT_EFFORT) -> bytes:
    """PNG bytes of an 8-bit, 3-channel BGR image (H x W x 3), any row stride.

    Raises PngLibraryNotFoundError without the library, PngEncodeError for an image or effort
    the encoder refuses (the message says which), ValueError for a non-BGR array.
    """
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"encode_png_bgr needs an 8-bit 3-channel BGR array, got {image.dtype} "
                         f"{image.shape}")
    height, width = image.shape[:2]
    if height == 0 or width == 0:
        raise PngEncodeError(f"PNG encoder: image size must be positive, got {width}x{height}")
    if height > 2**31 - 1 or width > 2**31 - 1:
        raise PngEncodeError(f"PNG encoder: image too large ({width}x{height})")
    # Rows may be any stride apart (a slice of rows or columns), pixels must be packed.
    if image.strides[2] != 1 or image.strides[1] != 3 or image.strides[0] < 3 * width:
        image = np.ascontiguousarray(image)
    lib = library()
    capacity = lib.surgsync_png_max_encoded_size(int(width), int(height))
    buffer = getattr(_buffers, "buffer", None)
    if buffer is None or len(buffer) < capacity:
        buffer = _buffers.buffer = (ctypes.c_uint8 * capacity)()
    size = ctypes.c_size_t()
    rc = lib.surgsync_png_encode_bgr_into(image.ctypes.data, int(width), int(height),
                                          int(image.strides[0]), int(effort), buffer, len(buffer),
                                          ctypes.byref(size))
    if rc != 0:
        raise PngEncodeError(lib.surgsync_png_last_error().decode("utf-8", "replace"))
    return ctypes.string_at(buffer, size.value)
