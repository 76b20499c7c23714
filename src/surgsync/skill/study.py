"""Record a simulated skill study: users x profiles x tasks, one clip each, into a data root.

Each clip is a real recording: ``roslaunch surgsync record_online.launch sim:=true`` on a fresh
master, the simulator (dvrk_sim, camera_sim) moving the PSMs as the user's operator profile says
(``operator_profile``, ``operator_seed`` in a per-clip copy of config/sim.yaml) and the online
recorder writing the clip with meta_data.json filled (user_id, operator_skill_level, task). Beside
it the study writes ``skill_scores.json`` (scores.grs_scores: the profile's GRS items with rater
noise) and, for the whole study, ``<data_root>/scores.csv`` that skill_assessment.py reads.
No rospy here: roslaunch runs as a subprocess.
"""
from __future__ import annotations

import dataclasses
import os
import pathlib
import signal
import socket
import subprocess
import time
from typing import Dict, List, Optional, Sequence

import yaml

from surgsync.sim.trajectory import PROFILE_LEVELS, operator_profile
from surgsync.skill import scores as score_lib

SKILL_LEVEL_NAMES = {"novice": "Novice", "intermediate": "Intermediate", "expert": "Expert"}
TASKS = ("suturing", "knot_tying", "needle_passing")


class StudyError(RuntimeError):
    """A recording that failed; the message names its log."""


@dataclasses.dataclass(frozen=True)
class StudyClip:
    user_id: str
    profile: str         # novice | intermediate | expert
    operator_seed: int   # per user: the user's skill within the level
    task: str
    trajectory_seed: int  # per clip: the motion itself

    @property
    def noise_seed(self) -> int:
        return self.trajectory_seed * 7919 + self.operator_seed


def plan_study(users_per_level: int, tasks: Sequence[str], trials: int = 1,
               seed: int = 1) -> List[StudyClip]:
    """Every user (``users_per_level`` of each level) does every task ``trials`` times."""
    unknown = [t for t in tasks if t not in TASKS]
    if unknown or not tasks:
        raise StudyError(f"unknown task(s) {unknown}: use some of {', '.join(TASKS)}")
    if users_per_level < 1 or trials < 1:
        raise StudyError("users_per_level and trials must be >= 1")
    clips = []
    user = 0
    for level in PROFILE_LEVELS:
        for _ in range(users_per_level):
            user += 1
            operator_seed = seed * 1000 + user
            for task_index, task in enumerate(tasks):
                for trial in range(trials):
                    trajectory_seed = seed * 100000 + user * 100 + task_index * 10 + trial
                    clips.append(StudyClip(f"sim_user_{user:02d}", level, operator_seed, task,
                                           trajectory_seed))
    return clips


def sim_config(base: dict, clip: StudyClip, width: int, height: int, rate_hz: float) -> dict:
    """config/sim.yaml with the clip's seeds and profile in both nodes, small mono-sized images."""
    config = yaml.safe_load(yaml.safe_dump(base))  # a deep copy, anchors resolved
    for node in ("dvrk_sim", "camera_sim"):
        config[node].update(seed=clip.trajectory_seed, operator_profile=clip.profile,
                            operator_seed=clip.operator_seed)
    config["camera_sim"].update(stereo_width=width, stereo_height=height, stereo_rate_hz=rate_hz,
                                enable_side=False)
    return config


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _clips_in(root: pathlib.Path) -> set:
    folder = root / "online"
    return {p for p in folder.iterdir() if p.is_dir()} if folder.is_dir() else set()


