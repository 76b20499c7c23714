"""surgsync.matching: closest / k-closest / held / interpolation on synthetic stamps."""
import math

import numpy as np
import pytest

from surgsync import matching


def test_closest_index_picks_nearest_and_earlier_on_tie():
    # stamps:   10 ... 20 ... 30
    # queries:  9 -> 10, 14 -> 10, 15 -> 10 (tie), 16 -> 20, 31 -> 30
    stamps = np.array([10, 20, 30], dtype=np.int64)
    assert [matching.closest_index(stamps, t) for t in (9, 14, 15, 16, 31)] == [0, 0, 0, 1, 2]
    np.testing.assert_array_equal(matching.closest_indices(stamps, np.array([9, 14, 15, 16, 31])),
                                  [0, 0, 0, 1, 2])


def test_closest_indices_single_sample():
    np.testing.assert_array_equal(matching.closest_indices(np.array([5]), np.array([1, 5, 9])), [0, 0, 0])


def test_closest_of_empty_stream_raises():
    with pytest.raises(ValueError, match="no samples"):
        matching.closest_index(np.zeros(0, dtype=np.int64), 3)


def test_k_closest_sorted_by_distance():
    stamps = np.array([0, 10, 20, 30, 40, 50], dtype=np.int64)
    np.testing.assert_array_equal(matching.k_closest_indices(stamps, 22, 3), [2, 3, 1])
    np.testing.assert_array_equal(matching.k_closest_indices(stamps, -5, 2), [0, 1])
    np.testing.assert_array_equal(matching.k_closest_indices(stamps, 100, 10), [5, 4, 3, 2, 1, 0])
    with pytest.raises(ValueError, match="at least 1"):
        matching.k_closest_indices(stamps, 0, 0)


def test_held_index_takes_latest_at_or_before():
    # events:  on@10  off@20
    # query:   5 -> none, 10 -> on, 19 -> on, 20 -> off
    stamps = np.array([10, 20], dtype=np.int64)
    assert [matching.held_index(stamps, t) for t in (5, 10, 19, 20, 99)] == [None, 0, 0, 1, 1]


def test_bracket_and_no_extrapolation():
    stamps = np.array([10, 20, 30], dtype=np.int64)
    assert matching.bracket(stamps, 20) == (1, 1)
    assert matching.bracket(stamps, 25) == (1, 2)
    assert matching.bracket(stamps, 9) is None
    assert matching.bracket(stamps, 31) is None


def test_linear_interpolation_of_a_line_is_exact():
    stamps = np.array([0, 1_000_000, 3_000_000], dtype=np.int64)
    values = np.stack([2.0 * stamps / 1e6 + 1.0, -stamps / 1e6], axis=1)
    result = matching.interpolate_columns(stamps, values, 2_000_000)
    np.testing.assert_allclose(result.value, [5.0, -2.0])
    assert (result.i0, result.i1) == (1, 2)
    assert result.weight == pytest.approx(0.5)


def test_interpolation_with_duplicate_stamps():
    stamps = np.array([0, 10, 10, 20], dtype=np.int64)
    values = np.array([[0.0], [1.0], [1.0], [2.0]])
    assert matching.interpolate_columns(stamps, values, 10).value[0] == 1.0
    assert matching.interpolate_columns(stamps, values, 15).value[0] == pytest.approx(1.5)


def _quat_z(angle):
    return np.array([0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)])


def test_slerp_interpolates_the_angle():
    q = matching.slerp(_quat_z(0.2), _quat_z(1.0), 0.25)
    np.testing.assert_allclose(q, _quat_z(0.4), atol=1e-12)


def test_slerp_takes_the_short_way_when_signs_differ():
    q = matching.slerp(_quat_z(0.2), -_quat_z(0.6), 0.5)
    assert abs(abs(np.dot(q, _quat_z(0.4))) - 1.0) < 1e-12


def test_slerp_nearly_equal_quaternions_stays_unit():
    q = matching.slerp(_quat_z(0.1), _quat_z(0.1 + 1e-7), 0.5)
    assert np.linalg.norm(q) == pytest.approx(1.0)
    np.testing.assert_allclose(q, _quat_z(0.1 + 5e-8), atol=1e-12)


def test_interpolate_pose_columns_uses_slerp_for_orientation():
    stamps = np.array([0, 100], dtype=np.int64)
    values = np.stack([np.concatenate([[0.0, 0.0, 0.0], _quat_z(0.0)]),
                       np.concatenate([[1.0, 2.0, 3.0], _quat_z(1.0)])])
    result = matching.interpolate_columns(stamps, values, 50, quaternion_columns=slice(3, 7))
    np.testing.assert_allclose(result.value[:3], [0.5, 1.0, 1.5])
    np.testing.assert_allclose(result.value[3:], _quat_z(0.5), atol=1e-12)


def test_uniform_timeline_has_no_rounding_drift():
    times = matching.uniform_timeline(0, 10_000_000_000, 30.0)
    assert len(times) == 301
    assert times[-1] == 10_000_000_000
    assert times[1] == 33_333_333
    assert len(matching.uniform_timeline(5, 4, 30.0)) == 0
    with pytest.raises(ValueError):
        matching.uniform_timeline(0, 1, 0.0)


def test_overlap():
    assert matching.overlap([(0, 10), (5, 20), (3, 8)]) == (5, 8)
    assert matching.overlap([(0, 4), (5, 20)]) is None


def test_median_period():
    assert matching.median_period_ns(np.array([0, 10, 20, 31])) == 10
    assert matching.median_period_ns(np.array([0])) is None


def test_nominal_period_ignores_lost_frames_and_jitter():
    period = 16_666_667
    stamps = np.round(np.arange(600) * period).astype(np.int64)
    keep = np.random.default_rng(3).random(600) < 0.1  # 90 % lost
    assert matching.median_period_ns(stamps[keep]) > 5 * period
    assert abs(matching.nominal_period_ns(stamps[keep]) - period) < 1000
    jittered = stamps + np.random.default_rng(4).integers(-500_000, 500_000, 600)
    assert abs(matching.nominal_period_ns(jittered) - period) < 200_000
    assert matching.nominal_period_ns(np.array([5])) is None
    assert matching.nominal_period_ns(np.array([5, 5])) is None
