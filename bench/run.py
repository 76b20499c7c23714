#!/usr/bin/env python3
"""bench/run.py [--quick] [--scenario NAME|all ...] [--recorder online|offline|rosbag ...] [--duration S]

Records every scenario of bench/scenarios.yaml with each recorder against the simulator, prints one
table and writes bench/results/<date>.md and .json. Needs a sourced, built workspace (make bench
does both). Logic: surgsync.bench.
"""
import argparse
import datetime
import json
import pathlib
import subprocess
import sys
import tempfile

from surgsync.bench.errors import BenchError
from surgsync.bench.report import main_table
from surgsync.bench.scenarios import RECORDERS, load_config
from surgsync.bench.session import Scripts, add_stage_costs, run_bench, write_results
from surgsync.bench.stages import CodecCosts

BENCH_DIR = pathlib.Path(__file__).resolve().parent
DEFAULT_PORT = 11850  # the benchmark's master ports: 11850 + scenario position (bench range 11811-11899)


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.splitlines()[2])
    parser.add_argument("--config", type=pathlib.Path, default=BENCH_DIR / "scenarios.yaml", help="scenario table")
    parser.add_argument("--quick", action="store_true", help="short durations (development); results as <date>-quick")
    parser.add_argument("--duration", type=float, default=None, help="recorded seconds per run (overrides the table)")
    parser.add_argument("--scenario", action="append", default=None,
                        help="only this scenario (repeatable); 'all': every scenario of the table; "
                             "default: the table's default_scenarios")
    parser.add_argument("--recorder", action="append", choices=RECORDERS, default=None,
                        help="only this recorder (repeatable; default all)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="first roscore port (one per scenario)")
    parser.add_argument("--work-dir", type=pathlib.Path, default=None,
                        help="where recordings go while they are analysed (default: a temporary folder)")
    parser.add_argument("--keep-data", action="store_true", help="keep the recordings (bags reach gigabytes)")
    parser.add_argument("--results-dir", type=pathlib.Path, default=BENCH_DIR / "results")
    parser.add_argument("--notes", type=pathlib.Path, default=None,
                        help="markdown file put into the results as their 'Analysis' section (profiles, gaps)")
    parser.add_argument("--render", type=pathlib.Path, default=None, metavar="RESULTS.json",
                        help="record nothing: write the .md of an earlier run's .json again (with --notes)")
    return parser.parse_args(argv)


def png_encode_bench() -> str:
    """The built png_encode_bench of the sourced workspace (rosrun finds it the same way)."""
    try:
        out = subprocess.run(["catkin_find", "--without-underlays", "--libexec", "surgsync"],
                             capture_output=True, text=True, check=True)
        for folder in out.stdout.split():
            candidate = pathlib.Path(folder) / "png_encode_bench"
            if candidate.is_file():
                return str(candidate)
    except (OSError, subprocess.CalledProcessError):
        pass
    return "png_encode_bench"


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(BENCH_DIR), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def render(results_json: pathlib.Path, notes) -> int:
    try:
        document = json.loads(results_json.read_text())
    except (OSError, ValueError) as err:
        print(f"bench: error: cannot read {results_json}: {err}", file=sys.stderr)
        return 1
    if notes:
        document["notes"] = notes
    meta = document.get("meta") or {}
    if meta.get("codec_costs") and document.get("scenarios") and all("cameras" in s for s in document["scenarios"]):
        # the stage split and the budgets again, from the file's numbers (the model may have changed)
        add_stage_costs(document["results"], document["scenarios"], CodecCosts.from_json(meta["codec_costs"]),
                        (meta.get("machine") or {}).get("cores") or 1, float(meta["duration_s"]))
    write_results(document, results_json.parent, results_json.stem)
    print(f"bench: written {results_json.with_suffix('.md')}")
    return 0


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        notes = [args.notes.read_text().strip()] if args.notes else []
    except OSError as err:
        print(f"bench: error: cannot read {args.notes}: {err.strerror}", file=sys.stderr)
        return 1
    if args.render:
        return render(args.render, notes)
    try:
        config = load_config(args.config, quick=args.quick, duration_s=args.duration)
        config = config.select(args.scenario) if args.scenario else config.default()
        recorders = [r for r in RECORDERS if not args.recorder or r in args.recorder]
        date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
        stem = f"{date}-quick" if args.quick else date
        command = "bench/run.py " + " ".join(sys.argv[1:] if argv is None else argv)
        with tempfile.TemporaryDirectory(prefix="surgsync-bench-") as tmp:
            work_root = args.work_dir or pathlib.Path(tmp)
            document = run_bench(config, recorders, work_root, args.port, args.results_dir, stem, command.strip(),
                                 git_commit(),
                                 Scripts(BENCH_DIR.parent / "nodes" / "detached_match.py", BENCH_DIR / "bag_stamps.py",
                                         BENCH_DIR.parent / "launch", png_encode_bench()),
                                 keep_data=args.keep_data, notes=notes,
                                 log=lambda line: print(line, flush=True))
    except BenchError as err:
        print(f"bench: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("bench: interrupted; every process it started was stopped", file=sys.stderr)
        return 130
    print()
    print(main_table(document["results"]))
    print(f"\nbench: written {args.results_dir / stem}.md and .json")
    failed = [f"{s}/{r}" for s, by in document["results"].items() for r, v in by.items() if "error" in v]
    if failed:
        print(f"bench: failed runs: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
