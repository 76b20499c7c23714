"""The codec costs of a benchmark run, timed once on a simulator frame: the fast PNG encoder at each
effort (``png_encode_bench``, the recorder's own code), JPEG decoding and encoding (OpenCV, the
library the recorders and detached_match call), one thread each; and the disk's sequential write
rate where the recordings go.
"""
from __future__ import annotations

import os
import pathlib
import statistics
import subprocess
import time
from typing import Callable, Optional

import cv2
import numpy as np

from .errors import BenchError
from .stages import CodecCosts, parse_png_encode_bench, parse_writer_jpeg_decode

#: camera_sim's and the raw logger's JPEG quality (config/sim.yaml, config/raw_logger.yaml)
JPEG_QUALITY = 90


def _median_ms(work: Callable[[], object], repeats: int) -> float:
    work()  # warm-up
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        work()
        times.append(1000 * (time.perf_counter() - started))
    return float(statistics.median(times))


def jpeg_costs_ms(jpeg: bytes, repeats: int = 15):
    """(decode ms, encode ms at JPEG_QUALITY) of one JPEG frame, single thread."""
    cv2.setNumThreads(1)
    data = np.frombuffer(jpeg, dtype=np.uint8)
    image = cv2.imdecode(data, cv2.IMREAD_COLOR)
    if image is None:
        raise BenchError("the sample JPEG frame does not decode")
    decode = _median_ms(lambda: cv2.imdecode(data, cv2.IMREAD_COLOR), repeats)
    encode = _median_ms(lambda: cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY]), repeats)
    return decode, encode


def sample_jpeg(frame_png: Optional[pathlib.Path], frame_jpeg: Optional[pathlib.Path]) -> Optional[bytes]:
    """A camera_sim JPEG as it was published (frame_jpeg, from a compressed raw log), else the
    sample PNG encoded at JPEG_QUALITY (the raw logger's frames)."""
    if frame_jpeg is not None and frame_jpeg.is_file():
        return frame_jpeg.read_bytes()
    if frame_png is not None and frame_png.is_file():
        image = cv2.imread(str(frame_png), cv2.IMREAD_COLOR)
        if image is not None:
            ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
            if ok:
                return data.tobytes()
    return None


def measure(png_bench: str, frame_png: Optional[pathlib.Path], frame_jpeg: Optional[pathlib.Path],
            log_path: pathlib.Path, env=None) -> CodecCosts:
    """Run png_encode_bench on the sample frame (synthetic without one) and time the JPEG codec."""
    size = ["1920", "1080", "7"]
    command = [png_bench] + size + ([str(frame_png)] if frame_png is not None and frame_png.is_file() else [])
    try:
        out = subprocess.run(command, capture_output=True, text=True, timeout=300, env=env)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise BenchError(f"png_encode_bench did not run: {err}") from err
    log_path.write_text(out.stdout + out.stderr)
    ms, ratio = parse_png_encode_bench(out.stdout)
    if out.returncode != 0 or not ms:
        raise BenchError(f"png_encode_bench failed (code {out.returncode}); log: {log_path}")
    jpeg = sample_jpeg(frame_png, frame_jpeg)
    decode, encode = jpeg_costs_ms(jpeg) if jpeg is not None else (None, None)
    frame_bytes = 1920 * 1080 * 3
    if frame_png is not None and frame_png.is_file():
        image = cv2.imread(str(frame_png), cv2.IMREAD_COLOR)
        frame_bytes = int(image.size) if image is not None else frame_bytes
    return CodecCosts(ms, ratio, decode, encode, frame_bytes, parse_writer_jpeg_decode(out.stdout))


def disk_write_mb_per_s(folder: pathlib.Path, size_mb: int = 1024, block_mb: int = 8) -> float:
    """Sequential write of size_mb to a file in folder, fdatasync'd (what reaches the device, not
    the page cache), in MB/s; the file is removed."""
    path = pathlib.Path(folder) / "disk_write_test.bin"
    block = os.urandom(block_mb * 1024 * 1024)
    started = time.perf_counter()
    try:
        with open(path, "wb") as handle:
            for _ in range(max(1, size_mb // block_mb)):
                handle.write(block)
            handle.flush()
            os.fdatasync(handle.fileno())
        elapsed = time.perf_counter() - started
    finally:
        path.unlink(missing_ok=True)
    return (max(1, size_mb // block_mb) * block_mb * 1024 * 1024 / 1e6) / elapsed
