#!/usr/bin/env python3
"""rosrun surgsync detached_match.py <raw_dir> [--fps 30] [--out <data_root>] [--k 1] [--interpolate linear] [--image-tolerance-ms T] [--kinematic-max-gap-ms 50] [--export-kinematics csv|parquet]

Matches an offline raw log (raw_logger) into a raw clip, offline variant. Logic: surgsync.detached_match.
"""
import argparse
import pathlib
import sys

from tqdm import tqdm

from surgsync.clip.errors import ClipError
from surgsync.detached_match import INTERPOLATIONS, MatchError, MatchOptions, run_match
from surgsync.rawlog.reader import RawLogError


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="detached_match.py", description=__doc__.splitlines()[2])
    parser.add_argument("raw_dir", type=pathlib.Path, help="<data_root>/offline_raw/<n>/ written by raw_logger")
    parser.add_argument("--fps", type=float, default=None,
                        help="reference timeline rate in Hz (default: the left camera's rate)")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="data root of the clip: <out>/offline_data/<n>/ (default: the raw log's data root)")
    parser.add_argument("--k", type=int, default=1, help="closest samples kept per topic (time_syn, latency)")
    parser.add_argument("--interpolate", choices=INTERPOLATIONS, default="linear",
                        help="value at exactly the reference stamp (linear/slerp) or the closest sample (none)")
    defaults = MatchOptions()
    parser.add_argument("--image-tolerance-ms", type=float, default=defaults.image_tolerance_ms,
                        help="farthest a right/side frame may be from the left one; a left frame without "
                             "one is skipped (default: half that camera's nominal frame period + 5 ms)")
    parser.add_argument("--camera-rate-hz", action="append", default=[], metavar="CAMERA=HZ",
                        help="a camera's nominal frame rate (left, right, side), repeatable; default: "
                             "its shortest common frame interval in the log (lost frames do not lower it)")
    parser.add_argument("--kinematic-max-gap-ms", type=float, default=defaults.kinematic_max_gap_ms,
                        help="farthest apart the two samples interpolated at a frame may be (without "
                             "interpolation: the closest at most half of it away); else the topic is "
                             "absent from that frame (default %(default)s)")
    parser.add_argument("--latency-ms", action="append", default=[], metavar="CAMERA=MS",
                        help="a camera's capture latency (header stamp - capture time), repeatable; "
                             "default: the raw log's (the logger's *_latency_ms / latency_file), else 0 "
                             "(uncalibrated, noted)")
    parser.add_argument("--workers", type=int, default=defaults.workers, help="PNG encoder processes")
    parser.add_argument("--png-compression", type=int, default=defaults.png_compression, choices=range(10),
                        metavar="0-9", help="PNG compression level (1: fast)")
    parser.add_argument("--export-kinematics", choices=("csv", "parquet"), default=None,
                        help="also write every kinematic sample of the raw log, per topic, with its stamps "
                             "and matched frame, to <clip>/kinematics_full/ (parquet needs pyarrow)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser.parse_args(argv)


def parse_camera_values(values, flag, unit):
    """CAMERA=NUMBER arguments -> ((camera, number), ...); a malformed one ends the program."""
    pairs = []
    for value in values:
        name, sep, number = value.partition("=")
        try:
            pairs.append((name, float(number)))
        except ValueError:
            sep = ""
        if not sep or not name:
            sys.exit(f"detached_match.py: {flag} takes CAMERA={unit}, got {value!r}")
    return tuple(pairs)


def main(argv=None) -> int:
    args = parse_args(argv)
    raw_dir = args.raw_dir
    # <data_root>/offline_raw/<n> -> <data_root>
    data_root = args.out if args.out is not None else raw_dir.resolve().parent.parent
    options = MatchOptions(fps=args.fps, k=args.k, interpolate=args.interpolate, workers=args.workers,
                           png_compression=args.png_compression, image_tolerance_ms=args.image_tolerance_ms,
                           kinematic_max_gap_ms=args.kinematic_max_gap_ms,
                           camera_rates_hz=parse_camera_values(args.camera_rate_hz, "--camera-rate-hz", "HZ"),
                           latency_ms=parse_camera_values(args.latency_ms, "--latency-ms", "MS"))
    bar = None

    def progress(done, total):
        nonlocal bar
        if args.no_progress:
            return
        if bar is None:
            bar = tqdm(total=total, initial=done, unit="frame", desc="detached_match", file=sys.stderr)
        bar.update(done - bar.n)

    try:
        result = run_match(raw_dir, data_root, options, progress=progress,
                           log=lambda line: print(f"detached_match: {line}", file=sys.stderr),
                           export_kinematics=args.export_kinematics)
    except (MatchError, RawLogError, ClipError, OSError) as err:
        print(f"detached_match: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("detached_match: interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    finally:
        if bar is not None:
            bar.close()
    report = result.report
    print(f"detached_match: {result.frames} frames at {report['fps']:.3f} Hz -> {result.clip_dir}"
          f" ({result.resumed_frames} resumed); {report['elapsed_s']:.1f} s for "
          f"{report['window']['duration_s']:.1f} s recorded")
    for line in report["cut"]:
        print(f"detached_match: cut: {line}")
    overall = report["latency_ms"]["all_topics"]
    if overall["count"]:
        print(f"detached_match: latency |stamp - reference| {overall['mean_ms']:.3f} ± {overall['std_ms']:.3f} ms "
              f"(median {overall['median_ms']:.3f}, p99 {overall['p99_ms']:.3f}, max {overall['max_ms']:.3f}) "
              f"over {overall['count']} matched samples; report: {result.clip_dir / 'match_report.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
