"""GRS-style ground-truth scores of a simulated operator, and the scores.csv a run reads.

The six items are JIGSAWS' global rating scale items, 1..5 each. Each item is computed from the
operator profile parameters it is about (surgsync.sim.trajectory.OperatorProfile), mapped onto
[0, 1] over the range the profiles span, plus Gaussian noise (a rater's disagreement), rounded to
an integer and clamped to 1..5. The noise is seeded by the clip, so a study is reproducible.
"""
from __future__ import annotations

import csv
import json
import pathlib
from typing import Dict, List, Mapping, Sequence

import numpy as np

from surgsync.sim.trajectory import OperatorProfile

GRS_ITEMS = ("respect_for_tissue", "suture_needle_handling", "time_and_motion",
             "flow_of_operation", "overall_performance", "quality_of_final_product")
SCORES_FILE = "skill_scores.json"  # written beside each study clip's meta_data.json
RATER_NOISE_SD = 0.35              # per item, in score points
CSV_KEYS = ("clip", "user_id", "skill_level", "task") + GRS_ITEMS + ("grs_total", "clip_tag")


class ScoreError(ValueError):
    """A scores file that cannot be used."""


def _unit(value: float, worst: float, best: float) -> float:
    """value on [0, 1]: 0 at the worst end of the profiles' range, 1 at the best."""
    return float(np.clip((value - worst) / (best - worst), 0.0, 1.0))


def item_qualities(profile: OperatorProfile) -> Dict[str, float]:
    """Each GRS item's noise-free quality in [0, 1] from the profile parameters it rates.

    Ranges: the profiles' parameters at skill 0 (worst) and 1 (best), trajectory.operator_profile.
    """
    if not profile.active:
        raise ScoreError("an operator without a profile (operator_profile none) has no skill scores")
    tissue = _unit(profile.tremor_rad, 0.0017, 0.0002)         # tremor against the tissue
    handling = _unit(profile.jaw_permille, 2000, 1000)          # repeated grasps
    economy = _unit(profile.path_scale, 1.8, 1.0)               # path length
    speed = _unit(profile.speed_permille, 800, 1100)
    flow = _unit(profile.pause_ns, 3.0e9, 0.6e9)                # idle pauses
    motion = 0.5 * (economy + speed)
    overall = (tissue + handling + motion + flow) / 4.0
    return {"respect_for_tissue": tissue, "suture_needle_handling": handling,
            "time_and_motion": motion, "flow_of_operation": flow,
            "overall_performance": overall, "quality_of_final_product": 0.5 * (handling + economy)}


def grs_scores(profile: OperatorProfile, noise_seed: int,
               noise_sd: float = RATER_NOISE_SD) -> Dict[str, int]:
    """The six items (1..5) and their sum ``grs_total`` (6..30) for one clip."""
    rng = np.random.default_rng(noise_seed)
    scores = {}
    for item, quality in item_qualities(profile).items():
        raw = 1.0 + 4.0 * quality + rng.normal(0.0, noise_sd)
        scores[item] = int(np.clip(np.floor(raw + 0.5), 1, 5))
    scores["grs_total"] = sum(scores[i] for i in GRS_ITEMS)
    return scores


def write_clip_scores(clip: pathlib.Path, record: Mapping) -> pathlib.Path:
    path = pathlib.Path(clip) / SCORES_FILE
    path.write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return path


def write_scores_csv(path: pathlib.Path, rows: Sequence[Mapping]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_KEYS, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow(row)


def read_scores_csv(path) -> List[Dict]:
    """Rows of scores.csv: clip (relative to the data root), user_id, skill_level, task, six items,
    grs_total. A clear ScoreError on a missing file, column or a non-numeric score."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ScoreError(f"{path}: no such scores file")
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        missing = [k for k in ("clip", "user_id") + GRS_ITEMS if k not in (reader.fieldnames or [])]
        if missing:
            raise ScoreError(f"{path}: missing column(s) {', '.join(missing)}")
        rows = []
        for line, row in enumerate(reader, start=2):
            try:
                for item in GRS_ITEMS:
                    row[item] = float(row[item])
            except ValueError as err:
                raise ScoreError(f"{path}:{line}: {err}") from None
            row["grs_total"] = sum(row[i] for i in GRS_ITEMS)
            rows.append(row)
    if not rows:
        raise ScoreError(f"{path}: no rows")
    return rows
