"""Planning the match (pure: numbers in, numbers out): the reference timeline, the left frame each
grid time selects, and every stream's match to one frame's reference stamp."""
from __future__ import annotations

import dataclasses
from typing import Dict, Optional, Tuple

import numpy as np

from .. import matching
from ..clip import schema
from ..rawlog.reader import KinMessageType
from ..rawlog.recording import CameraStream, KinStream, RawRecording
from .options import (DEFAULT_KINEMATIC_MAX_GAP_MS, IMAGE_TOLERANCE_MARGIN_MS, POSE_QUATERNION_COLUMNS,
                      MatchError, MatchOptions)


@dataclasses.dataclass(frozen=True)
class TopicMatch:
    """One kinematic topic in one frame: values to write and the stamps they came from."""

    values: np.ndarray
    stamp_ns: int  # the sample whose stamp goes into time_syn (closest; nearest of the pair)
    k_closest_ns: Tuple[int, ...]
    bracket_ns: Optional[Tuple[int, int]]  # interpolation pair, None without interpolation


@dataclasses.dataclass(frozen=True)
class FramePlan:
    index: int
    grid_ns: int
    reference_ns: int  # the left frame's stamp: the master clock
    frames: Dict[str, int]  # camera -> frame number in its video
    frame_stamps_ns: Dict[str, int]
    topics: Dict[Tuple[str, str], TopicMatch]  # (arm, clip_topic) -> match
    contact: Dict[str, int]  # PSM -> 0/1
    contact_stamps_ns: Dict[str, int]


@dataclasses.dataclass(frozen=True)
class MatchPlan:
    """The selected left frames; each frame's matches are computed on demand (bounded memory)."""

    fps: float
    start_ns: int
    end_ns: int
    grid_points: int
    grid_ns: np.ndarray  # the grid time that selected each frame
    left_frames: np.ndarray  # frame numbers in the left video, strictly increasing
    skipped_duplicates: int
    image_tolerances_ns: Dict[str, int]  # camera (not left) -> the farthest a frame may be from the reference
    skipped_without_camera: Dict[str, int]  # camera -> left frames skipped for want of one of its frames

    def __len__(self) -> int:
        return int(self.left_frames.shape[0])


def _nearest_within(stamps_ns: np.ndarray, t_ns: int, limit_ns: int) -> Optional[int]:
    index = matching.closest_index(stamps_ns, t_ns)
    return index if abs(int(stamps_ns[index]) - t_ns) <= limit_ns else None


def camera_period_ns(name: str, camera: CameraStream, options: MatchOptions) -> Optional[int]:
    """The camera's nominal frame period: from --camera-rate-hz, else its shortest common stamp
    interval (never the median, which a log that lost frames inflates)."""
    rates = dict(options.camera_rates_hz)
    if name in rates:
        return int(round(1e9 / rates[name]))
    return matching.nominal_period_ns(camera.stamps_ns)


