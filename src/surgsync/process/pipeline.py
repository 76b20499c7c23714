"""``process.py``: run the toolbox stages over a clip or every clip of a data root.

    python3 -m surgsync.process <clip> [--config FILE] [--stages rectify,depth] [--force] [--workers N]
    python3 -m surgsync.process --all <data_root> [--scheduler tcp://host:8786]

Outputs go to ``<clip>/preprocess/<stage>/``; a stage folder is complete once its marker
(``.complete.json``, written last) exists, and a complete stage is skipped unless ``--force``.
"""
from __future__ import annotations

import argparse
import datetime
import logging
import pathlib
import shutil
import sys
from typing import Any, Dict, List, Optional, Sequence

from tqdm import tqdm

from ..clip import RawClip, schema
from ..clip.errors import ClipError
from ..clip.order import frame_order_problems
from . import depth, flow, quality, rectify, reproject, resize
from .common import COMPLETE_MARKER, read_marker, stage_dir, write_marker
from .config import load_config
from .errors import ConfigError, StageInputError
from .executor import run_tasks

#: Every stage, in the order they run (a stage comes after the stages it reads).
STAGES = {module.NAME: module for module in (rectify, resize, reproject, depth, flow, quality)}

log = logging.getLogger("surgsync.process")


def parse_stages(text: Optional[str], config: Dict[str, Any]) -> List[str]:
    names = [s.strip() for s in text.split(",") if s.strip()] if text else list(config["stages"])
    unknown = [n for n in names if n not in STAGES]
    if unknown or not names:
        raise ConfigError(f"unknown stage(s) {unknown}; choose from {','.join(STAGES)}")
    return names


def prerequisites(name: str, config: Optional[Dict[str, Any]] = None) -> Sequence[str]:
    """Stages whose outputs stage ``name`` reads: with its config section when the stage picks them by
    configuration (reproject: its image_space), else every stage it may read."""
    module = STAGES[name]
    if config is not None and hasattr(module, "prerequisites"):
        return module.prerequisites(config[name])
    return module.PREREQUISITES


def stages_to_run(clip_path: pathlib.Path, requested: Sequence[str],
                  config: Optional[Dict[str, Any]] = None) -> List[str]:
    """The requested stages plus any unfinished prerequisite, in pipeline order."""
    wanted = set(requested)
    for name in requested:
        for needed in prerequisites(name, config):
            if read_marker(clip_path, needed) is None:
                wanted.add(needed)
    return [name for name in STAGES if name in wanted]


#: a raw log's stream manifest (docs/raw_log_format.md): its folder is no clip
RAW_LOG_MANIFEST = pathlib.Path("meta") / "streams.json"


def find_clips(data_root) -> List[pathlib.Path]:
    """Clips of a data root: ``<data_root>/<online*|offline*>/<integer>/``, numerically sorted.
    Raw logs (``offline_raw/<n>/``, matched into clips by detached_match) are left out."""
    root = pathlib.Path(data_root)
    if not root.is_dir():
        raise ClipError(f"data root {root} is not a folder")
    clips = []
    for dataset in sorted(p for p in root.iterdir() if p.is_dir()):
        if dataset.name.startswith(tuple(v.value for v in schema.Variant)):
            clips += sorted((p for p in dataset.iterdir()
                             if p.is_dir() and p.name.isdigit() and not (p / RAW_LOG_MANIFEST).is_file()),
                            key=lambda p: int(p.name))
    return clips


