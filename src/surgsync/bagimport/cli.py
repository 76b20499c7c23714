"""Command line of bag_to_raw.py (nodes/bag_to_raw.py): arguments, messages, exit codes.

Defaults come from the recorders' parameter files (config/recorder.yaml, config/raw_logger.yaml),
so a bag is converted with the stream selection and JPEG quality the raw logger would have used.
Every problem is one line on stderr, never a traceback: exit 0 when a raw log was written (notes
say what is missing or cut), 1 when nothing could be converted, 2 for bad arguments.
"""
from __future__ import annotations

import argparse
import pathlib
import sys
from typing import Dict, List, Optional

from ..params import ParamError, load_defaults
from ..rawlog.reader import RawLogError
from .convert import ImportOptions, convert_bags
from .errors import BagImportError

PROG = "bag_to_raw.py"
CONFIG_DIR = pathlib.Path(__file__).resolve().parents[3] / "config"


def _defaults() -> dict:
    defaults = {}
    for name in ("recorder.yaml", "raw_logger.yaml"):
        defaults.update(load_defaults(CONFIG_DIR / name))
    return defaults


def parse_tools(text: str) -> Dict[str, str]:
    """"PSM1:Large_Needle_Driver PSM2:Prograsp_Forceps" -> {arm: tool} (the recorders' form)."""
    tools = {}
    for item in text.replace(",", " ").split():
        arm, sep, tool = item.partition(":")
        if not sep or not arm or not tool:
            raise BagImportError(f"--tools takes ARM:TOOL items, got {item!r}")
        tools[arm] = tool
    return tools


def build_parser(defaults: dict) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description="Converts ROS 1 bags (rosbag record) of a dVRK into an offline raw log "
                               "<out>/offline_raw/<n>/ (raw_logger's format) for detached_match.py.")
    parser.add_argument("bags", nargs="*", help="bag files; several (split bags) are merged in time order; "
                                                "an unindexed .bag.active is reindexed in a temporary copy")
    parser.add_argument("--out", required=True, type=pathlib.Path, metavar="DATA_ROOT",
                        help="data root: the raw log goes to DATA_ROOT/offline_raw/<n>/")
    parser.add_argument("--camera-ns", default=defaults["camera_ns"], help="stereo rig namespace (%(default)s)")
    parser.add_argument("--side-ns", default=defaults["side_ns"], help="side camera namespace (%(default)s)")
    parser.add_argument("--arms", default=None,
                        help="arms to convert, e.g. 'PSM1 PSM2 ECM' (default: every arm with a topic in the bags)")
    parser.add_argument("--image-transport", choices=("raw", "compressed"), default=None,
                        help="stereo cameras' transport (default: as the bags hold the left camera)")
    parser.add_argument("--side-image-transport", choices=("raw", "compressed"), default=None,
                        help="side camera's transport (default: as the bags hold it)")
    parser.add_argument("--no-side-camera", action="store_true", help="leave the side camera out")
    parser.add_argument("--no-contact", action="store_true", help="leave /<PSM>/contact out")
    parser.add_argument("--jpeg-quality", type=int, default=defaults["jpeg_quality"],
                        help="JPEG quality of raw frames (compressed ones are stored as recorded; %(default)s)")
    parser.add_argument("--calibration-dir", default=defaults["calibration_dir"],
                        help="camera_calibration/ from this folder instead of the bags' camera_info")
    parser.add_argument("--hand-eye-dir", default=defaults["hand_eye_dir"],
                        help="its *.json are copied to hand_eye_calibration/")
    parser.add_argument("--user-id", default=str(defaults["user_id"]))
    parser.add_argument("--skill-level", default=defaults["skill_level"], help="Expert | Intermediate | Novice | Others")
    parser.add_argument("--case-type", default=defaults["case_type"])
    parser.add_argument("--tools", default=defaults["tools"], help="'PSM1:Large_Needle_Driver PSM2:Prograsp_Forceps'")
    parser.add_argument("--task", default=defaults["task"])
    parser.add_argument("--tmp-dir", default=None, help="where a bag that needs reindexing is copied (default: system)")
    parser.add_argument("--quiet", action="store_true", help="only errors and the result line")
    return parser


def options_from_args(args: argparse.Namespace) -> ImportOptions:
    if not 1 <= args.jpeg_quality <= 100:
        raise BagImportError(f"--jpeg-quality must be in 1..100, got {args.jpeg_quality}")
    return ImportOptions(
        camera_ns=args.camera_ns, side_ns=args.side_ns,
        arms=args.arms.replace(",", " ").split() if args.arms else None,
        image_transport=args.image_transport, side_image_transport=args.side_image_transport,
        side_camera=False if args.no_side_camera else None, contact=not args.no_contact,
        jpeg_quality=args.jpeg_quality, calibration_dir=args.calibration_dir, hand_eye_dir=args.hand_eye_dir,
        meta={"user_id": args.user_id, "skill_level": args.skill_level, "case_type": args.case_type,
              "tools": parse_tools(args.tools) if isinstance(args.tools, str) else dict(args.tools or {}),
              "task": args.task},
        tmp_dir=args.tmp_dir)


def main(argv: Optional[List[str]] = None) -> int:
    try:
        defaults = _defaults()
    except ParamError as err:
        print(f"{PROG}: {err}", file=sys.stderr)
        return 1
    args = build_parser(defaults).parse_args(argv)

    def say(line: str) -> None:
        if not args.quiet:
            print(f"{PROG}: {line}", file=sys.stderr, flush=True)

    try:
        options = options_from_args(args)
        result = convert_bags(args.bags, args.out, options, say=say)
    except (BagImportError, RawLogError, OSError) as err:
        print(f"{PROG}: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; the raw log written so far has no end_times.json (treated as cut)",
              file=sys.stderr)
        return 130
    report = result.report
    frames = ", ".join(f"{name} {camera['frames_written']}" for name, camera in report["cameras"].items())
    samples = sum(topic["samples"] for topic in report["topics"].values())
    state = "complete" if result.complete else "cut (no end_times.json: detached_match.py says so)"
    print(f"{PROG}: wrote {result.raw_dir}: frames {frames}; {samples} kinematic samples in "
          f"{sum(1 for t in report['topics'].values() if t['samples'])} logs; {state}")
    return 0