def _stop_session(launch: subprocess.Popen) -> None:
    """Ctrl-C to roslaunch's session (it stops its nodes), then SIGKILL what is left."""
    for sig, wait_s in ((signal.SIGINT, 20.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(launch.pid, sig)
        except ProcessLookupError:
            return
        try:
            launch.wait(timeout=wait_s)
            if sig == signal.SIGKILL:
                return
        except subprocess.TimeoutExpired:
            continue


def record_clip(clip: StudyClip, root: pathlib.Path, config_path: pathlib.Path, duration_s: float,
                log_path: pathlib.Path, timeout_s: float) -> pathlib.Path:
    """One recording on a fresh master; the new clip folder."""
    before = _clips_in(root)
    port = _free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1")
    command = ["roslaunch", "-p", str(port), "surgsync", "record_online.launch", "sim:=true",
               "mono:=true", f"duration:={duration_s:g}", f"data_root:={root}",
               f"sim_config:={config_path}", f"user_id:={clip.user_id}",
               f"skill_level:={SKILL_LEVEL_NAMES[clip.profile]}", f"task:={clip.task}",
               "case_type:=Digital Simulation", "output:=log"]
    with open(log_path, "w") as log:
        # a session of its own: on a timeout the whole launch (master, nodes) is stopped
        launch = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env,
                                  start_new_session=True)
        try:
            returncode = launch.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            _stop_session(launch)
            raise StudyError(f"recording {clip} ran past {timeout_s:g} s (log: {log_path})") from None
    new = sorted(_clips_in(root) - before, key=lambda p: int(p.name) if p.name.isdigit() else -1)
    if returncode != 0 or len(new) != 1:
        raise StudyError(f"recording {clip} failed (exit {returncode}, {len(new)} new "
                         f"clip(s); log: {log_path})")
    frames = sum(1 for _ in (new[0] / "time_syn").glob("*.json"))
    if frames < 2:
        # the launch ends cleanly when a node refuses its parameters: the log says which
        raise StudyError(f"recording {clip} wrote {frames} frame(s) to {new[0]} (log: {log_path})")
    return new[0]


def score_row(clip: StudyClip, folder: pathlib.Path, root: pathlib.Path) -> Dict:
    """The clip's ground-truth scores, written beside it; the row of scores.csv."""
    profile = operator_profile(clip.profile, clip.operator_seed)
    grs = score_lib.grs_scores(profile, clip.noise_seed)
    record = {"source": "simulated operator profile + rater noise (surgsync.skill.scores)",
              "profile": profile._asdict(), "noise_seed": clip.noise_seed,
              "noise_sd": score_lib.RATER_NOISE_SD, "scores": grs,
              "study_clip": dataclasses.asdict(clip)}
    score_lib.write_clip_scores(folder, record)
    return dict(grs, clip=str(folder.relative_to(root)), user_id=clip.user_id,
                skill_level=SKILL_LEVEL_NAMES[clip.profile], task=clip.task)


def record_study(root, clips: Sequence[StudyClip], base_config: pathlib.Path, duration_s: float,
                 width: int = 192, height: int = 144, rate_hz: float = 30.0,
                 timeout_s: Optional[float] = None, progress=print) -> pathlib.Path:
    """Record every clip of the plan (skipping those already in scores.csv), write scores.csv."""
    root = pathlib.Path(root).resolve()
    work = root / "study_config"
    work.mkdir(parents=True, exist_ok=True)
    csv_path = root / "scores.csv"
    rows = score_lib.read_scores_csv(csv_path) if csv_path.exists() else []
    done = {r.get("clip_tag") for r in rows}
    base = yaml.safe_load(pathlib.Path(base_config).read_text())
    for number, clip in enumerate(clips, start=1):
        tag = f"{clip.user_id}_{clip.task}_{clip.trajectory_seed}"
        if tag in done:
            continue
        config_path = work / f"{tag}.yaml"
        config_path.write_text(yaml.safe_dump(sim_config(base, clip, width, height, rate_hz)))
        started = time.monotonic()
        folder = record_clip(clip, root, config_path, duration_s, work / f"{tag}.log",
                             timeout_s or duration_s + 90.0)
        row = dict(score_row(clip, folder, root), clip_tag=tag)
        rows.append(row)
        score_lib.write_scores_csv(csv_path, rows)  # after each clip: an interrupted study resumes
        progress(f"[{number}/{len(clips)}] {folder.relative_to(root)}: {clip.user_id} "
                 f"{clip.profile} {clip.task} GRS {row['grs_total']} "
                 f"({time.monotonic() - started:.1f} s)")
    return csv_path


def main(argv=None) -> int:
    import argparse
    import sys
    parser = argparse.ArgumentParser(
        prog="record_skill_study.py",
        description="Record a simulated skill study (users x profiles x tasks) into a data root: "
                    "one online clip each, its skill_scores.json, and <data_root>/scores.csv.")
    parser.add_argument("data_root")
    parser.add_argument("--users-per-level", type=int, default=4,
                        help="simulated users of each level novice, intermediate, expert (4)")
    parser.add_argument("--tasks", default="suturing,knot_tying",
                        help=f"comma-separated, of {', '.join(TASKS)} (suturing,knot_tying)")
    parser.add_argument("--trials", type=int, default=1, help="clips per user and task (1)")
    parser.add_argument("--duration-s", type=float, default=15.0, help="recording length (15)")
    parser.add_argument("--width", type=int, default=192, help="image width (192; camera_sim: >= 176)")
    parser.add_argument("--height", type=int, default=144)
    parser.add_argument("--rate-hz", type=float, default=30.0, help="endoscope frame rate (30)")
    parser.add_argument("--seed", type=int, default=1, help="study seed: users' skills, motions, "
                        "rater noise (1)")
    parser.add_argument("--sim-config", default=None,
                        help="base simulator parameters (default: the package's config/sim.yaml)")
    parser.add_argument("--max-clips", type=int, default=0,
                        help="record at most this many new clips this run (0: all); rerun to go on")
    args = parser.parse_args(argv)
    base = pathlib.Path(args.sim_config) if args.sim_config else \
        pathlib.Path(__file__).resolve().parents[3] / "config" / "sim.yaml"
    try:
        if not base.is_file():
            raise StudyError(f"{base}: no such simulator parameter file (pass --sim-config)")
        clips = plan_study(args.users_per_level, [t for t in args.tasks.split(",") if t],
                           args.trials, args.seed)
        if args.max_clips > 0:
            csv_path = pathlib.Path(args.data_root) / "scores.csv"
            done = {r.get("clip_tag") for r in score_lib.read_scores_csv(csv_path)} \
                if csv_path.exists() else set()
            clips = [c for c in clips if f"{c.user_id}_{c.task}_{c.trajectory_seed}" not in done]
            clips = clips[:args.max_clips]
        csv_path = record_study(args.data_root, clips, base, args.duration_s, args.width,
                                args.height, args.rate_hz)
    except (StudyError, score_lib.ScoreError, OSError) as err:
        print(f"record_skill_study: {err}", file=sys.stderr)
        return 1
    print(f"scores: {csv_path}")
    return 0
