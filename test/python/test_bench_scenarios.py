"""surgsync.bench.scenarios: the scenario table, its checks and the launch arguments it yields."""
import pathlib

import pytest

from surgsync.bench.errors import BenchConfigError
from surgsync.bench.scenarios import camera_of, is_image_topic, load_config, parse_config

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


def test_shipped_table_runs_the_paper_streams_in_each_mode_by_default():
    config = load_config(REPO / "bench" / "scenarios.yaml")
    assert [s.name for s in config.default().scenarios] == [
        "paper-nodelet-compressed", "paper-nodelet-raw", "paper-node-compressed", "paper-node-raw"]
    assert {s.name for s in config.scenarios} >= {"no-side", "720p", "stress"}
    quick = load_config(REPO / "bench" / "scenarios.yaml", quick=True)
    assert quick.duration_s < config.duration_s
    modes = {(s.nodelet, s.image_transport) for s in config.default().scenarios}
    assert modes == {(True, "compressed"), (True, "raw"), (False, "compressed"), (False, "raw")}
    for scenario in config.default().scenarios:
        assert scenario.targets and scenario.synced_subscriber and scenario.side_camera
        assert scenario.sim["width"] == 1920 and scenario.sim["height"] == 1080 and scenario.detached_match_fps == 10
        assert ("rosbag" in scenario.recorders) == (scenario.name == "paper-node-raw")
    stress = config.select(["stress"]).scenarios[0]
    assert stress.arms == ("PSM1", "PSM2", "PSM3", "ECM") and not stress.side_camera and not stress.nodelet
    assert float(stress.sim["jitter_ms"]) > 0 and float(stress.sim["burst_period_s"]) > 0
    assert [s.name for s in config.select(["all"]).scenarios] == [s.name for s in config.scenarios]


def test_launch_arguments_are_single_argv_elements_with_ros_booleans():
    scenario = parse_config(table()).scenarios[0]
    assert scenario.sim_launch_args() == ["arms:=PSM1 PSM2 ECM", "width:=1920", "enable_side:=true",
                                          "side_rate_hz:=30"]
    # nodelet is always said: the launch files default to true, a scenario without it is a node
    assert scenario.recorder_launch_args() == ["nodelet:=false", "arms:=PSM1 PSM2 ECM", "side_camera:=true"]
    assert scenario.recorders == ("online", "offline") and not scenario.nodelet
    assert scenario.image_transport == "raw"


def compressed_nodelet(**entry):
    scenario = {"name": "paper-nodelet", "sim": {"arms": "PSM1", "image_transport": "compressed",
                                                 "compressed_replay_frames": 30},
                "recorder": {"arms": "PSM1", "nodelet": True, "image_transport": "compressed"}}
    scenario.update(entry)
    return table(scenarios=[scenario])


def test_nodelet_and_compressed_scenarios_pass_both_to_the_launch_files():
    scenario = parse_config(compressed_nodelet(synced_subscriber=True, targets=True)).scenarios[0]
    assert scenario.nodelet and scenario.image_transport == "compressed"
    assert scenario.synced_subscriber and scenario.targets
    assert scenario.sim_launch_args() == ["arms:=PSM1", "image_transport:=compressed", "compressed_replay_frames:=30"]
    assert scenario.recorder_launch_args() == ["nodelet:=true", "arms:=PSM1", "image_transport:=compressed"]
    assert scenario.nominal_rate_hz("/endoscope/left/image_raw/compressed") == 60.0
    assert scenario.nominal_rate_hz("/side/image_raw/compressed") == 30.0


@pytest.mark.parametrize("topic, camera", [
    ("/endoscope/left/image_raw", "left"), ("/endoscope/right/image_raw/compressed", "right"),
    ("/side/image_raw", "side"), ("/side/image_raw/compressed", "side"), ("/PSM1/measured_js", None),
    ("/endoscope/left/camera_info", None)])
def test_camera_of_an_image_topic_under_either_transport(topic, camera):
    assert camera_of(topic) == camera
    assert is_image_topic(topic) == (camera is not None)


def test_default_set_and_selection_words():
    data = table(default_scenarios=["b"], scenarios=[{"name": "a", "recorder": {"arms": "ECM"}},
                                                     {"name": "b", "recorder": {"arms": "ECM"}}])
    config = parse_config(data)
    assert [s.name for s in config.default().scenarios] == ["b"]
    assert [s.name for s in config.select(["all"]).scenarios] == ["a", "b"]
    assert [s.name for s in config.select(["default", "a"]).scenarios] == ["a", "b"]
    del data["default_scenarios"]
    assert [s.name for s in parse_config(data).default().scenarios] == ["a", "b"]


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
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM", "nodelet": "yes"}}]}, "recorder.nodelet must be true or false"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM", "image_transport": "jpeg"}}]},
     "recorder.image_transport must be one of raw, compressed"),
    ({"scenarios": [{"name": "x", "sim": {"image_transport": "compressed"}, "recorder": {"arms": "ECM"}}]},
     "sim.image_transport (compressed) and recorder.image_transport (raw) differ"),
    ({"scenarios": [{"name": "x", "sim": {"compressed_replay_frames": 10}, "recorder": {"arms": "ECM"}}]},
     "compressed_replay_frames needs sim.image_transport compressed"),
    ({"scenarios": [{"name": "x", "sim": {"image_transport": "compressed", "compressed_replay_frames": -1},
                     "recorder": {"arms": "ECM", "image_transport": "compressed"}}]},
     "compressed_replay_frames must be an integer >= 0"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM", "nodelet": True}, "recorders": ["online", "rosbag"]}]},
     "rosbag records only node scenarios with raw cameras"),
    ({"scenarios": [{"name": "x", "sim": {"image_transport": "compressed"},
                     "recorder": {"arms": "ECM", "image_transport": "compressed"}, "recorders": ["rosbag"]}]},
     "rosbag records only node scenarios with raw cameras"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM"}, "recorders": ["online", "online"]}]},
     "recorders must be a non-empty list of distinct"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM"}, "recorders": []}]}, "recorders must be a non-empty list"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM"}, "synced_subscriber": 1}]},
     "synced_subscriber must be true or false"),
    ({"scenarios": [{"name": "x", "recorder": {"arms": "ECM"}, "nodelet": True}]}, "unknown key(s) nodelet"),
    ({"scenarios": [{"name": "all", "recorder": {"arms": "ECM"}}]}, "'all' and 'default' are --scenario words"),
    ({"default_scenarios": ["nope"]}, "default_scenarios must list scenarios of the table (paper)"),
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
