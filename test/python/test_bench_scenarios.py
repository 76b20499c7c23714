"""surgsync.bench.scenarios: the scenario table, its checks and the launch arguments it yields."""
import pathlib

import pytest

from surgsync.bench.errors import BenchConfigError
from surgsync.bench.scenarios import load_config, parse_config

REPO = pathlib.Path(__file__).resolve().parents[2]


def table(**overrides):
    data = {"durations_s": {"full": 20, "quick": 4}, "warmup_s": 1,
            "rosbag": {"buffsize_mb": 1024, "chunksize_kb": 4096, "tcpnodelay": True},
            "scenarios": [{"name": "paper", "description": "d",
                           "sim": {"arms": "PSM1 PSM2 ECM", "width": 1920, "enable_side": True, "side_rate_hz": 30},
                           "recorder": {"arms": "PSM1 PSM2 ECM", "side_camera": True},
                           "detached_match_fps": 10}]}
    data.update(overrides)
    return data


def test_shipped_table_has_the_four_scenarios_of_the_issue():
    config = load_config(REPO / "bench" / "scenarios.yaml")
    assert [s.name for s in config.scenarios] == ["paper", "no-side", "720p", "stress"]
    quick = load_config(REPO / "bench" / "scenarios.yaml", quick=True)
    assert quick.duration_s < config.duration_s
    stress = config.select(["stress"]).scenarios[0]
    assert stress.arms == ("PSM1", "PSM2", "PSM3", "ECM") and not stress.side_camera
    assert float(stress.sim["jitter_ms"]) > 0 and float(stress.sim["burst_period_s"]) > 0


def test_launch_arguments_are_single_argv_elements_with_ros_booleans():
    scenario = parse_config(table()).scenarios[0]
    assert scenario.sim_launch_args() == ["arms:=PSM1 PSM2 ECM", "width:=1920", "enable_side:=true",
                                          "side_rate_hz:=30"]
    assert scenario.recorder_launch_args() == ["arms:=PSM1 PSM2 ECM", "side_camera:=true"]


def test_nominal_rates_come_from_the_scenario_or_the_sim_defaults():
    scenario = parse_config(table()).scenarios[0]
    assert scenario.nominal_rate_hz("/side/image_raw") == 30.0
    assert scenario.nominal_rate_hz("/endoscope/left/image_raw") == 60.0  # config/sim.yaml default
    assert scenario.nominal_rate_hz("/PSM1/jaw/measured_js") == 1000.0
    assert scenario.nominal_rate_hz("/IO/IO1/PSM1_contact") is None
    assert scenario.nominal_rate_hz("/endoscope/left/camera_info") is None


def test_duration_override_and_rosbag_options():
    config = parse_config(table(), quick=True)
    assert config.duration_s == 4
    assert parse_config(table(), duration_s=7.5).duration_s == 7.5
    assert config.rosbag.record_options() == ["--buffsize=1024", "--chunksize=4096", "--tcpnodelay"]


@pytest.mark.parametrize("change, message", [
    ({"scenarios": []}, "non-empty 'scenarios'"),
    ({"durations_s": {"full": 20}}, "durations_s.quick is missing"),
    ({"durations_s": {"full": 20, "quick": -1}}, "durations_s.quick must be > 0"),
    ({"scenarios": [{"name": "x", "sim": {"fps": 3}, "recorder": {"arms": "PSM1"}}]}, "unknown key(s) fps"),
    ({"scenarios": [{"name": "x", "sim": {}}]}, "no arms"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM"}}, {"name": "x", "recorder": {"arms": "ECM"}}]},
     "unique"),
    ({"source_rate_tolerance": 1.5}, "source_rate_tolerance"),
])
def test_invalid_tables_are_refused_with_the_reason(change, message):
    with pytest.raises(BenchConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_config(table(**change), quick=True)


def test_unknown_scenario_selection_names_the_known_ones():
    with pytest.raises(BenchConfigError, match="unknown scenario.*nope.*choose from paper"):
        parse_config(table()).select(["nope"])


def test_unreadable_file_is_one_clear_error(tmp_path):
    with pytest.raises(BenchConfigError, match="cannot read"):
        load_config(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenarios: [\n")
    with pytest.raises(BenchConfigError, match="not valid YAML"):
        load_config(bad)
