"""Stage flow: DIS of a known shift, the magnitude-aware filter, HSV coding, the RAFT backend's errors."""
import importlib.util

import numpy as np
import pytest

import clip_factory as factory
from surgsync.process import flow, pipeline
from surgsync.process.errors import BackendUnavailableError


def test_dis_flow_of_a_known_shift_is_within_half_a_pixel():
    scene = factory.texture(200, 240)
    first = scene[40:160, 40:200]
    second = scene[40 - 2:160 - 2, 40 - 3:200 - 3]  # content moves by (+3, +2) px
    result = flow.DisBackend("medium")(first, second)
    interior = result[16:-16, 16:-16].reshape(-1, 2)
    assert np.median(interior, axis=0) == pytest.approx([3.0, 2.0], abs=0.5)
    assert np.mean(np.abs(interior - [3.0, 2.0]).max(axis=1) < 0.5) > 0.9


def test_filter_zeroes_sub_threshold_flow_and_keeps_the_rest():
    vectors = np.array([[[0.25, 0.0], [0.0, -0.375], [0.0, 0.5], [2.0, -1.0]]], np.float32)
    filtered = flow.filter_by_magnitude(vectors, 0.5)
    assert filtered.tolist() == [[[0.0, 0.0], [0.0, 0.0], [0.0, 0.5], [2.0, -1.0]]]  # exactly 0.5 is kept
    assert vectors[0, 0, 0] == 0.25  # input untouched
    assert flow.filter_by_magnitude(vectors, 0.0).tolist() == vectors.tolist()


def test_hsv_coding_of_rightward_flow_is_red_and_zero_flow_black():
    vectors = np.zeros((1, 2, 2), np.float32)
    vectors[0, 0] = [2.0, 0.0]
    colour = flow.flow_visualization(vectors)
    assert colour[0, 0].tolist() == [0, 0, 255] and colour[0, 1].tolist() == [0, 0, 0]


def test_stage_writes_filtered_flow_of_consecutive_frames(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3, window_step_px=(2, 1))
    assert pipeline.main([str(clip), "--stages", "flow", "--quiet", "--workers", "1"]) == 0
    files = sorted(p.name for p in (clip / "preprocess/flow/left/flow").iterdir())
    assert files == ["0.npy", "1.npy"]  # the last frame has no successor
    result = np.load(clip / "preprocess/flow/left/flow/1.npy")
    assert result.shape == (factory.HEIGHT, factory.WIDTH, 2) and result.dtype == np.float32
    assert np.median(result[16:-16, 16:-16].reshape(-1, 2), axis=0) == pytest.approx([-2.0, -1.0], abs=0.5)
    magnitude = np.hypot(result[..., 0], result[..., 1])
    assert not ((magnitude > 0) & (magnitude < 0.5)).any()
    assert (clip / "preprocess/flow/left/vis/0.png").is_file()


@pytest.mark.skipif(importlib.util.find_spec("torch") is not None, reason="torch is installed here")
def test_raft_without_torch_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(BackendUnavailableError, match="needs torch and torchvision"):
        flow.RaftBackend({"weights": None, "iterations": 12, "device": "cpu"})
    clip = factory.make_clip(tmp_path, frames=2)
    config = tmp_path / "raft.yaml"
    config.write_text("flow: {backend: raft}\n")
    assert pipeline.main([str(clip), "--stages", "flow", "--quiet", "--config", str(config)]) == 1
    assert "needs torch and torchvision" in capsys.readouterr().err
