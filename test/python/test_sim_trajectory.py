"""Ground-truth trajectories: bit-exact against the C++ library, smooth, derivative-consistent."""
import subprocess

import numpy as np
import pytest

from conftest import workspace_binary
from surgsync.sim.trajectory import (ARMS, DEFAULT_SEED, TRAJECTORY_PERIOD_NS, UnknownArmError,
                                     arm_state)

EPOCH_NS = 1_796_000_000_000_000_000
MS = 1_000_000


def _dump_tool():
    """The C++ reference printer of the workspace under test (conftest.workspace_binary: fails when
    it is not built)."""
    return workspace_binary("sim_trajectory_dump")


def _flatten(state):
    return (list(state.position) + list(state.velocity) + list(state.effort)
            + list(state.position_m) + list(state.orientation_xyzw) + list(state.linear_mps)
            + list(state.angular_radps)
            + [state.jaw_position_rad, state.jaw_velocity_radps, state.jaw_effort])


@pytest.mark.parametrize("seed", [DEFAULT_SEED, 1, 2**63 + 5])
def test_python_mirror_equals_cpp_bit_for_bit(seed):
    times = [0, 1, -7 * MS, EPOCH_NS, EPOCH_NS + 123_456_789, EPOCH_NS + 599_999 * MS,
             2**62 + 17]
    out = subprocess.run([str(_dump_tool()), str(seed)] + [str(t) for t in times],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    assert len(out) == len(ARMS) * len(times)
    for line in out:
        fields = line.split()
        arm, t_ns = fields[0], int(fields[1])
        cpp = [float(v) for v in fields[2:]]
        python = _flatten(arm_state(arm, t_ns, seed))
        assert python == cpp, f"{arm} at {t_ns}: first difference at field " \
            f"{next(i for i, (a, b) in enumerate(zip(python, cpp)) if a != b)}"


def test_periodic_and_deterministic():
    a = arm_state("PSM2", EPOCH_NS + 5 * MS)
    assert a == arm_state("PSM2", EPOCH_NS + 5 * MS + TRAJECTORY_PERIOD_NS)
    assert a != arm_state("PSM2", EPOCH_NS + 5 * MS, seed=DEFAULT_SEED + 1)


@pytest.mark.parametrize("arm", ARMS)
def test_velocity_and_twist_are_the_derivatives(arm):
    h = MS // 10
    dt = 2e-9 * h
    for i in range(30):
        t = EPOCH_NS + i * 277 * MS
        s, before, after = arm_state(arm, t), arm_state(arm, t - h), arm_state(arm, t + h)
        joints = (np.array(after.position) - np.array(before.position)) / dt
        np.testing.assert_allclose(joints, s.velocity, atol=1e-6, rtol=1e-5)
        linear = (np.array(after.position_m) - np.array(before.position_m)) / dt
        np.testing.assert_allclose(linear, s.linear_mps, atol=1e-7)


def test_smooth_between_samples():
    """Consecutive 1 kHz samples differ by little: no jumps anywhere in a minute."""
    positions = np.array([arm_state("PSM1", EPOCH_NS + k * MS).position_m
                          for k in range(0, 60_000, 7)])
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert steps.max() < 7 * 0.5e-3  # below 0.5 m/s
    assert steps.max() > 7 * 0.01e-3  # and it moves


def test_unknown_arm_is_a_clear_error():
    with pytest.raises(UnknownArmError, match="PSM4"):
        arm_state("PSM4", 0)
