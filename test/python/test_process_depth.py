"""Stage depth: depth from disparity, SGBM on a pair of known disparity, the learned-backend interface."""
import numpy as np
import pytest
import yaml

import clip_factory as factory
from surgsync.process import depth, pipeline
from surgsync.process.config import load_config
from surgsync.process.errors import BackendUnavailableError

CONSTANT_DISPARITY_PX = 4.0


def constant_disparity_model(checkpoint, device):
    """A stand-in learned model for the backend interface: reads its 'weights', returns a fixed disparity."""
    assert open(checkpoint).read() == "weights" and device == "cpu"
    return lambda left, right: np.full(left.shape[:2], CONSTANT_DISPARITY_PX, np.float32)


def test_depth_from_disparity_is_f_b_over_d_and_nan_where_invalid():
    disparity = np.array([[10.0, 5.0, 0.0], [-1.0, np.nan, np.inf]])
    result = depth.disparity_to_depth(disparity, focal_px=200.0, baseline_m=0.005)
    assert result.dtype == np.float32
    assert result[0, :2] == pytest.approx([0.1, 0.2])
    assert np.isnan(result[0, 2]) and np.isnan(result[1]).all()
    assert not np.isinf(result).any()


def test_sgbm_depth_of_a_known_disparity_pair_is_within_two_percent(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2, disparity_px=8)
    assert pipeline.main([str(clip), "--stages", "depth", "--quiet", "--workers", "1"]) == 0
    expected_m = factory.FOCAL_PX * factory.BASELINE_M / 8
    for index in range(2):
        result = np.load(clip / f"preprocess/depth/depth/{index}.npy")
        assert result.shape == (factory.HEIGHT, factory.WIDTH) and not np.isinf(result).any()
        valid = result[np.isfinite(result)]
        assert valid.size > 0.4 * result.size
        relative_error = np.abs(valid / expected_m - 1)
        assert np.median(relative_error) < 0.02
        assert np.mean(relative_error < 0.02) > 0.95
        # the left num_disparities columns cannot be matched: NaN, not a made-up depth
        assert np.isnan(result[:, :60]).all()
    vis = clip / "preprocess/depth/vis/0.png"
    assert vis.is_file()


def test_sgbm_rejects_bad_parameters():
    params = load_config()["depth"]["sgbm"]
    with pytest.raises(depth.ConfigError, match="multiple of 16"):
        depth.SgbmBackend(dict(params, num_disparities=20))
    with pytest.raises(depth.ConfigError, match="odd"):
        depth.SgbmBackend(dict(params, block_size=4))


def learned_config(tmp_path, **learned):
    path = tmp_path / "learned.yaml"
    path.write_text(yaml.safe_dump({"depth": {"backend": "learned", "learned": learned}}))
    return str(path)


def test_learned_backend_without_checkpoint_is_a_clear_error(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=1)
    assert pipeline.main([str(clip), "--stages", "depth", "--quiet", "--config", learned_config(tmp_path)]) == 1
    err = capsys.readouterr().err.strip()
    assert "needs depth.learned.checkpoint" in err and "ships none" in err and len(err.splitlines()) == 1
    assert not (clip / "preprocess/depth").exists()
    with pytest.raises(BackendUnavailableError, match="does not exist"):
        depth.learned_backend({"checkpoint": str(tmp_path / "missing.pth"), "factory": "x:y", "device": "cpu"})


def test_learned_backend_plugs_in_through_its_factory(tmp_path):
    clip = factory.make_clip(tmp_path, frames=1)
    checkpoint = tmp_path / "model.pth"
    checkpoint.write_text("weights")
    config = learned_config(tmp_path, checkpoint=str(checkpoint),
                            factory="test_process_depth:constant_disparity_model")
    assert pipeline.main([str(clip), "--stages", "depth", "--quiet", "--workers", "1", "--config", config]) == 0
    result = np.load(clip / "preprocess/depth/depth/0.npy")
    assert result == pytest.approx(np.full(result.shape, factory.FOCAL_PX * factory.BASELINE_M / CONSTANT_DISPARITY_PX))
