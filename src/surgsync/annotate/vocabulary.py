"""Annotation vocabulary: phase ids, and per phase the step and gesture ids valid in it.

Files have the shape of the released dataset's ``workflow_description.json``::

    {"phases": {"<phase id>": {"description": str, "step": {"<id>": str}, "gesture": {"<id>": str}}},
     "_task_routing": {"<task>": "<phase id>"}}

Ids are strings and compared as strings: ``"00"`` and ``"0"`` are different steps.
"""
from __future__ import annotations

import dataclasses
import json
import pathlib
from typing import Dict, Mapping, Optional

#: The vocabulary shipped with surgsync (same ids as the released dataset, own wording).
DEFAULT_VOCABULARY_PATH = pathlib.Path(__file__).resolve().parents[3] / "config" / "workflow_vocabulary.json"


class VocabularyError(ValueError):
    """A vocabulary file that cannot be read or does not have the workflow_description shape."""


@dataclasses.dataclass(frozen=True)
class Phase:
    id: str
    description: str
    steps: Mapping[str, str]       # step id -> description, in file order
    gestures: Mapping[str, str]    # gesture id -> description, in file order (may be empty)


@dataclasses.dataclass(frozen=True)
class Vocabulary:
    phases: Mapping[str, Phase]
    task_routing: Mapping[str, str]
    source: str = ""

    def phase(self, phase_id: Optional[str]) -> Optional[Phase]:
        return self.phases.get(phase_id) if phase_id is not None else None

    def steps_for(self, phase_id: Optional[str]) -> Mapping[str, str]:
        """Step ids valid in a phase (none for an unlabelled or unknown phase)."""
        phase = self.phase(phase_id)
        return phase.steps if phase else {}

    def gestures_for(self, phase_id: Optional[str]) -> Mapping[str, str]:
        phase = self.phase(phase_id)
        return phase.gestures if phase else {}

    def task_of_phase(self, phase_id: Optional[str]) -> Optional[str]:
        """The task partition a phase routes to (None for phase "0" and unknown ids)."""
        return next((task for task, pid in self.task_routing.items() if pid == phase_id), None)

    def describe(self, kind: str, label: Optional[str], phase_id: Optional[str] = None) -> str:
        """Human text of a label: ``kind`` is "phase", "step" or "gesture" (the latter two per phase)."""
        if label is None:
            return "none"
        table = {"phase": {p: v.description for p, v in self.phases.items()},
                 "step": self.steps_for(phase_id), "gesture": self.gestures_for(phase_id)}[kind]
        return table.get(label, "not in the vocabulary")


def _id_table(value, what: str, path) -> Dict[str, str]:
    if not isinstance(value, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                              for k, v in value.items()):
        raise VocabularyError(f"{path}: {what} must map id strings to description strings")
    return dict(value)


def parse_vocabulary(doc, source: str = "<memory>") -> Vocabulary:
    if not isinstance(doc, dict) or not isinstance(doc.get("phases"), dict) or not doc["phases"]:
        raise VocabularyError(f"{source}: not a workflow description (no non-empty 'phases' object)")
    phases = {}
    for phase_id, body in doc["phases"].items():
        if not isinstance(body, dict) or not isinstance(body.get("description", ""), str):
            raise VocabularyError(f"{source}: phase {phase_id!r} must be an object with a description")
        phases[phase_id] = Phase(
            id=phase_id, description=body.get("description", ""),
            steps=_id_table(body.get("step", {}), f"phase {phase_id!r} 'step'", source),
            gestures=_id_table(body.get("gesture", {}), f"phase {phase_id!r} 'gesture'", source))
    routing = doc.get("_task_routing", {})
    if not isinstance(routing, dict) or any(pid not in phases for pid in routing.values()):
        raise VocabularyError(f"{source}: _task_routing must map task names to phase ids of 'phases'")
    return Vocabulary(phases=phases, task_routing=dict(routing), source=source)


def load_vocabulary(path=None) -> Vocabulary:
    """Read a vocabulary file (default: the one shipped in config/)."""
    path = pathlib.Path(path) if path is not None else DEFAULT_VOCABULARY_PATH
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise VocabularyError(f"cannot read vocabulary {path}: {err}") from err
    return parse_vocabulary(doc, str(path))
