"""surgsync.units: the one place where nanoseconds become milliseconds or seconds and back."""
import numpy as np

from surgsync import units


def test_scalars_convert_to_floats_and_back_to_whole_nanoseconds():
    assert units.ns_to_ms(1_500_000) == 1.5 and isinstance(units.ns_to_ms(1_500_000), float)
    assert units.ns_to_s(np.int64(2_500_000_000)) == 2.5
    assert units.ms_to_ns(0.0000006) == 1 and units.ms_to_ns(-2.25) == -2_250_000
    assert units.s_to_ns(1.0000000004) == 1_000_000_000 and isinstance(units.s_to_ns(1.5), int)


def test_arrays_convert_elementwise_as_float64():
    out = units.ns_to_ms(np.array([0, 1_000_000, -3_000_000], dtype=np.int64))
    assert out.dtype == np.float64 and out.tolist() == [0.0, 1.0, -3.0]
    assert units.ns_to_s([1_000_000_000, 500_000_000]).tolist() == [1.0, 0.5]


def test_round_trips():
    assert units.ms_to_ns(units.ns_to_ms(1_234_567)) == 1_234_567  # durations: exact
    # An epoch stamp (2026) in float seconds keeps ~0.2 us, not every ns: stamps stay int64 ns.
    stamp_ns = 1_797_460_528_520_279_700
    assert abs(units.s_to_ns(units.ns_to_s(stamp_ns)) - stamp_ns) <= 256
