"""Instrument geometry for the reproject stage: where the point the paper projects, on the tool-yaw
link, sits relative to the pose the kinematics report.

The projected point is the wrist-yaw joint origin: the point where the yaw axis (the axis the jaws
turn about) crosses the yaw link. It is the one point of that link whose position in the reported
tool frame does not depend on the wrist and jaw angles, so it needs no joint reading.

Sources (dVRK, jhu-dvrk/sawIntuitiveResearchKit, ``share/tool/<TOOL>.json``): each PSM tool file
ends its modified-DH chain with the joint ``wrist_yaw``, whose ``A`` is the wrist pitch-to-yaw
distance (the yaw link length), and its ``tooltip_offset`` is a pure rotation (no translation).
So the dVRK's ``measured_cp`` / ``local_measured_cp`` of those tools has its origin on the yaw
axis: the offset to the projected point is zero, whatever the tool. The surgsync simulator instead
reports the jaw tip, ``PSM_WRIST_TO_TIP_M`` beyond the wrist-yaw joint along the tool z axis
(src/surgsync/sim/trajectory.py, include/surgsync/sim/trajectory.h).
"""
from __future__ import annotations

from typing import Any, Dict, Mapping, NamedTuple, Optional, Sequence, Tuple

import numpy as np

from ..sim.trajectory import PSM_WRIST_TO_TIP_M
from .errors import ConfigError


class ToolGeometry(NamedTuple):
    #: Wrist-yaw joint origin (the projected yaw-link point) in the frame of the reported pose, metres.
    yaw_point_in_pose_frame_m: Tuple[float, float, float]
    #: Yaw link length (wrist pitch axis to yaw axis), metres; documentation of the tool, not used
    #: in the projection (the point chosen is the link's end on the yaw axis).
    pitch_to_yaw_m: float
    source: str


_DVRK = "sawIntuitiveResearchKit share/tool/{}.json: wrist_yaw A = {} m, tooltip_offset a pure rotation"


def _dvrk(name: str, pitch_to_yaw_m: float) -> Tuple[str, ToolGeometry]:
    return name, ToolGeometry((0.0, 0.0, 0.0), pitch_to_yaw_m, _DVRK.format(name, pitch_to_yaw_m))


#: Tool types (the dVRK's tool definition names) and the simulator's tool.
TOOL_GEOMETRY: Dict[str, ToolGeometry] = dict([
    _dvrk("LARGE_NEEDLE_DRIVER_400006", 0.0091),
    _dvrk("LARGE_NEEDLE_DRIVER_420006", 0.0091),
    _dvrk("CADIERE_FORCEPS_400049", 0.0091),
    _dvrk("PROGRASP_FORCEPS_400093", 0.0107),
    _dvrk("MEGA_NEEDLE_DRIVER_400194", 0.0112),
    ("SURGSYNC_SIM", ToolGeometry((0.0, 0.0, -PSM_WRIST_TO_TIP_M), 0.0,
                                  "surgsync simulator: pitch and yaw axes meet; the reported pose is the jaw tip, "
                                  f"{PSM_WRIST_TO_TIP_M} m beyond the wrist-yaw joint along z")),
])


def projected_point(point: str, tool_type: str, tip_offset_m) -> np.ndarray:
    """Homogeneous (4,) point in the reported pose frame: ``yaw_link`` of ``tool_type`` or ``tip``
    (the pose origin plus ``tip_offset_m``)."""
    if point == "yaw_link":
        if tool_type not in TOOL_GEOMETRY:
            raise ConfigError(f"reproject.tool_types: unknown tool type {tool_type!r}; known: "
                              f"{', '.join(TOOL_GEOMETRY)} (or use point: tip with tip_offset_m)")
        return np.append(np.asarray(TOOL_GEOMETRY[tool_type].yaw_point_in_pose_frame_m, dtype=float), 1.0)
    if point == "tip":
        offset = np.asarray(tip_offset_m, dtype=float)
        if offset.shape != (3,):
            raise ConfigError("reproject.tip_offset_m must be three numbers (metres, tip frame)")
        return np.append(offset, 1.0)
    raise ConfigError(f"reproject.point must be yaw_link or tip, got {point!r}")


#: meta_data.json key, per PSM, of the tool type (a TOOL_GEOMETRY name): the simulator's recorders
#: write SURGSYNC_SIM; the released ``tool`` key holds only the coarse public vocabulary
#: (Large_Needle_Driver, ...), which does not say where the reported pose sits on the tool.
META_TOOL_TYPES_KEY = "tool_types"


def resolve_tool_types(configured: Any, default_tool_type: str, meta: Optional[Mapping[str, Any]],
                       arms: Sequence[str]) -> Dict[str, str]:
    """Per arm, the tool type reproject uses. Precedence, arm by arm: ``reproject.tool_types`` (a
    mapping, or null for none), then the clip's meta_data.json ``tool_types`` (non-null entries),
    then ``reproject.default_tool_type``."""
    if configured is None:
        configured = {}
    if not isinstance(configured, dict):
        raise ConfigError(f"reproject.tool_types must be null or a mapping arm -> tool type, got {configured!r}")
    from_clip = (meta or {}).get(META_TOOL_TYPES_KEY)
    if not isinstance(from_clip, dict):
        from_clip = {}
    return {arm: str(configured.get(arm) or from_clip.get(arm) or default_tool_type) for arm in arms}
