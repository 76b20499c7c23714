#!/usr/bin/env python3
"""Accuracy of the sync audit over the full grid: every latency x every seed, all cameras.

    python3 bench/sync_audit_bench.py [--seeds 5] [--latencies 0,20,45,100,500] [--out bench/results]

Per seed one simulator-like clip is rendered (test/python/sync_clip_factory.py: 320x240, 8 s at
30 Hz, left/right/side with the same latency) and re-stamped for each latency; every clip is
audited (surgsync.audit.audit_clip) and, at 45 ms, corrected (--correct) and the copy's equivalent
time error measured against the simulator's ground truth (sync_clip_factory.equivalent_time_errors_ms). Writes
``sync_audit_<date>.json`` (every case) and ``sync_audit_<date>.md`` (tables) to --out; the
acceptance is a median error within 2 ms per (latency, camera) and a mean copy error <= 1 ms.
"""
import argparse
import datetime
import json
import os
import pathlib
import platform
import sys
import tempfile
import time

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "src"))
sys.path.insert(0, str(REPO_ROOT / "test" / "python"))

import numpy as np  # noqa: E402

CAMERAS = ("left", "right", "side")
TOLERANCE_MS = 2.0


def cpu_model() -> str:
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--latencies", default="0,20,45,100,500", help="ms, comma-separated")
    parser.add_argument("--out", type=pathlib.Path, default=REPO_ROOT / "bench" / "results")
    args = parser.parse_args(argv)
    latencies = [float(v) for v in args.latencies.split(",")]
    with tempfile.TemporaryDirectory(prefix="sync_audit_bench_") as scratch:
        return run(latencies, range(args.seeds), pathlib.Path(scratch), args.out)


def run(latencies, seeds, scratch: pathlib.Path, out: pathlib.Path) -> int:
    import shutil

    import sync_clip_factory as factory
    from surgsync.audit import audit_clip, write_retimed
    from surgsync.clip import validate_clip

    started = time.time()
    load_before = os.getloadavg()
    cases, corrections = [], []
    for seed in seeds:
        tick = time.perf_counter()
        specs = factory.make_sync_clips(scratch / f"seed{seed}", latencies, seed=seed)
        render_s = time.perf_counter() - tick
        for spec in specs:
            tick = time.perf_counter()
            result = audit_clip(spec.path)
            audit_s = time.perf_counter() - tick
            latency_ms = spec.latency_ns["left"] / 1e6
            for camera in CAMERAS + ("side-left",):
                r = result.cameras[camera]
                truth = 0.0 if camera == "side-left" else latency_ms
                cases.append({"seed": seed, "latency_ms": latency_ms, "camera": camera, "lag_ms": r.lag_ms,
                              "ci_ms": list(r.ci_ms) if r.ci_ms else None, "identifiable": r.identifiable,
                              "reason": r.reason, "error_ms": None if r.lag_ms is None else round(r.lag_ms - truth, 3),
                              "audit_s": round(audit_s, 2), "render_s": round(render_s, 2)})
                print(json.dumps(cases[-1]), flush=True)
            if latency_ms == 45.0 and result.cameras["left"].identifiable:
                lags = {c: result.cameras[c].lag_ms for c in CAMERAS if result.cameras[c].identifiable}
                copy = write_retimed(spec.path, lags, scratch / f"corrected{seed}")
                errors = factory.equivalent_time_errors_ms(copy, seed)
                corrections.append({"seed": seed, "valid": validate_clip(copy) == [],
                                    "mean_abs_ms": round(float(np.abs(errors).mean()), 3),
                                    "mean_ms": round(float(errors.mean()), 3),
                                    "p95_abs_ms": round(float(np.percentile(np.abs(errors), 95)), 3)})
                print(json.dumps(corrections[-1]), flush=True)
        shutil.rmtree(scratch / f"seed{seed}")
    summary = {}
    ok = True
    for latency_ms in latencies:
        for camera in CAMERAS + ("side-left",):
            errors = [c["error_ms"] for c in cases if c["latency_ms"] == latency_ms and c["camera"] == camera]
            known = [e for e in errors if e is not None]
            median = float(np.median(known)) if known else None
            passed = len(known) == len(errors) and median is not None and abs(median) <= TOLERANCE_MS
            ok &= passed
            summary[f"{latency_ms:g}/{camera}"] = {"median_error_ms": median, "max_abs_error_ms":
                                                   max(abs(e) for e in known) if known else None,
                                                   "identifiable": f"{len(known)}/{len(errors)}", "pass": passed}
    ok &= all(c["valid"] and c["mean_abs_ms"] <= 1.0 for c in corrections)
    stamp = datetime.datetime.utcnow()
    machine = {"cpu": cpu_model(), "cores": os.cpu_count(), "load_before": load_before, "load_after": os.getloadavg(),
               "python": platform.python_version()}
    document = {"date": stamp.isoformat(timespec="seconds") + "Z", "machine": machine, "tolerance_ms": TOLERANCE_MS,
                "seconds": round(time.time() - started, 1), "summary": summary, "corrections": corrections,
                "cases": cases, "pass": ok}
    out.mkdir(parents=True, exist_ok=True)
    name = f"sync_audit_{stamp:%Y-%m-%d}"
    (out / f"{name}.json").write_text(json.dumps(document, indent=1) + "\n")
    (out / f"{name}.md").write_text(markdown(document, latencies, seeds) + "\n")
    print(f"sync_audit_bench: {'PASS' if ok else 'FAIL'}; written {out / name}.json and .md")
    return 0 if ok else 1


