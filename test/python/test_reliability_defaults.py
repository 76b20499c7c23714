"""Safety of the defaults: where a ROS master listens.

ROS 1 has no authentication: anyone who can reach the master's port can publish commands, kill
nodes or read every topic. roscore (and every node's XML-RPC/TCPROS servers) bind to all interfaces
unless ROS_IP or ROS_HOSTNAME is a loopback address. The first two tests measure that on a real
roscore (the listening sockets in /proc/net/tcp); the last checks that each script of this
repository that starts a master sets one of them.
"""
import os
import pathlib
import re
import shutil
import subprocess
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
PORT = 12041


def listening_addresses(port):
    """Local IPv4 addresses with a socket in LISTEN state on `port` (from /proc/net/tcp)."""
    found = set()
    for line in pathlib.Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address_hex, port_hex = local.split(":")
        if state == "0A" and int(port_hex, 16) == port:
            octets = bytes.fromhex(address_hex)[::-1]
            found.add(".".join(str(b) for b in octets))
    return found


def roscore_listening_on(env_overrides, tmp_path):
    if shutil.which("roscore") is None:
        pytest.skip("roscore is not installed")
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_IP", "ROS_HOSTNAME")}
    env.update(env_overrides, ROS_MASTER_URI=f"http://localhost:{PORT}", ROS_LOG_DIR=str(tmp_path))
    process = subprocess.Popen(["roscore", "-p", str(PORT)], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            addresses = listening_addresses(PORT)
            if addresses:
                return addresses
            time.sleep(0.2)
        raise AssertionError(f"roscore did not listen on port {PORT} within 30 s")
    finally:
        process.terminate()
        process.wait(timeout=30)


def test_master_binds_to_loopback_when_ros_ip_is_loopback(tmp_path):
    assert roscore_listening_on({"ROS_IP": "127.0.0.1"}, tmp_path) == {"127.0.0.1"}


def test_master_binds_to_every_interface_without_ros_ip(tmp_path):
    """The reason the scripts must set ROS_IP: the default listens on every network."""
    assert roscore_listening_on({}, tmp_path) == {"0.0.0.0"}


LOOPBACK_SETTING = re.compile(r"ROS_IP[\"']?\s*[=:,]\s*[\"']?127\.0\.0\.1|ROS_HOSTNAME[\"']?\s*[=:,]\s*[\"']?localhost")
MASTER_STARTERS = [
    pytest.param("scripts/demo.sh", id="demo"),
    pytest.param("scripts/run_tests.sh", id="make_test"),  # rostest's masters
    pytest.param("src/surgsync/bench/runner.py", id="make_bench"),
    pytest.param("bench/offline_logger_bench.sh", id="offline_logger_bench"),
    pytest.param("bench/gst_camera_bench.py", id="gst_camera_bench"),
]


@pytest.mark.parametrize("script", MASTER_STARTERS)
def test_scripts_that_start_a_master_bind_it_to_loopback(script):
    assert LOOPBACK_SETTING.search((REPO / script).read_text()), f"{script} does not set a loopback ROS_IP"
