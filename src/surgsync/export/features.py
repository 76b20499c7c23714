"""Which clip fields become LeRobot's ``observation.state`` and ``action`` vectors, and their names.

State is what the arms measured, action what they were commanded (setpoints), per arm in the order
ECM, PSM1, PSM2, PSM3: joint positions, Cartesian tip position and orientation, and for PSMs the jaw.
Names are ``<ARM>.<topic>.<component>[.<k>]`` (the columns of surgsync.dataset's kinematics table).
"""
from __future__ import annotations

import dataclasses
from typing import Dict, List, Mapping, Sequence, Tuple

import numpy as np

from ..clip import schema
from ..dataset import KinematicField, kinematic_fields, kinematic_values

#: (topic, component) pairs of each vector, in order; the jaw pairs apply to PSMs only.
STATE_SOURCES = (("measured_js", "position"), ("measured_cp", "position"), ("measured_cp", "orientation"),
                 ("jaw_measured_js", "position"))
ACTION_SOURCES = (("setpoint_js", "position"), ("setpoint_cp", "position"), ("setpoint_cp", "orientation"),
                  ("jaw_setpoint_js", "position"))
#: Element labels of Cartesian components (joints are numbered).
COMPONENT_LABELS = {(schema.MessageKind.POSE, "position"): ("x", "y", "z"),
                    (schema.MessageKind.POSE, "orientation"): ("qx", "qy", "qz", "qw")}


def element_names(arm: str, field: KinematicField) -> List[str]:
    """LeRobot ``names`` of one field's elements: PSM1.measured_cp.position.x, PSM1.measured_js.position.0."""
    base = f"{arm}.{field.name}"
    if field.row.block is schema.ArmBlock.JAW:
        return [base]
    labels = COMPONENT_LABELS.get((field.row.kind, field.component))
    return [f"{base}.{label}" for label in (labels or range(field.length))]


@dataclasses.dataclass(frozen=True)
class VectorLayout:
    """One LeRobot vector feature: the (arm, field) slices it is made of, in order."""

    parts: Tuple[Tuple[str, KinematicField], ...]

    @classmethod
    def build(cls, arms: Sequence[str], sources: Sequence[Tuple[str, str]]) -> "VectorLayout":
        parts = []
        for arm in arms:
            by_key = {(f.topic, f.component): f for f in kinematic_fields(arm)}
            parts += [(arm, by_key[key]) for key in sources if key in by_key]
        return cls(tuple(parts))

    def without(self, dropped: Sequence[Tuple[str, str]]) -> "VectorLayout":
        """The layout less the (arm, field name) parts in ``dropped``."""
        return VectorLayout(tuple(p for p in self.parts if (p[0], p[1].name) not in set(dropped)))

    @property
    def names(self) -> List[str]:
        return [name for arm, field in self.parts for name in element_names(arm, field)]

    @property
    def size(self) -> int:
        return sum(field.length for _, field in self.parts)

    def fields_of(self, arm: str) -> List[KinematicField]:
        return [field for a, field in self.parts if a == arm]

    def vector(self, values_by_arm: Mapping[str, np.ndarray]) -> np.ndarray:
        """The vector of one frame from each arm's structured value (surgsync.dataset.kinematic_values);
        NaN where the clip has no such field in that frame."""
        pieces = [np.asarray(values_by_arm[arm][field.name], dtype=np.float64).reshape(field.length)
                  for arm, field in self.parts]
        return np.concatenate(pieces) if pieces else np.zeros(0)


def frame_values(records: Mapping[str, Mapping], layouts: Sequence[VectorLayout]) -> Dict[str, np.ndarray]:
    """Per arm, the structured value of every field any layout uses (NaN where absent)."""
    out = {}
    for arm, record in records.items():
        fields = {f.name: f for layout in layouts for f in layout.fields_of(arm)}
        out[arm] = kinematic_values(record, list(fields.values()))
    return out


def common_arms(arms_per_clip: Sequence[Sequence[str]]) -> List[str]:
    """Arms every clip has, in schema order (one feature layout for the whole dataset)."""
    return [a for a in schema.ALL_ARMS if all(a in arms for arms in arms_per_clip)]
