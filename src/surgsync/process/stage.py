"""What a stage module hands the pipeline: a per-frame function, its context and tasks, and a finish step.

A stage module defines ``NAME``, ``PREREQUISITES`` (stages whose output it may read), optionally
``prerequisites(config_section)`` (those this configuration reads, e.g. reproject's image_space) and
``plan(clip, config_section, out_dir) -> StagePlan``; ``plan`` checks that the clip has what the stage
needs (raising StageInputError) before anything is written.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict, Sequence


@dataclasses.dataclass(frozen=True)
class StagePlan:
    #: Module-level function ``(context, task) -> small result``; it writes the frame's outputs itself.
    function: Callable[[Any, Any], Any]
    #: Picklable data every task needs (calibration, parameters, output folder).
    context: Any
    #: Usually frame indices.
    tasks: Sequence[Any]
    #: ``finish({task: result}) -> summary``: writes the stage's summary files; the summary (JSON-able)
    #: goes into the completion marker.
    finish: Callable[[Dict[Any, Any]], Dict[str, Any]]
