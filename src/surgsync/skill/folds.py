"""Four folds stratified by GRS, user identity kept whole.

Each user's clips go to one fold (a model is never tested on a user it trained on), and users are
dealt to folds in order of their mean GRS total, in a serpentine (1 2 3 4 4 3 2 1 ...), so every
fold gets a share of each GRS range. With a skill level per user (the simulated study: the same
number of users per level) the deal runs level by level first, so each fold holds users of every
level. The paper balances user identity across folds instead; keeping users whole is the stricter
choice (docs/skill_assessment.md).
"""
from __future__ import annotations

from collections import defaultdict
from typing import Dict, List, Mapping, Sequence


class FoldError(ValueError):
    """Too few users for the folds asked."""


def stratified_folds(rows: Sequence[Mapping], n_folds: int = 4) -> List[List[int]]:
    """Row indices of each fold's test clips; rows need user_id and grs_total."""
    users: Dict[str, List[int]] = defaultdict(list)
    for i, row in enumerate(rows):
        users[str(row["user_id"])].append(i)
    if len(users) < n_folds:
        raise FoldError(f"{len(users)} user(s) for {n_folds} folds: each user's clips stay in one "
                        f"fold, so at least {n_folds} users are needed")

    def mean_grs(user: str) -> float:
        return sum(float(rows[i]["grs_total"]) for i in users[user]) / len(users[user])

    def level(user: str) -> str:
        return str(rows[users[user][0]].get("skill_level") or "")

    # by level (alphabetical, only to be deterministic), then by mean GRS, then by name
    order = sorted(users, key=lambda u: (level(u), mean_grs(u), u))
    folds: List[List[int]] = [[] for _ in range(n_folds)]
    for position, user in enumerate(order):
        lap, slot = divmod(position, n_folds)
        fold = slot if lap % 2 == 0 else n_folds - 1 - slot
        folds[fold].extend(users[user])
    return [sorted(f) for f in folds]


def fold_summary(rows: Sequence[Mapping], folds: Sequence[Sequence[int]]) -> List[Dict]:
    """Per fold: clips, users, levels and GRS totals (the run's JSON)."""
    summary = []
    for k, fold in enumerate(folds):
        summary.append({"fold": k + 1, "clips": len(fold),
                        "users": sorted({str(rows[i]["user_id"]) for i in fold}),
                        "skill_levels": sorted({str(rows[i].get("skill_level") or "")
                                                for i in fold}),
                        "grs_total": [float(rows[i]["grs_total"]) for i in fold]})
    return summary
