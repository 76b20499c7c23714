"""Background decoding: images ahead of the playback cursor, and the jaw series of the whole clip.

Pure threads (no Qt): the view passes callbacks and turns them into Qt signals. OpenCV releases
the GIL while decoding a PNG, so the workers decode while the GUI thread paints.
"""
from __future__ import annotations

import collections
import math
import threading
from typing import Callable, Dict, List, Optional, Sequence

import cv2
import numpy as np

from surgsync.clip import RawClip
from surgsync.clip.errors import ClipError

Decoder = Callable[[int], object]


class FramePrefetcher:
    """Decodes frames near a cursor into a bounded cache, nearest first, in the playback direction.

    ``get(frame)`` never blocks: it returns the decoded frame or None (and the frame is then decoded
    with the highest priority; ``on_ready(frame)`` is called from a worker thread once it is)."""

    def __init__(self, decode: Decoder, frame_count: int, ahead: int = 24, behind: int = 4,
                 threads: int = 2, on_ready: Optional[Callable[[int], None]] = None,
                 on_error: Optional[Callable[[int, str], None]] = None):
        if ahead < 1 or behind < 0 or threads < 1:
            raise ValueError("prefetch needs ahead >= 1, behind >= 0 and at least one thread")
        self._decode = decode
        self._frame_count = frame_count
        self._ahead, self._behind = ahead, behind
        self._on_ready = on_ready
        self._on_error = on_error
        self._cache: "collections.OrderedDict[int, object]" = collections.OrderedDict()
        self._failed: Dict[int, str] = {}
        self._in_progress: set = set()
        self._wanted: List[int] = []
        self._keep: set = set()
        self._capacity = ahead + behind + threads + 1
        self._condition = threading.Condition()
        self._stopping = False
        self._workers = [threading.Thread(target=self._run, name=f"prefetch-{i}", daemon=True)
                         for i in range(threads)]
        for worker in self._workers:
            worker.start()

    def set_cursor(self, frame: int, direction: int = 1) -> None:
        """The frames to keep ready: ``frame`` first, then ahead in ``direction``, then a few behind."""
        order = [frame]
        for k in range(1, self._ahead + 1):
            order.append(frame + direction * k)
        for k in range(1, self._behind + 1):
            order.append(frame - direction * k)
        order = [f for f in order if 0 <= f < self._frame_count]
        with self._condition:
            self._keep = set(order)
            for old in [f for f in self._cache if f not in self._keep]:
                del self._cache[old]
            self._wanted = [f for f in order if f not in self._cache and f not in self._failed
                            and f not in self._in_progress]
            self._condition.notify_all()

    def get(self, frame: int) -> Optional[object]:
        with self._condition:
            if frame in self._cache:
                self._cache.move_to_end(frame)
                return self._cache[frame]
            if frame not in self._wanted and frame not in self._in_progress and frame not in self._failed:
                self._wanted.insert(0, frame)
                self._condition.notify()
            return None

    def error(self, frame: int) -> Optional[str]:
        with self._condition:
            return self._failed.get(frame)

    def cached_frames(self) -> List[int]:
        with self._condition:
            return sorted(self._cache)

    def _run(self) -> None:
        while True:
            with self._condition:
                while not self._stopping and not self._wanted:
                    self._condition.wait()
                if self._stopping:
                    return
                frame = self._wanted.pop(0)
                if frame in self._cache or frame in self._in_progress:
                    continue
                self._in_progress.add(frame)
            try:
                decoded, message = self._decode(frame), None
            except (ClipError, OSError, ValueError) as err:
                decoded, message = None, str(err)
            with self._condition:
                self._in_progress.discard(frame)
                if message is None:
                    self._cache[frame] = decoded
                    while len(self._cache) > self._capacity:
                        stale = next((f for f in self._cache if f not in self._keep), next(iter(self._cache)))
                        del self._cache[stale]
                else:
                    self._failed[frame] = message
            if message is None and self._on_ready:
                self._on_ready(frame)
            elif message is not None and self._on_error:
                self._on_error(frame, message)

    def close(self) -> None:
        with self._condition:
            self._stopping = True
            self._condition.notify_all()
        for worker in self._workers:
            worker.join(timeout=5.0)


def jaw_opening_rad(record) -> float:
    """Measured jaw angle of a parsed kinematic record (NaN where the clip has none)."""
    try:
        return float(record["jaw"]["measured_data"]["position"][0])
    except (KeyError, IndexError, TypeError, ValueError):
        return math.nan


class SeriesLoader:
    """Reads the jaw opening of every frame of each PSM in a background thread.

    ``series[arm]`` is a float array, NaN until a frame is read (or where it has no jaw value), so
    the timeline can draw what is there while the rest loads."""

    def __init__(self, clip: RawClip, arms: Sequence[str], frame_count: int):
        self._clip = clip
        self.arms = [a for a in arms if (clip.path / "kinematic" / a).is_dir()]
        self.series: Dict[str, np.ndarray] = {a: np.full(frame_count, np.nan) for a in self.arms}
        self.frames_loaded = 0
        self.frame_count = frame_count
        self.unreadable = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="jaw-series", daemon=True)
        self._thread.start()

    @property
    def done(self) -> bool:
        return self.frames_loaded >= self.frame_count

    def _run(self) -> None:
        for frame in range(self.frame_count):
            if self._stop.is_set():
                return
            for arm in self.arms:
                try:
                    self.series[arm][frame] = jaw_opening_rad(self._clip.kinematics(arm, frame))
                except (ClipError, OSError, ValueError):
                    self.unreadable += 1
            self.frames_loaded = frame + 1

    def wait(self, timeout_s: Optional[float] = None) -> bool:
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)


class FrameDecoder:
    """Frame index -> one RGB image of the shown cameras side by side, each scaled to ``height_px``."""

    def __init__(self, clip: RawClip, streams: Sequence[str], height_px: int):
        if not streams:
            raise ValueError("at least one camera stream must be shown")
        self.clip = clip
        self.streams = list(streams)
        self.height_px = int(height_px)

    def __call__(self, frame: int) -> np.ndarray:
        parts = []
        for stream in self.streams:
            image = self.clip.read_image(stream, frame)
            if image.ndim == 2:
                image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
            image = image[:, :, :3]
            if image.shape[0] > self.height_px:
                width = max(1, round(image.shape[1] * self.height_px / image.shape[0]))
                image = cv2.resize(image, (width, self.height_px), interpolation=cv2.INTER_AREA)
            parts.append(image)
        height = max(p.shape[0] for p in parts)
        parts = [np.pad(p, ((0, height - p.shape[0]), (0, 0), (0, 0))) for p in parts]
        return np.ascontiguousarray(cv2.cvtColor(np.hstack(parts), cv2.COLOR_BGR2RGB))
