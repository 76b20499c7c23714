"""``rosrun surgsync skill_assessment.py <data_root> --scores scores.csv``: the paper's Table IV.

Reads the clips that scores.csv names (through surgsync.dataset), builds their feature streams
(features.py), deals four folds (folds.py), trains the multi-path model per fold (model.py) and
the kinematics-only tree baseline (baseline.py), and prints SROCC per fold with mean +- std, the
data it was computed on first. ``--json`` writes the whole run (seed, folds, hyper-parameters,
every clip's prediction).
"""
from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import pathlib
import platform
import sys
import time
from typing import Dict, List, Optional, Sequence

import numpy as np

from surgsync.clip.errors import ClipError
from surgsync.skill import baseline, features, folds as fold_lib, model as model_lib
from surgsync.skill.scores import GRS_ITEMS, ScoreError, read_scores_csv


class RunError(ValueError):
    """Bad input to a run (message for the user, no traceback)."""


def srocc(predicted: Sequence[float], truth: Sequence[float]) -> float:
    """Spearman's rank correlation; NaN where either side is constant (nothing to rank)."""
    from scipy.stats import spearmanr
    if len(set(np.round(predicted, 9))) < 2 or len(set(truth)) < 2:
        return float("nan")
    return float(spearmanr(predicted, truth).correlation)


def cpu_name() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def load_study(root: pathlib.Path, scores_path: pathlib.Path, task: Optional[str],
               window_frames: int, visual) -> tuple:
    rows = read_scores_csv(scores_path)
    if task:
        rows = [r for r in rows if r.get("task") == task]
        if not rows:
            raise RunError(f"{scores_path}: no clip of task {task!r}")
    clips = []
    for row in rows:
        path = (root / row["clip"]).resolve()
        if not path.is_dir():
            raise RunError(f"{scores_path}: clip {row['clip']} is not under {root}")
        clips.append(features.load_clip(path, window_frames, visual))
    return rows, clips


def streams_of(clip: features.ClipStreams, use_visual: bool) -> List[np.ndarray]:
    kinematic = np.concatenate([clip.kinematics, features.motion_channels(clip.kinematics)], 1)
    streams = [kinematic, clip.gestures]
    if use_visual:
        streams.append(clip.visual)
    return streams


def run_model(rows, clips, fold_sets, use_visual: bool, hp, seed: int, device: str) -> Dict:
    labels = np.array([[r[i] for i in GRS_ITEMS] for r in rows], np.float64)
    totals = labels.sum(1)
    result = {"srocc": [], "srocc_items": [], "predictions": {}, "final_loss": []}
    for k, test in enumerate(fold_sets):
        train = [i for i in range(len(rows)) if i not in set(test)]
        model, normalizer, history = model_lib.train(
            [streams_of(clips[i], use_visual) for i in train], labels[train], hp, seed + k, device)
        predicted = np.stack([model_lib.predict(model, normalizer, streams_of(clips[i], use_visual),
                                                clips[i].segments, hp, device) for i in test])
        result["srocc"].append(srocc(predicted.sum(1), totals[test]))
        result["srocc_items"].append({item: srocc(predicted[:, j], labels[test, j])
                                      for j, item in enumerate(GRS_ITEMS)})
        result["final_loss"].append(history[-1])
        for i, p in zip(test, predicted):
            result["predictions"][rows[i]["clip"]] = {"fold": k + 1, "grs_total": float(totals[i]),
                                                     "predicted_total": float(p.sum())}
    return result


def run_baseline(rows, clips, fold_sets, hp, seed: int) -> Dict:
    totals = np.array([r["grs_total"] for r in rows], np.float64)
    segs = [baseline.clip_segments(c.kinematics, c.segments, c.fps or 30.0, hp.min_segment_frames)
            for c in clips]
    result = {"srocc": [], "predictions": {}}
    for k, test in enumerate(fold_sets):
        train = [i for i in range(len(rows)) if i not in set(test)]
        predicted = baseline.fit_predict([segs[i] for i in train], totals[train],
                                         [segs[i] for i in test], seed + k)
        result["srocc"].append(srocc(predicted, totals[test]))
        for i, p in zip(test, predicted):
            result["predictions"][rows[i]["clip"]] = {"fold": k + 1, "predicted_total": p}
    return result


def summary_line(name: str, values: Sequence[float]) -> str:
    cells = " ".join(f"{v:7.3f}" for v in values)
    finite = [v for v in values if np.isfinite(v)]
    mean = f"{np.mean(finite):.3f} +- {np.std(finite):.3f}" if finite else "n/a"
    return f"{name:<28} {cells}   {mean}" + ("" if len(finite) == len(values) else
                                             "  (NaN: a constant prediction or labels)")


