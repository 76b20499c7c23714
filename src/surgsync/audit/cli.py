"""``sync_audit.py <clip>``: the residual video-kinematics lag of every camera, from tool motion.

    rosrun surgsync sync_audit.py <clip> [--max-lag-ms 1000] [--json FILE] [--correct DATA_ROOT]
                                  [--out DIR] [--no-plot] [--config process.yaml]
    python3 -m surgsync.audit <clip> ...

Prints one line per camera (left, right, side; then right-left, side-left): lag in ms (positive:
images stamped later than they were captured, the camera latency not removed), its 95 % block-
bootstrap interval, and whether it is identifiable (when not: why, and no number). Writes
``sync_audit.json``, ``sync_audit.txt`` and ``sync_audit.png`` (cost against lag per camera) to
``<clip>/preprocess/sync_audit/`` (``--out`` elsewhere). ``--json FILE`` adds the short form
``{camera: {"lag_ms", "ci_ms", "identifiable", "reason"}}``. ``--correct DATA_ROOT`` writes a re-timed
copy as a new clip ``DATA_ROOT/<dataset>/<next index>/`` (surgsync.audit.retime) and validates it.
Exit status: 0 done (identifiable or not), 1 the clip cannot be audited or corrected, 2 usage.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import sys
from typing import Any, Dict, Optional, Sequence

import numpy as np

from ..clip.errors import ClipError
from ..clip.io import atomic_write_bytes
from ..clip.validate import errors, validate_clip
from .errors import SyncAuditError
from .estimate import AuditSettings
from .retime import write_retimed
from .run import AuditResult, audit_clip

REPORT_FOLDER = "sync_audit"
CAMERAS = ("left", "right", "side")
SIGN = "lag = image stamp - true capture time, in the kinematics' clock; positive: camera latency not removed"


def _clean(value: Any) -> Any:
    """JSON-safe: numpy scalars to Python, NaN/inf to None, tuples to lists."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, pathlib.Path):
        return str(value)
    return value


def report_document(result: AuditResult, plot: Optional[str], corrected: Optional[pathlib.Path]) -> Dict[str, Any]:
    return _clean({
        "clip": result.clip, "sign": SIGN, "arms": result.arms, "frame_period_ms": result.frame_period_ms,
        "method": "kinematic tool-tip projection (reproject stage) against the tool tracked in the images; "
                  "coarse image-consistency search, template tracking, sub-frame least squares, block bootstrap",
        "settings": dataclasses.asdict(result.settings), "notes": result.notes,
        "cameras": {name: dict(r.summary(), reason=r.reason, details=r.details) for name, r in result.cameras.items()},
        "plot": plot, "corrected_copy": corrected})


def format_report(result: AuditResult) -> str:
    lines = [f"sync_audit: {result.clip} ({', '.join(result.arms)}; frame period {result.frame_period_ms:.2f} ms)"]
    lines += [f"sync_audit: {note}" for note in result.notes]
    lines.append(f"{'camera':10s} {'lag (ms)':>9s}  {'95 % interval (ms)':20s} {'tool frames':>11s}  identifiable")
    for name, r in result.cameras.items():
        lag = f"{r.lag_ms:9.2f}" if r.identifiable else f"{'-':>9s}"
        ci = f"[{r.ci_ms[0]:.2f}, {r.ci_ms[1]:.2f}]" if r.identifiable else "-"
        used = r.details.get("frames_used")
        verdict = "yes" if r.identifiable else f"no: {r.reason}"
        lines.append(f"{name:10s} {lag}  {ci:20s} {used if used is not None else '-':>11}  {verdict}")
    lines.append(f"({SIGN})")
    return "\n".join(lines)


