"""C++ RawKinematicsWriter -> Python surgsync.rawlog.reader: the gtest writes, this test reads.

Runs the built gtest binary (test_raw_logger_lib) with SURGSYNC_KINLOG_OUT pointing here; the
binary exists whenever the workspace is built (make test builds it before pytest runs). Without it
the test fails (conftest.workspace_binary), unless SURGSYNC_NO_WORKSPACE is set.
"""
import os
import subprocess

import numpy as np

from conftest import workspace_binary
from surgsync.rawlog import reader as rawlog


def test_python_reads_what_cpp_wrote(tmp_path):
    binary = workspace_binary("test_raw_logger_lib")
    env = dict(os.environ, SURGSYNC_KINLOG_OUT=str(tmp_path))
    subprocess.run([str(binary), "--gtest_filter=RawKinematicsWriter.WritesFileForPythonReader"],
                   check=True, env=env, capture_output=True, timeout=60)
    log = rawlog.read_kin_log(tmp_path / "cpp_joint_state.bin")
    assert log.topic == "/PSM2/measured_js"
    assert log.message_type is rawlog.KinMessageType.JOINT_STATE
    assert log.group_counts == (6, 6, 6)
    assert len(log) == 100 and log.truncated_bytes == 0
    i = np.arange(100)
    np.testing.assert_array_equal(log.stamps_ns, 1_700_000_000_000_000_000 + i * 1_000_000)
    np.testing.assert_array_equal(log.receive_ns, 1_700_000_000_000_500_000 + i * 1_000_000)
    expected = i[:, None] * 0.001 + np.arange(18)[None, :] * 0.1
    np.testing.assert_array_equal(log.values, expected)
    np.testing.assert_array_equal(log.group("effort"), expected[:, 12:])
