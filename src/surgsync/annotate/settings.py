"""Options of annotate.py: defaults from config/annotate.yaml, overridden on the command line."""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
from typing import List, Optional, Sequence

from surgsync.params import ParamError, load_defaults

DEFAULTS_PATH = pathlib.Path(__file__).resolve().parents[3] / "config" / "annotate.yaml"


@dataclasses.dataclass(frozen=True)
class AnnotateSettings:
    clip: pathlib.Path
    vocabulary: Optional[pathlib.Path]
    autosave_interval_s: float
    prefetch_ahead_frames: int
    prefetch_threads: int
    display_height_px: int
    all_cameras: bool


def _bool(text: str) -> bool:
    lowered = str(text).lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def build_parser(defaults) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="annotate.py", description="Label contact, phase, step, gesture and meta data of a raw clip.")
    parser.add_argument("clip", type=pathlib.Path, help="clip folder <data_root>/<dataset>/<index>")
    types = {"vocabulary": str, "autosave_interval_s": float, "prefetch_ahead_frames": int,
             "prefetch_threads": int, "display_height_px": int, "all_cameras": _bool}
    unknown = set(defaults) - set(types)
    if unknown:
        raise ParamError(f"{DEFAULTS_PATH}: unknown option(s) {sorted(unknown)}")
    for name, kind in types.items():
        if name not in defaults:
            raise ParamError(f"{DEFAULTS_PATH}: option {name} has no default")
        parser.add_argument(f"--{name.replace('_', '-')}", dest=name, type=kind, default=defaults[name],
                            metavar=name.upper(), help=f"default: {defaults[name]!r}")
    return parser


def strip_ros_arguments(argv: Sequence[str]) -> List[str]:
    """Drop the ``name:=value`` remappings roslaunch/rosrun may append (the GUI has no topics)."""
    return [a for a in argv if ":=" not in a]


def parse_settings(argv: Sequence[str], defaults_path=DEFAULTS_PATH) -> AnnotateSettings:
    """Settings from the command line; argparse exits with a one-line usage error on bad values."""
    parser = build_parser(load_defaults(defaults_path))
    args = parser.parse_args(strip_ros_arguments(argv))
    if args.autosave_interval_s < 0 or args.prefetch_ahead_frames < 1 or args.prefetch_threads < 1 \
            or args.display_height_px < 16:
        parser.error("need autosave-interval-s >= 0, prefetch-ahead-frames >= 1, prefetch-threads >= 1 "
                     "and display-height-px >= 16")
    return AnnotateSettings(
        clip=args.clip, vocabulary=pathlib.Path(args.vocabulary) if args.vocabulary else None,
        autosave_interval_s=args.autosave_interval_s, prefetch_ahead_frames=args.prefetch_ahead_frames,
        prefetch_threads=args.prefetch_threads, display_height_px=args.display_height_px,
        all_cameras=args.all_cameras)