def describe_data(root, scores_path, rows, clips) -> Dict:
    digest = hashlib.sha256(pathlib.Path(scores_path).read_bytes()).hexdigest()[:16]
    return {"data_root": str(root), "scores": str(scores_path), "scores_sha256_16": digest,
            "clips": len(rows), "users": len({r["user_id"] for r in rows}),
            "tasks": sorted({r.get("task") or "" for r in rows}),
            "skill_levels": sorted({r.get("skill_level") or "" for r in rows}),
            "frames": int(sum(len(c.kinematics) for c in clips)),
            "segment_sources": sorted({c.segment_source for c in clips}),
            "gestures_annotated_clips": int(sum(c.gestures_annotated for c in clips))}


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="skill_assessment.py",
        description="Skill assessment on SurgSync clips (Table IV): multi-path model and a "
                    "kinematics-only tree baseline, SROCC per fold.")
    parser.add_argument("data_root")
    parser.add_argument("--scores", help="scores CSV (default <data_root>/scores.csv)")
    parser.add_argument("--task", help="only the clips of this task (default: every task)")
    parser.add_argument("--resnet-checkpoint", help="ResNet state dict for the visual path "
                        "(none: no visual path; nothing is downloaded)")
    parser.add_argument("--resnet-arch", default="resnet101", help="torchvision ResNet of the "
                        "checkpoint (resnet101: 2048-D features, as the paper)")
    parser.add_argument("--resnet-image-size", type=int, default=224,
                        help="frames are resized to this square before the ResNet (224)")
    parser.add_argument("--folds", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--epochs", type=int, default=model_lib.HyperParameters.epochs)
    parser.add_argument("--crop-frames", type=int, default=model_lib.HyperParameters.crop_frames)
    parser.add_argument("--device", default="auto", help="auto (a GPU when present), cpu, cuda")
    parser.add_argument("--json", help="write the run as JSON here")
    return parser.parse_args(argv)


def _json_safe(value):
    """NaN (no rank correlation) as null, numpy scalars as numbers: strict JSON."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
    args.command = "skill_assessment.py " + " ".join(argv)
    try:
        return _run(args)
    except (RunError, ScoreError, ClipError, fold_lib.FoldError, OSError) as err:
        print(f"skill_assessment: {err}", file=sys.stderr)
        return 1


def _run(args) -> int:
    import torch
    started = time.monotonic()
    root = pathlib.Path(args.data_root).resolve()
    scores_path = pathlib.Path(args.scores) if args.scores else root / "scores.csv"
    device = ("cuda" if torch.cuda.is_available() else "cpu") if args.device == "auto" else args.device
    hp = model_lib.HyperParameters(epochs=args.epochs, crop_frames=args.crop_frames)
    visual = features.VisualEncoder(args.resnet_checkpoint, args.resnet_arch,
                                    args.resnet_image_size, device=device) \
        if args.resnet_checkpoint else None
    rows, clips = load_study(root, scores_path, args.task, hp.crop_frames, visual)
    fold_sets = fold_lib.stratified_folds(rows, args.folds)
    data = describe_data(root, scores_path, rows, clips)
    print(f"data: {data['clips']} clips of {data['users']} users ({', '.join(data['tasks'])}; "
          f"{', '.join(data['skill_levels'])}) from {root}, scores {scores_path} "
          f"(sha256 {data['scores_sha256_16']}), {data['frames']} frames; segments: "
          f"{', '.join(data['segment_sources'])}; gestures annotated in "
          f"{data['gestures_annotated_clips']} clip(s) (zeros elsewhere)")
    torch.set_num_threads(max(1, min(torch.get_num_threads(), 2)))
    results = {"kinematic path": run_model(rows, clips, fold_sets, False, hp, args.seed, device)}
    if visual is not None:
        results["multi-path (kin+ges+vis)"] = run_model(rows, clips, fold_sets, True, hp,
                                                        args.seed, device)
    results["baseline: trees on motion"] = run_baseline(rows, clips, fold_sets, hp, args.seed)
    print(f"\nSROCC of the GRS total per fold ({args.folds} folds, users kept whole)")
    print(f"{'':<28} " + " ".join(f" fold {k + 1}" for k in range(args.folds)) + "   mean +- std")
    for name, result in results.items():
        print(summary_line(name, result["srocc"]))
    run = {"command": args.command,
           "date_utc": datetime.datetime.utcnow().strftime("%Y-%m-%dT%H:%M:%SZ"),
           "seed": args.seed, "device": device, "cpu": cpu_name(), "torch": torch.__version__,
           "data": data, "folds": fold_lib.fold_summary(rows, fold_sets),
           "hyper_parameters": hp.as_dict(), "visual": visual.tag if visual else None,
           "results": results, "elapsed_s": round(time.monotonic() - started, 1)}
    text = json.dumps(_json_safe(run), indent=2)
    if args.json:
        pathlib.Path(args.json).write_text(text + "\n")
        print(f"run: {args.json}")
    bad = [n for n, r in results.items() if not all(np.isfinite(r["srocc"]))]
    return 0 if not bad else 2
