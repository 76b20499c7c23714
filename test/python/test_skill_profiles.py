"""Operator profiles of the simulator: the Python mirror equals the C++ bit for bit, the motion
stays derivative-consistent, the profiles differ the way their parameters say, and the scores
derived from them rank the levels."""
import subprocess

import numpy as np
import pytest

from conftest import workspace_binary
from surgsync.sim.trajectory import (ARMS, DEFAULT_SEED, UnknownProfileError, arm_state,
                                     operator_profile)
from surgsync.skill.scores import GRS_ITEMS, ScoreError, grs_scores

EPOCH_NS = 1_796_000_000_000_000_000
MS = 1_000_000


def _flatten(state):
    return (list(state.position) + list(state.velocity) + list(state.effort)
            + list(state.position_m) + list(state.orientation_xyzw) + list(state.linear_mps)
            + list(state.angular_radps)
            + [state.jaw_position_rad, state.jaw_velocity_radps, state.jaw_effort])


@pytest.mark.parametrize("name,operator_seed", [("novice", 1001), ("intermediate", 7),
                                                ("expert", 2**40 + 3)])
def test_profile_mirror_equals_cpp_bit_for_bit(name, operator_seed):
    # inside and after a pause window, negative time, far future
    times = [0, -7 * MS, EPOCH_NS + 123_456_789, 2**62 + 17]
    # every 37 ms over one 6 s pause period: ramps, hold and free motion of any profile
    times += [EPOCH_NS + k * 37 * MS + 11 for k in range(163)]
    out = subprocess.run([str(workspace_binary("sim_trajectory_dump")), str(DEFAULT_SEED), name,
                          str(operator_seed)] + [str(t) for t in times],
                         check=True, capture_output=True, text=True).stdout.splitlines()
    profile = operator_profile(name, operator_seed)
    assert len(out) == len(ARMS) * len(times)
    for line in out:
        fields = line.split()
        python = _flatten(arm_state(fields[0], int(fields[1]), DEFAULT_SEED, profile))
        assert python == [float(v) for v in fields[2:]], line[:40]


def test_none_profile_is_the_reference_motion():
    t = EPOCH_NS + 5 * MS
    assert arm_state("PSM1", t, profile=operator_profile("none", 9)) == arm_state("PSM1", t)
    # the ECM is never moved by the operator profile
    assert arm_state("ECM", t, profile=operator_profile("novice", 9)) == arm_state("ECM", t)


@pytest.mark.parametrize("name", ["novice", "expert"])
def test_profile_velocity_is_the_derivative(name):
    profile = operator_profile(name, 5)
    h = MS // 10
    for i in range(40):  # 40 times over 12 s: through pause windows and out of them
        t = EPOCH_NS + i * 301 * MS
        s = arm_state("PSM1", t, profile=profile)
        before = arm_state("PSM1", t - h, profile=profile)
        after = arm_state("PSM1", t + h, profile=profile)
        joints = (np.array(after.position) - np.array(before.position)) / (2e-9 * h)
        np.testing.assert_allclose(joints, s.velocity, atol=2e-5, rtol=1e-4)
        jaw = (after.jaw_position_rad - before.jaw_position_rad) / (2e-9 * h)
        assert jaw == pytest.approx(s.jaw_velocity_radps, abs=2e-5, rel=1e-4)


def _motion(profile, seconds=24):
    ts = [EPOCH_NS + k * 10 * MS for k in range(seconds * 100)]
    states = [arm_state("PSM2", t, seed=11, profile=profile) for t in ts]
    yaw = np.array([s.position[0] for s in states])
    speed = np.linalg.norm(np.array([s.linear_mps for s in states]), axis=1)
    jaw = np.array([s.jaw_position_rad for s in states])
    # tremor: the yaw joint's amplitude in the 8-10 Hz band (the reference motion is below 1 Hz)
    spectrum = np.abs(np.fft.rfft(yaw - yaw.mean())) * 2 / len(yaw)
    hz = np.fft.rfftfreq(len(yaw), 0.01)
    return float(spectrum[(hz > 8) & (hz < 10)].max()), speed, jaw


def test_novice_trembles_pauses_and_grasps_more():
    novice, expert = operator_profile("novice", 3), operator_profile("expert", 3)
    assert 0.08 <= novice.skill <= 0.32 and 0.68 <= expert.skill <= 0.92
    assert novice.path_scale > expert.path_scale and novice.tremor_rad > expert.tremor_rad
    assert novice.pause_ns > expert.pause_ns and novice.jaw_permille > expert.jaw_permille
    tremor_n, speed_n, jaw_n = _motion(novice)
    tremor_e, speed_e, jaw_e = _motion(expert)
    assert tremor_n > 2 * tremor_e
    # near-still moments: the pauses (the tremor keeps a little motion even then)
    assert np.mean(speed_n < 0.01) > np.mean(speed_e < 0.01)
    assert np.abs(np.diff(jaw_n)).sum() > np.abs(np.diff(jaw_e)).sum()


def test_unknown_profile_is_a_clear_error():
    with pytest.raises(UnknownProfileError, match="wizard"):
        operator_profile("wizard", 1)
    with pytest.raises(ScoreError):
        grs_scores(operator_profile("none"), 1)


def test_scores_rank_the_levels_and_stay_in_range():
    totals = {}
    for name in ("novice", "intermediate", "expert"):
        runs = [grs_scores(operator_profile(name, s), noise_seed=s) for s in range(30)]
        for scores in runs:
            assert all(1 <= scores[i] <= 5 for i in GRS_ITEMS)
            assert scores["grs_total"] == sum(scores[i] for i in GRS_ITEMS)
        totals[name] = np.mean([r["grs_total"] for r in runs])
    assert totals["novice"] + 4 < totals["intermediate"] < totals["expert"] - 4
    # reproducible: the noise is seeded by the clip
    assert grs_scores(operator_profile("expert", 4), 9) == grs_scores(operator_profile("expert", 4), 9)