def image_tolerance_ns(name: str, camera: CameraStream, options: MatchOptions) -> int:
    """How far from the reference a frame of ``camera`` may be: the option, else half the camera's
    nominal frame period + IMAGE_TOLERANCE_MARGIN_MS (within the clip's stamp window)."""
    if options.image_tolerance_ms is not None:
        return matching.ms_to_ns(options.image_tolerance_ms)
    period_ns = camera_period_ns(name, camera, options) or 0
    return min(period_ns // 2 + matching.ms_to_ns(IMAGE_TOLERANCE_MARGIN_MS), schema.STAMP_WINDOW_NS)


def match_topic(stream: KinStream, t_ns: int, k: int, interpolate: str,
                max_gap_ns: int = matching.ms_to_ns(DEFAULT_KINEMATIC_MAX_GAP_MS)) -> Optional[TopicMatch]:
    """The k closest samples of one topic and its value at t_ns; None when the samples around t_ns
    are more than max_gap_ns apart (a pause: no value made up across it) or, without
    interpolation, when the closest is more than half of it away."""
    stamps = stream.stamps_ns
    nearest = _nearest_within(stamps, t_ns, max_gap_ns if interpolate == "linear" else max_gap_ns // 2)
    if nearest is None:
        return None
    k_closest = tuple(int(stamps[i]) for i in matching.k_closest_indices(stamps, t_ns, k))
    if interpolate == "linear":
        quaternions = POSE_QUATERNION_COLUMNS if stream.log.message_type is KinMessageType.POSE else None
        result = matching.interpolate_columns(stamps, stream.log.values, t_ns, quaternions)
        if result is not None and int(stamps[result.i1]) - int(stamps[result.i0]) <= max_gap_ns:
            return TopicMatch(values=result.value, stamp_ns=int(stamps[nearest]), k_closest_ns=k_closest,
                              bracket_ns=(int(stamps[result.i0]), int(stamps[result.i1])))
        return None  # outside the stream (no extrapolation) or across a gap
    return TopicMatch(values=np.array(stream.log.values[nearest], dtype=float), stamp_ns=int(stamps[nearest]),
                      k_closest_ns=k_closest, bracket_ns=None)


def plan_match(recording: RawRecording, options: MatchOptions) -> MatchPlan:
    """The reference timeline and the left frame each grid time selects."""
    spans = recording.spans_ns()
    window = matching.overlap(list(spans.values()))
    if window is None:
        detail = ", ".join(f"{name} {first / 1e9:.3f}..{last / 1e9:.3f} s" for name, (first, last) in spans.items())
        raise MatchError(f"the streams never overlap in time, nothing to match ({detail})")
    left = recording.cameras["left"]
    fps = options.fps
    if fps is None:
        period_ns = camera_period_ns("left", left, options)
        if period_ns is None or period_ns <= 0:
            raise MatchError("the left camera has fewer than 2 frames: pass --fps explicitly")
        fps = 1e9 / period_ns
    grid = matching.uniform_timeline(window[0], window[1], fps)
    # Only left frames inside the window: every other stream then has samples on both sides.
    first_in = int(np.searchsorted(left.stamps_ns, window[0], side="left"))
    last_in = int(np.searchsorted(left.stamps_ns, window[1], side="right"))
    if last_in <= first_in or not len(grid):
        raise MatchError("no left frame lies inside the overlap of all streams: nothing to match")
    left_frames = first_in + matching.closest_indices(left.stamps_ns[first_in:last_in], grid)
    # A grid time that selects the same left frame as the one before adds nothing (and left stamps
    # must strictly increase in a clip).
    keep = np.concatenate([[True], np.diff(left_frames) > 0])
    grid, left_frames, duplicates = grid[keep], left_frames[keep], int(np.count_nonzero(~keep))
    tolerances = {name: image_tolerance_ns(name, camera, options)
                  for name, camera in recording.cameras.items() if name != "left"}
    skipped = {}
    for name, camera in recording.cameras.items():
        if name == "left":
            continue
        references = left.stamps_ns[left_frames]
        nearest = camera.stamps_ns[matching.closest_indices(camera.stamps_ns, references)]
        has_frame = np.abs(nearest - references) <= tolerances[name]
        skipped[name] = int(np.count_nonzero(~has_frame))
        grid, left_frames = grid[has_frame], left_frames[has_frame]
    if not len(left_frames):
        raise MatchError("no left frame has a frame of every other camera within the image tolerance "
                         f"({', '.join(f'{n} {t / 1e6:.1f} ms' for n, t in tolerances.items())}): nothing to "
                         "match (see --image-tolerance-ms)")
    return MatchPlan(fps=fps, start_ns=window[0], end_ns=window[1], grid_points=len(grid) + duplicates
                     + sum(skipped.values()), grid_ns=grid, left_frames=left_frames,
                     skipped_duplicates=duplicates, image_tolerances_ns=tolerances,
                     skipped_without_camera=skipped)


def plan_frame(recording: RawRecording, plan: MatchPlan, options: MatchOptions, index: int) -> FramePlan:
    """Every match of clip frame ``index``: its left frame's stamp is the reference."""
    left = recording.cameras["left"]
    left_frame = int(plan.left_frames[index])
    reference_ns = int(left.stamps_ns[left_frame])
    picked = {"left": left_frame}
    picked_stamps = {"left": reference_ns}
    for name, camera in recording.cameras.items():
        if name == "left":
            continue
        number = _nearest_within(camera.stamps_ns, reference_ns, plan.image_tolerances_ns[name])
        if number is not None:
            picked[name] = number
            picked_stamps[name] = int(camera.stamps_ns[number])
    topics = {}
    for stream in recording.kinematics:
        result = match_topic(stream, reference_ns, options.k, options.interpolate,
                             matching.ms_to_ns(options.kinematic_max_gap_ms))
        if result is not None:
            topics[(stream.arm, stream.clip_topic)] = result
    contact, contact_stamps = {}, {}
    for arm, stream in recording.contacts.items():
        held = matching.held_index(stream.stamps_ns, reference_ns)
        if held is not None:
            contact[arm] = int(stream.log.values[held][0] >= 0.5)
            contact_stamps[arm] = int(stream.stamps_ns[held])
    return FramePlan(index=index, grid_ns=int(plan.grid_ns[index]), reference_ns=reference_ns, frames=picked,
                     frame_stamps_ns=picked_stamps, topics=topics, contact=contact,
                     contact_stamps_ns=contact_stamps)