def run_stage(clip: RawClip, name: str, config: Dict[str, Any], force: bool = False,
              scheduler: Any = None) -> Dict[str, Any]:
    """Run one stage on one clip; returns its completion record (or the existing one if skipped)."""
    section = config[name]
    marker = read_marker(clip.path, name)
    if marker is not None and not force:
        note = "" if marker.get("config") == section else " (with other parameters: pass --force to redo)"
        log.info("%s: %s already done%s, skipped", clip.path, name, note)
        return dict(marker, skipped=True)
    out_dir = stage_dir(clip.path, name)
    try:
        plan = STAGES[name].plan(clip, section, out_dir)  # checks the inputs before anything is removed
    except (TypeError, ValueError) as err:  # a config value of the wrong type or shape
        raise ConfigError(f"bad value in the {name} section of the config: {err}") from err
    if out_dir.exists():
        shutil.rmtree(out_dir)
    out_dir.mkdir(parents=True)
    results = {}
    bar = tqdm(total=len(plan.tasks), desc=f"{clip.path.parent.name}/{clip.path.name} {name}", unit="frame",
               disable=not config["progress"], file=sys.stderr, leave=False)
    with bar:
        for task, result in run_tasks(plan.function, plan.context, plan.tasks, workers=int(config["workers"]),
                                      max_tasks_per_worker=int(config["max_tasks_per_worker"]),
                                      scheduler=scheduler):
            results[task] = result
            bar.update(1)
    record = {"stage": name, "frames": len(plan.tasks), "config": section, "summary": plan.finish(results),
              "finished_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    write_marker(clip.path, name, record)
    log.info("%s: %s done (%d tasks) -> %s", clip.path, name, len(plan.tasks), out_dir)
    return dict(record, skipped=False)


def process_clip(clip_path, config: Dict[str, Any], stages: Sequence[str], force: bool = False,
                 scheduler: Any = None) -> Dict[str, Dict[str, Any]]:
    clip = RawClip(clip_path)
    if clip.in_progress:
        raise StageInputError(f"still being recorded ({schema.IN_PROGRESS_MARKER} exists); "
                              "process it once the recorder has finished")
    if not clip.indices:
        raise StageInputError("has no frames (time_syn/ and image/left/ are empty)")
    for problem in frame_order_problems(clip):
        log.warning("warning: %s: %s (the validator rejects it; processed as it is)",
                    clip.path, problem)
    outcomes = {}
    for name in stages_to_run(clip.path, stages, config):
        outcomes[name] = run_stage(clip, name, config, force=force, scheduler=scheduler)
        if not outcomes[name]["skipped"]:
            invalidate_dependents(clip.path, name)
    return outcomes


def invalidate_dependents(clip_path: pathlib.Path, name: str) -> None:
    """Drop the markers of finished stages that read ``name``'s output: they are stale now."""
    for other, module in STAGES.items():
        marker = stage_dir(clip_path, other) / COMPLETE_MARKER
        if name in module.PREREQUISITES and marker.exists():
            marker.unlink()
            log.info("%s: %s was redone, so %s is out of date and will be redone next time", clip_path, name, other)


def check_config(config: Dict[str, Any]) -> None:
    """The top-level keys (each stage checks its own section in its plan)."""
    for key in ("workers", "max_tasks_per_worker"):
        if not isinstance(config[key], int) or isinstance(config[key], bool) or config[key] < 1:
            raise ConfigError(f"config key {key!r} must be an integer >= 1, got {config[key]!r}")
    if not isinstance(config["progress"], bool):
        raise ConfigError(f"config key 'progress' must be true or false, got {config['progress']!r}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="process.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("clip", nargs="?", help="clip folder <data_root>/<dataset>/<index>")
    parser.add_argument("--all", metavar="DATA_ROOT", help="process every clip of this data root")
    parser.add_argument("--config", type=pathlib.Path, help="YAML overriding config/process.yaml")
    parser.add_argument("--stages", help=f"comma-separated subset of {','.join(STAGES)}")
    parser.add_argument("--force", action="store_true", help="redo stages that already finished")
    parser.add_argument("--workers", type=int, help="worker processes (overrides the config's workers)")
    parser.add_argument("--scheduler", help="dask.distributed scheduler address (tcp://host:8786)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars, warnings only")
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if (args.clip is None) == (args.all is None):
        parser.error("give either a clip folder or --all <data_root>")
    logging.basicConfig(format="process: %(message)s", level=logging.WARNING if args.quiet else logging.INFO)
    try:
        overrides = {}
        if args.workers is not None:
            if args.workers < 1:
                raise ConfigError("--workers must be at least 1")
            overrides["workers"] = args.workers
        if args.quiet:
            overrides["progress"] = False
        config = load_config(args.config, overrides)
        check_config(config)
        stages = parse_stages(args.stages, config)
        clips = [pathlib.Path(args.clip)] if args.clip else find_clips(args.all)
        if args.all and not clips:
            raise ClipError(f"no clips under {args.all} (expected <data_root>/<online*|offline*>/<index>/)")
        if args.all:
            recording = [c for c in clips if (c / schema.IN_PROGRESS_MARKER).exists()]
            for clip_path in recording:
                log.warning("%s: still being recorded, skipped", clip_path)
            clips = [c for c in clips if c not in recording]
    except ClipError as err:
        print(f"process: error: {err}", file=sys.stderr)
        return 2
    failed = 0
    for clip_path in clips:
        try:
            process_clip(clip_path, config, stages, force=args.force, scheduler=args.scheduler)
        except ClipError as err:  # ProcessError and the clip reader's errors: one line per clip
            print(f"process: error: {clip_path}: {err}", file=sys.stderr)
            failed += 1
        except KeyboardInterrupt:
            print("process: interrupted; unfinished stages have no completion marker and will be redone",
                  file=sys.stderr)
            return 130
    if len(clips) > 1:
        log.info("%d of %d clips processed", len(clips) - failed, len(clips))
    return 1 if failed else 0
