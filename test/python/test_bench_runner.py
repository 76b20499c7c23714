"""surgsync.bench.runner and session: the pure parts of running a scenario (no master, no nodes)."""
import os

import pytest

from surgsync.bench.procstat import CLOCK_TICKS_PER_S, ProcStat, TreeUsage
from surgsync.bench.runner import (ProcessRun, _with_manager_share, camera_base, foreign_cpu_s, foreign_cpu_ticks,
                                   node_pythonpath)
from surgsync.bench.session import _available_cores


def test_nodes_get_no_source_tree_in_front_of_the_workspace(tmp_path):
    src = tmp_path / "repo" / "src"
    src.mkdir(parents=True)
    path = os.pathsep.join([str(src), "/ws/devel/lib/python3/dist-packages", "", str(src) + "/"])
    assert node_pythonpath(path, src) == "/ws/devel/lib/python3/dist-packages"


@pytest.mark.parametrize("topic, base", [("/endoscope/left/image_raw", "/endoscope/left"),
                                         ("/side/image_raw/compressed", "/side")])
def test_camera_base_of_either_transport(topic, base):
    assert camera_base(topic) == base


def test_the_recorder_in_a_manager_is_the_manager_less_camera_sims_warm_up_rate(tmp_path):
    """Warm-up: the manager used 0.2 CPU-s in 2 s (camera_sim alone: 0.1 core). Recording: 20 s of
    wall, the manager's CPU went from 1.0 to 31.0 s: 30 CPU-s, 2 of them camera_sim's."""
    usage = TreeUsage()
    usage.update(ProcStat(50, "nodelet", 1, int(31.0 * CLOCK_TICKS_PER_S), int(9.0 * CLOCK_TICKS_PER_S)), 900_000_000)
    client = ProcessRun("online", 0, 20.0, 0.5, 20_000_000, {60: "nodelet"}, tmp_path / "log", 0, system_cpu_s=0.1)
    context = {}
    run = _with_manager_share(client, usage, 50, (10.0, 0.8), (12.0, 1.0), 3.0, context)
    assert context["manager"]["camera_sim_cpu_s_per_s"] == pytest.approx(0.1)
    assert context["manager"]["cpu_s_during_recording"] == pytest.approx(30.0)
    assert run.cpu_s == pytest.approx(0.5 + 30.0 - 2.0)
    assert run.system_cpu_s == pytest.approx(0.1 + 6.0)
    assert run.peak_rss_bytes == 900_000_000 and run.processes[50] == "nodelet manager"


def test_cores_left_to_the_recorder_take_off_what_ran_beside_it():
    usage = {"wall_s": 20.0, "cpu_s": 20.0,
             "beside": {"sim": {"cores": 0.2}, "subscriber": {"cores": 0.1}, "manager": {"camera_sim_cpu_s_per_s": 0.05},
                        "other_processes_cores": 0.55}}
    assert _available_cores(usage, 2) == pytest.approx(2 - 0.35 - 0.55)
    assert _available_cores({"wall_s": 20.0, "beside": {"sim": {"cores": 0.2}}}, 2) == pytest.approx(1.8)
    assert _available_cores({"wall_s": 0}, 2) is None


def test_other_processes_are_everything_outside_the_benchmarks_tree():
    table = {1: ProcStat(1, "init", 0, 500), 10: ProcStat(10, "python3", 1, 100), 11: ProcStat(11, "roscore", 10, 50),
             20: ProcStat(20, "pytest", 1, 300), 21: ProcStat(21, "kworker/0:1", 2, 40)}
    before = foreign_cpu_ticks(10, table)
    assert set(before) == {1, 20, 21}
    table[20] = ProcStat(20, "pytest", 1, 300 + 2 * CLOCK_TICKS_PER_S)   # 2 s more
    table[30] = ProcStat(30, "cc1plus", 1, 3 * CLOCK_TICKS_PER_S)         # started in between: all of it
    table[21] = ProcStat(21, "other", 2, 10)                             # pid reused: not counted
    table[12] = ProcStat(12, "recorder", 11, 900)                        # ours
    assert foreign_cpu_s(before, foreign_cpu_ticks(10, table)) == pytest.approx(5.0)