def markdown(document, latencies, seeds) -> str:
    machine = document["machine"]
    lines = [f"# Sync audit accuracy {document['date']}", "",
             f"Machine: {machine['cpu']}, {machine['cores']} cores, load {machine['load_before'][0]:.2f} before, "
             f"{machine['load_after'][0]:.2f} after; Python {machine['python']}; {document['seconds']} s in all.",
             "Clips: test/python/sync_clip_factory.py, 320x240, 8 s at 30 Hz, the same latency on every camera. "
             "Error = recovered lag - true latency (side-left: - 0).", "",
             "| latency (ms) | camera | " + " | ".join(f"seed {s}: lag [95 % CI]" for s in seeds)
             + " | median error | pass |",
             "| --- | --- | " + " | ".join("---" for _ in seeds) + " | --- | --- |"]
    for latency_ms in latencies:
        for camera in CAMERAS + ("side-left",):
            cells = []
            for seed in seeds:
                case = next(c for c in document["cases"] if c["seed"] == seed and c["latency_ms"] == latency_ms
                            and c["camera"] == camera)
                cells.append("not identifiable" if case["lag_ms"] is None else
                             f"{case['lag_ms']:.2f} [{case['ci_ms'][0]:.2f}, {case['ci_ms'][1]:.2f}]")
            entry = document["summary"][f"{latency_ms:g}/{camera}"]
            median = "-" if entry["median_error_ms"] is None else f"{entry['median_error_ms']:+.2f}"
            lines.append(f"| {latency_ms:g} | {camera} | " + " | ".join(cells) + f" | {median} | "
                         f"{'yes' if entry['pass'] else 'NO'} |")
    lines += ["", "Corrected copies (--correct on the 45 ms clips): equivalent time error of the kinematics at the "
              "true capture time, per frame and PSM where the tip moves >= 5 mm/s.", "",
              "| seed | valid | mean abs (ms) | mean (ms) | p95 abs (ms) |", "| --- | --- | --- | --- | --- |"]
    for c in document["corrections"]:
        lines.append(f"| {c['seed']} | {c['valid']} | {c['mean_abs_ms']:.3f} | {c['mean_ms']:+.3f} | {c['p95_abs_ms']:.3f} |")
    audit_s = [c["audit_s"] for c in document["cases"]]
    lines += ["", f"Audit time per clip (3 cameras, 240 frames each): median {np.median(audit_s):.2f} s, "
              f"max {max(audit_s):.2f} s. Overall: {'PASS' if document['pass'] else 'FAIL'}."]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
