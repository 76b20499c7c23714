"""surgsync.live.EchoStats: what synced_echo.py prints, without a master."""
import math

from surgsync.live import EchoStats, StreamOffsets


def test_rate_missed_packets_and_offsets():
    stats = EchoStats()
    for i, index in enumerate([0, 1, 2, 5, 6]):  # 3 and 4 missed
        stats.add(index, ["right", "PSM1/measured_js"], [0.5, -1.0 - i], receive_s=10.0 + 0.1 * i)
    line = stats.period_summary(now_s=10.5)
    assert stats.received == 5 and stats.missed == 2
    assert line.startswith("10.0 packets/s, 2 missed (total 5 received, 2 missed)")
    assert "PSM1/measured_js 3.00/5.00 ms" in line  # mean |offset| 3, max 5: listed first
    assert "right 0.50/0.50 ms" in line


def test_a_new_period_starts_after_each_summary_and_reordered_packets_are_not_missed():
    stats = EchoStats()
    stats.add(0, [], [], 1.0)
    stats.add(2, [], [], 1.1)
    stats.add(1, [], [], 1.2)  # late: not a gap, and it does not rewind the index
    stats.period_summary(2.0)
    stats.add(3, ["left"], [0.0], 2.5)
    line = stats.period_summary(3.0)
    assert line.startswith("1.0 packets/s, 0 missed (total 4 received, 1 missed)")
    assert "left 0.00/0.00 ms" in line


def test_a_stream_without_samples_has_no_mean():
    assert math.isnan(StreamOffsets().mean_abs_ms)
