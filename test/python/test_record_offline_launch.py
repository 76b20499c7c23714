"""launch/record_offline.launch: every argument reaches its raw_logger parameter (roslaunch
--dump-params needs no master); sim:=true adds the simulator and the contact bridge."""
import os
import pathlib
import shutil
import subprocess

import pytest
import yaml

from conftest import NO_WORKSPACE_ENV

LAUNCH = pathlib.Path(__file__).resolve().parents[2] / "launch" / "record_offline.launch"


def _roslaunch(*args):
    if shutil.which("roslaunch") is None or subprocess.run(["rospack", "find", "surgsync"],
                                                           capture_output=True).returncode != 0:
        message = "surgsync is not on ROS_PACKAGE_PATH: source the workspace (make test does)"
        if os.environ.get(NO_WORKSPACE_ENV):
            pytest.skip(f"{message}; skipped because {NO_WORKSPACE_ENV} is set")
        pytest.fail(f"{message}, or set {NO_WORKSPACE_ENV}=1 where the workspace is not built on purpose")
    result = subprocess.run(["roslaunch", *args, str(LAUNCH)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout


def _params(*launch_args):
    return yaml.safe_load(_roslaunch("--dump-params", *launch_args))


def test_defaults_come_from_the_yaml_files():
    params = _params()
    assert params["/raw_logger/codec"] == "mjpeg"
    assert params["/raw_logger/flush_period_ms"] == 100
    assert params["/raw_logger/arms"] == ["PSM1", "PSM2", "ECM"]


def test_every_argument_sets_its_parameter():
    params = _params("arms:=PSM1 ECM", "camera_ns:=/rig", "mono:=true", "side_camera:=true", "data_root:=/data",
                     "duration_s:=7", "user_id:=4", "skill_level:=Expert", "case_type:=Ex-vivo", "task:=suturing",
                     "codec:=ffv1")
    expected = {"arms": "PSM1 ECM", "camera_ns": "/rig", "mono": True, "side_camera": True, "data_root": "/data",
                "duration_s": 7.0, "user_id": "4", "skill_level": "Expert", "case_type": "Ex-vivo",
                "task": "suturing", "codec": "ffv1"}
    for name, value in expected.items():
        assert params[f"/raw_logger/{name}"] == value, name


def test_the_old_duration_argument_still_sets_duration_s():
    assert _params("duration:=7")["/raw_logger/duration_s"] == 7.0
    assert _params("duration:=7", "duration_s:=3")["/raw_logger/duration_s"] == 3.0
    assert "/raw_logger/duration" not in _params("duration:=7")


def test_image_transport_reaches_the_logger_and_the_simulator():
    assert _params()["/raw_logger/image_transport"] == "raw"
    params = _params("sim:=true", "image_transport:=compressed")
    assert params["/raw_logger/image_transport"] == "compressed"
    assert params["/camera_sim/image_transport"] == "compressed"
    assert params["/camera_sim/compressed_replay_frames"] == 60  # config/sim.yaml


def test_nodelets_are_the_default_and_nodelet_false_gives_a_node():
    assert sorted(_roslaunch("--nodes").split()) == ["/raw_logger", "/surgsync_manager"]
    assert _roslaunch("--args", "/raw_logger").split()[1:4] == ["load", "surgsync/RawLoggerNodelet", "surgsync_manager"]
    assert _roslaunch("--nodes", "nodelet:=false").split() == ["/raw_logger"]


def test_sim_adds_the_simulator_and_contact_bridge():
    assert _roslaunch("--nodes", "nodelet:=false").split() == ["/raw_logger"]
    assert sorted(_roslaunch("--nodes", "sim:=true", "nodelet:=false").split()) == ["/camera_sim", "/contact_bridge", "/dvrk_sim",
                                                                   "/raw_logger"]


def test_nodelet_loads_the_logger_and_camera_sim_into_one_manager():
    assert sorted(_roslaunch("--nodes", "sim:=true", "nodelet:=true").split()) == [
        "/camera_sim", "/contact_bridge", "/dvrk_sim", "/raw_logger", "/surgsync_manager"]
    assert _roslaunch("--args", "/raw_logger", "nodelet:=true").split()[1:4] == [
        "load", "surgsync/RawLoggerNodelet", "surgsync_manager"]
    assert _roslaunch("--args", "/camera_sim", "sim:=true", "nodelet:=true").split()[1:4] == [
        "load", "surgsync/CameraSimNodelet", "surgsync_manager"]
    # loaded into a manager started elsewhere: none of its own
    assert _roslaunch("--nodes", "nodelet:=true", "start_manager:=false").split() == ["/raw_logger"]
