"""Detached matching: an offline raw log -> a raw clip, offline variant (the paper's Algorithm 2).

A uniform reference timeline at ``fps`` (default: the left camera's rate) runs between the latest
first stamp and the earliest last stamp of all streams (contact excluded: it is held). Each
reference time selects the left frame closest in stamp; that frame's header stamp is the clip's
master clock (``image_left_stamp``), and every other stream is matched to it: the closest right and
side frames, per kinematic topic the k closest samples and, with interpolation, the value at exactly
the reference stamp (linear; slerp for orientations), contact held. A grid time that selects the
same left frame as the previous one is skipped, so left stamps strictly increase.

Nothing stale is ever used: a right/side frame counts only within ``image_tolerance_ms`` of the
reference (default: half that camera's frame period + 5 ms), a kinematic value only when the two
samples around the reference are at most ``kinematic_max_gap_ms`` apart (without interpolation: the
closest within half of it). A topic beyond that is absent from the frame (counted per stream in the
report). A left frame without a frame of every other camera within tolerance is skipped, counted
per camera, as the online recorder drops such a packet: a clip's image folder holds every frame.

``plan_match`` and ``plan_frame`` are pure (numbers in, numbers out); ``run_match`` does the I/O: frames are decoded
once, PNGs are encoded in worker processes with a bounded number of frames in flight, and a re-run
resumes an unfinished clip of the same raw log and options.

Modules: ``options`` (MatchOptions, MatchError), ``plan`` (pure planning), ``records`` (a frame's
clip records, latency statistics), ``output`` (resume, calibration, meta, PNG workers), ``run``
(run_match), ``kinematics_export`` (every raw sample per topic with its matched frame, CSV/parquet).
"""
from .options import DEFAULT_KINEMATIC_MAX_GAP_MS, INTERPOLATIONS, MatchError, MatchOptions
from .plan import FramePlan, MatchPlan, TopicMatch, match_topic, plan_frame, plan_match
from .records import frame_records, topic_fields
from .run import MatchResult, run_match

__all__ = ["DEFAULT_KINEMATIC_MAX_GAP_MS", "INTERPOLATIONS", "MatchError", "MatchOptions", "FramePlan",
           "MatchPlan", "TopicMatch", "match_topic", "plan_frame", "plan_match", "frame_records",
           "topic_fields", "MatchResult", "run_match"]