def plot_costs(result: AuditResult, path: pathlib.Path) -> None:
    """Per camera: the coarse image-consistency cost over the whole lag range, and the RMS residual of
    the tracked tool around the estimate (both against lag)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cameras = [c for c in CAMERAS if c in result.cameras]
    figure, axes = plt.subplots(len(cameras), 2, figsize=(10, 2.8 * len(cameras)), squeeze=False)
    for row, camera in enumerate(cameras):
        r = result.cameras[camera]
        coarse_axes, fine_axes = axes[row]
        if r.coarse is not None:
            coarse_axes.plot(r.coarse[0], r.coarse[1], lw=1)
        if r.fine is not None:
            fine_axes.plot(r.fine[0], r.fine[1], lw=1)
        if r.identifiable:
            for ax in (coarse_axes, fine_axes):
                ax.axvline(r.lag_ms, color="tab:red", lw=1)
            fine_axes.axvspan(r.ci_ms[0], r.ci_ms[1], color="tab:red", alpha=0.2)
            title = f"{camera}: lag {r.lag_ms:.2f} ms, 95 % [{r.ci_ms[0]:.2f}, {r.ci_ms[1]:.2f}]"
        else:
            title = f"{camera}: not identifiable"
            fine_axes.text(0.5, 0.5, "\n".join(_wrap(r.reason or "", 60)), ha="center", va="center",
                           transform=fine_axes.transAxes, fontsize="small")
        coarse_axes.set(title=title, xlabel="lag (ms)", ylabel="patch-stack inconsistency",
                        xlim=(-result.settings.max_lag_ms, result.settings.max_lag_ms))
        fine_axes.set(title=f"{camera}: tracked tool vs kinematics", xlabel="lag (ms)", ylabel="RMS residual (px)")
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)


def _wrap(text: str, width: int):
    words, line = text.split(), ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            yield line
            line = word
        else:
            line = f"{line} {word}".strip()
    if line:
        yield line


def write_report(result: AuditResult, out_dir: pathlib.Path, plot: bool = True,
                 corrected: Optional[pathlib.Path] = None) -> pathlib.Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    plot_name = None
    if plot:
        plot_costs(result, out_dir / "sync_audit.png")
        plot_name = "sync_audit.png"
    document = report_document(result, plot_name, corrected)
    atomic_write_bytes(out_dir / "sync_audit.json", json.dumps(document, indent=1, allow_nan=False).encode(),
                       fsync=False)
    atomic_write_bytes(out_dir / "sync_audit.txt", (format_report(result) + "\n").encode(), fsync=False)
    return out_dir


def correct(result: AuditResult, data_root: pathlib.Path):
    """(the validated re-timed copy, the lags applied); SyncAuditError when the left lag is unknown."""
    left = result.cameras["left"]
    if not left.identifiable:
        raise SyncAuditError(f"--correct: the left camera's lag is not identifiable ({left.reason}); no corrected "
                             "copy written")
    lags = {c: result.cameras[c].lag_ms for c in CAMERAS if c in result.cameras and result.cameras[c].identifiable}
    corrected = write_retimed(result.clip, lags, data_root)
    problems = errors(validate_clip(corrected))
    if problems:
        raise SyncAuditError(f"the corrected copy {corrected} fails validation: {problems[0]}")
    return corrected, lags


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog="sync_audit.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("clip", help="a clip folder <data_root>/<dataset>/<index>")
    parser.add_argument("--max-lag-ms", type=float, default=AuditSettings.max_lag_ms,
                        help="lags searched: -MAX..+MAX ms (default %(default)g)")
    parser.add_argument("--json", metavar="FILE", help="also write {camera: {lag_ms, ci_ms, identifiable, reason}}")
    parser.add_argument("--correct", metavar="DATA_ROOT",
                        help="write a re-timed copy as a new clip under DATA_ROOT/<dataset>/ (the original is never edited)")
    parser.add_argument("--out", help="report folder (default <clip>/preprocess/sync_audit)")
    parser.add_argument("--no-plot", action="store_true", help="skip sync_audit.png")
    parser.add_argument("--config", type=pathlib.Path,
                        help="process.yaml whose reproject section (pose_topic, tip_offset_m, ecm_motion...) applies")
    parser.add_argument("--bootstrap", type=int, default=AuditSettings.bootstrap, help="bootstrap replicates")
    parser.add_argument("--work-width", type=int, default=AuditSettings.work_width_px,
                        help="frames wider than this many pixels are scaled down first (default %(default)d)")
    args = parser.parse_args(argv)
    try:
        settings = AuditSettings(max_lag_ms=args.max_lag_ms, bootstrap=args.bootstrap, work_width_px=args.work_width)
        result = audit_clip(args.clip, settings, args.config)
        out_dir = pathlib.Path(args.out) if args.out else result.clip / "preprocess" / REPORT_FOLDER
        corrected, failure, lags = None, None, {}
        if args.correct:
            try:
                corrected, lags = correct(result, pathlib.Path(args.correct))
            except ClipError as err:
                failure = err
        write_report(result, out_dir, plot=not args.no_plot, corrected=corrected)
        if args.json:
            try:
                atomic_write_bytes(pathlib.Path(args.json),
                                   json.dumps(_clean(result.summary()), indent=1, allow_nan=False).encode(), fsync=False)
            except OSError as err:
                raise SyncAuditError(f"cannot write --json {args.json}: {err.strerror or err}") from err
        print(format_report(result))
        print(f"sync_audit: report written to {out_dir}")
        if failure is not None:
            raise failure
        if corrected is not None:
            applied = ", ".join(f"{c} {v:+.2f} ms" for c, v in lags.items())
            print(f"sync_audit: corrected copy ({applied}) written to {corrected} (valid)")
    except ClipError as err:
        print(f"sync_audit: error: {err}", file=sys.stderr)
        return 1
    except OSError as err:  # the report folder or --json file cannot be written
        print(f"sync_audit: error: cannot write {err.filename or 'the report'}: {err.strerror or err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
