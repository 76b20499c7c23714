"""surgsync.bench.stages: the per-stage CPU split and the budgets, from made-up measurements."""
import pytest

from surgsync.bench import stages
from surgsync.bench.stages import CodecCosts

PNG_BENCH_OUTPUT = """PNG encode, 1920x1080 BGR (frame.png), median of 7, one thread
fast (avx2)    2:    8.03 ms/frame   1.65 MB  ratio 3.76
fast (avx2)    1:    5.38 ms/frame   1.85 MB  ratio 3.37
fast (avx2)    0:    2.25 ms/frame   6.22 MB  ratio 1.00
libdeflate     1:   37.32 ms/frame   2.17 MB  ratio 2.87
opencv         1:  148.40 ms/frame   2.28 MB  ratio 2.73
"""
COSTS = CodecCosts({2: 8.0, 1: 5.0, 0: 2.0}, {2: 3.0, 1: 2.5, 0: 1.0}, jpeg_decode_ms=10.0, jpeg_encode_ms=7.0)


def test_png_encode_bench_output_gives_the_fast_encoder_per_effort():
    ms, ratio = stages.parse_png_encode_bench(PNG_BENCH_OUTPUT)
    assert ms == {2: 8.03, 1: 5.38, 0: 2.25}
    assert ratio == {2: 3.76, 1: 3.37, 0: 1.0}
    assert stages.parse_png_encode_bench("fast encode failed: no AVX2\n") == ({}, {})


def test_codec_costs_round_trip_through_json():
    assert CodecCosts.from_json(COSTS.to_json()) == COSTS


def test_online_split_charges_decode_and_encode_per_written_packet():
    figures = {"packets_written": 100, "png": {"packets_at_effort": {"2": 40, "0": 60}}}
    split = stages.online_stages(cpu_s=10.0, system_s=2.0, wall_s=10.0, figures=figures, frames_received=1500,
                                 cameras=3, compressed=True, costs=COSTS)
    assert split["stages_cpu_s"]["decode"] == pytest.approx(100 * 3 * 10.0 / 1000)
    assert split["stages_cpu_s"]["encode"] == pytest.approx((40 * 3 * 8.0 + 60 * 3 * 2.0) / 1000)
    assert split["stages_cpu_s"]["receive_match_write"] == pytest.approx(10.0 - 3.0 - 1.32)
    assert split["stages_ms_per_packet"]["decode"] == pytest.approx(30.0)
    assert split["cpu_ms_per_packet"] == pytest.approx(100.0) and split["cpu_ms_per_frame_received"] == pytest.approx(10 / 1.5)
    assert split["rest_cores"] == pytest.approx(0.568)
    raw = stages.online_stages(10.0, None, 10.0, figures, 1500, 3, compressed=False, costs=COSTS)
    assert raw["stages_cpu_s"]["decode"] == 0.0
    unknown_effort = stages.online_stages(10.0, None, 10.0, {"packets_written": 5, "png": {"packets_at_effort": {"3": 5}}},
                                          10, 3, False, COSTS)
    assert unknown_effort["stages_cpu_s"]["encode"] is None


def test_offline_split_charges_a_jpeg_encode_per_raw_frame_written():
    cameras = {"left": {"frames_received": 600, "frames_written": 590, "encode_ms_per_frame": 25.0},
               "side": {"frames_received": 300, "frames_written": 300, "encode_ms_per_frame": 12.0}}
    split = stages.offline_stages(cpu_s=9.0, system_s=1.0, wall_s=10.0, cameras_report=cameras, compressed=False,
                                  costs=COSTS)
    assert split["frames_received"] == 900 and split["frames_written"] == 890
    assert split["stages_cpu_s"]["encode"] == pytest.approx(890 * 7.0 / 1000)
    assert split["stages_ms_per_frame"]["receive_log_write"] == pytest.approx(1000 * (9.0 - 6.23) / 890)
    assert split["logger_encode_wall_ms_per_frame"] == 25.0  # the encoder thread's wall time, kept beside
    stored = stages.offline_stages(9.0, 1.0, 10.0, cameras, compressed=True, costs=COSTS)
    assert stored["stages_cpu_s"] == {"encode": 0.0, "receive_log_write": 9.0}


