"""Stage quality: Laplacian variance known answers, per-frame CSV and per-clip mean/std."""
import csv

import cv2
import numpy as np
import pytest

import clip_factory as factory
from surgsync.process import pipeline
from surgsync.process.quality import laplacian_variance


def test_laplacian_variance_known_answers():
    assert laplacian_variance(np.full((20, 20, 3), 90, np.uint8)) == 0.0
    impulse = np.zeros((20, 20), np.uint8)
    impulse[10, 10] = 255
    # 3x3 Laplacian of an impulse: -4*255 at the centre, 255 at 4 neighbours, mean 0
    assert laplacian_variance(impulse) == pytest.approx(20 * 255 ** 2 / 400)


def test_blur_lowers_sharpness():
    sharp = factory.texture(120, 160)
    assert laplacian_variance(cv2.GaussianBlur(sharp, (0, 0), 2.0)) < 0.5 * laplacian_variance(sharp)


def test_stage_writes_per_frame_values_and_clip_mean_std(tmp_path):
    clip = factory.make_clip(tmp_path, frames=3)
    assert pipeline.main([str(clip), "--stages", "quality", "--quiet", "--workers", "1"]) == 0
    with open(clip / "preprocess/quality/sharpness.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [int(r["frame"]) for r in rows] == [0, 1, 2]
    left = [float(r["left"]) for r in rows]
    assert left[1] == pytest.approx(laplacian_variance(cv2.imread(str(clip / "image/left/1.png"))), rel=1e-5)
    summary = pipeline.read_marker(clip, "quality")["summary"]
    assert summary["left"]["mean"] == pytest.approx(np.mean(left), rel=1e-5)
    assert summary["left"]["std"] == pytest.approx(np.std(left), rel=1e-4) and summary["left"]["frames"] == 3


def test_offline_side_camera_is_read_from_side1(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2, dataset="offline_x", side=True)
    config = tmp_path / "q.yaml"
    config.write_text("quality: {cameras: [left, side]}\n")
    assert pipeline.main([str(clip), "--stages", "quality", "--config", str(config), "--quiet", "--workers", "1"]) == 0
    summary = pipeline.read_marker(clip, "quality")["summary"]
    side = cv2.imread(str(clip / "image/side1/0.png"))
    assert summary["side"]["mean"] == pytest.approx(laplacian_variance(side), rel=1e-5)  # same image each frame
