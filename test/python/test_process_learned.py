"""The learned backends' success paths with stand-in weights: RAFT (torchvision, random initialization
saved to a file) and the FoundationStereo adapter (a stand-in checkout with the repository's entry point)."""
import textwrap

import cv2
import numpy as np
import pytest
import yaml

import clip_factory as factory
from surgsync.process import depth, flow, learned, pipeline
from surgsync.process.errors import BackendUnavailableError
from surgsync.process.rectify import read_rectified

torch = pytest.importorskip("torch", reason="torch is not installed (optional 'learned' group of deps)")
pytest.importorskip("torchvision", reason="torchvision is not installed (optional 'learned' group of deps)")


def test_padding_makes_multiples_and_unpad_restores_the_image():
    assert learned.padding(70, 90, 8) == (1, 1, 3, 3)
    assert learned.padding(120, 160, 32) == (4, 4, 0, 0)
    assert learned.padding(70, 200, 8, minimum=128) == (29, 29, 0, 0)  # up to 128 rows, 200 is a multiple
    image = np.arange(70 * 90 * 3, dtype=np.float32).reshape(70, 90, 3)
    pads = learned.padding(70, 90, 32)
    padded = learned.pad_image(image, pads)
    assert padded.shape == (96, 96, 3)
    np.testing.assert_array_equal(learned.unpad(padded, pads), image)


@pytest.fixture(scope="module")
def raft_small_weights(tmp_path_factory):
    from torchvision.models.optical_flow import raft_small
    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("raft") / "raft_small_random.pth"
    torch.save(raft_small(weights=None, progress=False).state_dict(), path)
    return path


def raft_params(weights, model="small", iterations=2):
    return {"model": model, "weights": str(weights), "iterations": iterations, "device": "cpu"}


def test_raft_small_from_a_weights_file_gives_flow_of_the_input_size(raft_small_weights):
    backend = learned.RaftBackend(raft_params(raft_small_weights))
    scene = factory.texture(90, 110)
    result = backend(scene[:70, :90], scene[3:73, 2:92])  # 70 x 90: padded to 128 x 128 inside
    assert result.shape == (70, 90, 2) and result.dtype == np.float32 and np.isfinite(result).all()


def test_raft_weights_of_the_wrong_model_or_no_file_are_clear_errors(raft_small_weights, tmp_path):
    with pytest.raises(BackendUnavailableError, match="does not fit the RAFT-large model"):
        learned.RaftBackend(raft_params(raft_small_weights, model="large"))
    with pytest.raises(BackendUnavailableError, match="needs a local weights file"):
        learned.RaftBackend(raft_params(tmp_path / "missing.pth"))
    (tmp_path / "junk.pth").write_bytes(b"not a torch file")
    with pytest.raises(BackendUnavailableError, match="cannot read the flow backend 'raft'"):
        learned.RaftBackend(raft_params(tmp_path / "junk.pth"))


def test_raft_stage_writes_the_magnitude_filtered_flow(raft_small_weights, tmp_path):
    clip = factory.make_clip(tmp_path, frames=3, window_step_px=(2, 1))
    params = raft_params(raft_small_weights)
    first, second = (cv2.imread(str(clip / f"image/left/{i}.png")) for i in (0, 1))
    raw = learned.RaftBackend(params)(first, second)
    threshold = float(np.median(np.hypot(raw[..., 0], raw[..., 1])))  # half the vectors fall below it
    config = tmp_path / "raft.yaml"
    config.write_text(yaml.safe_dump({"flow": {"backend": "raft", "raft": params, "min_magnitude_px": threshold}}))
    assert pipeline.main([str(clip), "--stages", "flow", "--quiet", "--workers", "1", "--config", str(config)]) == 0
    assert sorted(p.name for p in (clip / "preprocess/flow/left/flow").iterdir()) == ["0.npy", "1.npy"]
    assert (clip / "preprocess/flow/left/vis/1.png").is_file()
    stored = np.load(clip / "preprocess/flow/left/flow/0.npy")
    assert stored.shape == (factory.HEIGHT, factory.WIDTH, 2) and stored.dtype == np.float32
    assert np.isfinite(stored).all()
    np.testing.assert_allclose(stored, flow.filter_by_magnitude(raw, threshold), atol=1e-4)
    zeroed = (stored == 0).all(axis=2).mean()
    assert 0.3 < zeroed < 0.7  # the filter removed about the half below the median, kept the rest