def test_detached_split_and_its_best_wall_ratio():
    split = stages.detached_stages(cpu_s=30.0, frames=200, cameras=3, costs=COSTS)
    assert split["images"] == 600
    assert split["stages_cpu_s"] == {"decode": pytest.approx(6.0), "encode": pytest.approx(4.8),
                                     "read_match_write": pytest.approx(19.2)}
    assert split["cpu_ms_per_frame"] == pytest.approx(150.0)
    budget = stages.detached_budget(1.5, cores=2, target=0.5)
    assert budget["best_wall_ratio"] == pytest.approx(0.75) and budget["cores_for_target"] == pytest.approx(3.0)
    assert stages.detached_budget(None, 2, 0.5) == {}


def test_online_budget_at_each_effort_trades_cpu_for_disk():
    budget = stages.online_budget(rest_cores=0.3, packets_hz=30.0, cameras=3, compressed=True, costs=COSTS,
                                  available_cores=1.5)
    assert budget["decode_cores"] == pytest.approx(0.9)
    assert budget["by_effort"][2]["cores"] == pytest.approx(0.3 + 0.9 + 0.72)
    assert budget["by_effort"][0]["cores"] == pytest.approx(0.3 + 0.9 + 0.18)
    assert budget["by_effort"][0]["disk_mb_per_s"] == pytest.approx(90 * 1920 * 1080 * 3 / 1e6)
    assert budget["by_effort"][2]["disk_mb_per_s"] == pytest.approx(90 * 1920 * 1080 * 3 / 3.0 / 1e6)
    # measured at 20 packets/s: the rest scaled to 30 is the upper end of the need
    scaled = stages.online_budget(0.3, 30.0, 3, True, COSTS, 1.5, achieved_hz=20.0)
    assert scaled["rest_cores_scaled"] == pytest.approx(0.45)
    assert scaled["by_effort"][0]["cores"] == pytest.approx(1.38)
    assert scaled["by_effort"][0]["cores_scaled"] == pytest.approx(1.53)


def test_offline_budget_scales_to_every_published_frame():
    budget = stages.offline_budget(rest_cores=0.2, received_fps=100.0, published_fps=150.0, compressed=False,
                                   costs=COSTS, available_cores=1.2, disk_mb_per_s=20.0, written_fps=50.0)
    assert budget["rest_cores"] == pytest.approx(0.3) and budget["encode_cores"] == pytest.approx(1.05)
    assert budget["cores"] == pytest.approx(1.35) and budget["disk_mb_per_s"] == pytest.approx(60.0)
    compressed = stages.offline_budget(0.2, 150.0, 150.0, True, COSTS, 1.2)
    assert compressed["encode_cores"] == 0.0 and compressed["disk_mb_per_s"] is None


def test_the_online_writers_own_jpeg_decode_is_parsed_and_used_for_the_online_stages():
    text = ("fast (avx2)    2:    9.41 ms/frame   1.97 MB  ratio 3.15\n"
            "jpeg decode accurate:    6.52 ms/frame  (the online writer's, q90 JPEG of 0.29 MB)\n"
            "jpeg decode fast    :    5.31 ms/frame  (the online writer's, q90 JPEG of 0.29 MB)\n")
    assert stages.parse_writer_jpeg_decode(text) == 6.52
    assert stages.parse_writer_jpeg_decode("fast (avx2) 2: 9.41 ms/frame 1.97 MB ratio 3.15") is None
    costs = CodecCosts({1: 5.0}, {1: 2.5}, jpeg_decode_ms=10.0, jpeg_encode_ms=7.0, writer_jpeg_decode_ms=6.5)
    assert costs.online_decode_ms == 6.5
    assert CodecCosts.from_json(costs.to_json()) == costs
    assert CodecCosts({1: 5.0}, {1: 2.5}, 10.0, 7.0).online_decode_ms == 10.0  # older results: cv2's