STAND_IN = textwrap.dedent('''
    """Stand-in for NVlabs/FoundationStereo's core/foundation_stereo.py: same class, constructor and
    forward signature; the "disparity" is a learned scale times the left image's red channel."""
    import torch

    class FoundationStereo(torch.nn.Module):
        def __init__(self, args):
            super().__init__()
            assert args.vit_size == "vits" and args.valid_iters == 5, args
            self.scale = torch.nn.Parameter(torch.zeros(1))

        def forward(self, image1, image2, iters=12, test_mode=False):
            assert test_mode and iters == 5 and image1.shape == image2.shape
            assert image1.shape[-2] % 32 == 0 and image1.shape[-1] % 32 == 0, image1.shape
            return self.scale * image1[:, :1]

        def run_hierachical(self, image1, image2, iters=12, test_mode=False, small_ratio=0.5):
            return self.forward(image1, image2, iters, test_mode) + small_ratio
''')


@pytest.fixture
def stand_in(tmp_path):
    """A checkout with the repository's entry point and a checkpoint folder as it ships (cfg.yaml beside)."""
    checkout = tmp_path / "FoundationStereo"
    (checkout / "core").mkdir(parents=True)
    (checkout / "core/__init__.py").write_text("")
    (checkout / "core/foundation_stereo.py").write_text(STAND_IN)
    folder = checkout / "pretrained_models/11-33-40"
    folder.mkdir(parents=True)
    (folder / "cfg.yaml").write_text("vit_size: vits\nvalid_iters: 22\n")
    checkpoint = folder / "model_best_bp2.pth"
    torch.save({"model": {"scale": torch.tensor([0.1])}, "global_step": 0, "epoch": 0}, checkpoint)
    return {"checkout": str(checkout), "checkpoint": str(checkpoint), "device": "cpu", "valid_iters": 5,
            "hierarchical": False, "small_ratio": 0.5}


def test_foundation_stereo_adapter_loads_the_checkout_and_unpads(stand_in):
    left = factory.texture(70, 90)
    right = np.zeros_like(left)
    disparity = learned.FoundationStereoBackend(stand_in)(left, right)
    assert disparity.shape == (70, 90) and disparity.dtype == np.float32
    # red channel (RGB order) / 10 pixel for pixel: the checkpoint's weights were loaded, unpadded in place
    np.testing.assert_allclose(disparity, left[..., 2] * 0.1, rtol=1e-6)
    hierarchical = learned.FoundationStereoBackend(dict(stand_in, hierarchical=True))(left, right)
    np.testing.assert_allclose(hierarchical, left[..., 2] * 0.1 + 0.5, rtol=1e-6)


def test_foundation_stereo_missing_pieces_are_one_line_errors(stand_in, tmp_path):
    with pytest.raises(BackendUnavailableError, match="needs depth.foundation_stereo.checkout"):
        learned.FoundationStereoBackend(dict(stand_in, checkout=None))
    with pytest.raises(BackendUnavailableError, match="is not a FoundationStereo checkout"):
        learned.FoundationStereoBackend(dict(stand_in, checkout=str(tmp_path)))
    with pytest.raises(BackendUnavailableError, match="needs a local weights file"):
        learned.FoundationStereoBackend(dict(stand_in, checkpoint=str(tmp_path / "none.pth")))


def test_depth_stage_with_foundation_stereo_writes_depth_of_its_disparity(stand_in, tmp_path):
    clip = factory.make_clip(tmp_path, frames=2)
    config = tmp_path / "fs.yaml"
    config.write_text(yaml.safe_dump({"depth": {"backend": "foundation_stereo", "foundation_stereo": stand_in}}))
    assert pipeline.main([str(clip), "--stages", "depth", "--quiet", "--workers", "1", "--config", str(config)]) == 0
    model = read_rectified(clip)
    for index in range(2):
        red = cv2.imread(str(clip / f"preprocess/rectify/left/{index}.png"))[..., 2].astype(np.float64)
        expected = depth.disparity_to_depth(red * 0.1, model.focal_px, model.baseline_m)
        stored = np.load(clip / f"preprocess/depth/depth/{index}.npy")
        assert stored.shape == (factory.HEIGHT, factory.WIDTH)
        np.testing.assert_allclose(stored, expected, rtol=1e-5, equal_nan=True)
        assert (clip / f"preprocess/depth/vis/{index}.png").is_file()
