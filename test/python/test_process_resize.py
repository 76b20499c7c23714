"""Stage resize: any camera (a mono clip, the side camera) at another size, calibration scaled to match."""
import cv2
import numpy as np
import pytest
import yaml

import clip_factory as factory
from surgsync.clip.calibration import dump_camera_yaml
from surgsync.process import pipeline
from surgsync.process.reproject import project_point, read_tips
from surgsync.process.resize import read_resized_calibration, scale_intrinsics


def blob(shape, u, v, sigma=3.0):
    ys, xs = np.mgrid[0:shape[0], 0:shape[1]]
    return np.exp(-((xs - u) ** 2 + (ys - v) ** 2) / (2 * sigma ** 2))


def centroid(image):
    ys, xs = np.mgrid[0:image.shape[0], 0:image.shape[1]]
    return (xs * image).sum() / image.sum(), (ys * image).sum() / image.sum()


@pytest.mark.parametrize("scale_x, scale_y", [(0.5, 0.5), (0.25, 0.5), (1.5, 1.5)])
def test_scaled_intrinsics_follow_where_cv2_resize_moves_a_point(scale_x, scale_y):
    K = np.array([[200.0, 0, 70.3], [0, 210.0, 50.7], [0, 0, 1]])
    point = np.array([0.01, -0.004, 0.1])
    u, v, _ = project_point(point, K)
    image = blob((120, 160), u, v).astype(np.float32)
    size = (round(160 * scale_x), round(120 * scale_y))
    resized = cv2.resize(image, size, interpolation=cv2.INTER_AREA if scale_x < 1 else cv2.INTER_LINEAR)
    expected = project_point(point, scale_intrinsics(K, size[0] / 160, size[1] / 120))
    assert centroid(resized) == pytest.approx(expected[:2], abs=0.06)
    P = np.hstack([K, [[-1.0], [0], [0]]])
    assert scale_intrinsics(P, 0.5, 0.5)[0, 3] == pytest.approx(-0.5)  # f * baseline scales with f


def run(tmp_path, clip, sections):
    config = tmp_path / "c.yaml"
    config.write_text(yaml.safe_dump(sections))
    return pipeline.main([str(clip), "--config", str(config), "--quiet", "--workers", "1",
                          "--stages", ",".join(sections)])


def test_a_mono_clip_and_its_side_camera_are_resized_and_reprojected(tmp_path):
    clip = factory.make_clip(tmp_path, frames=2, stereo=False, side=True)
    # a side camera that sees what the left one sees (identity extrinsics), to know the answer
    (clip / "camera_calibration/side.yaml").write_text(dump_camera_yaml(factory.calibration("side")))
    sections = {"resize": {"target_size": [80, 60]},
                "reproject": {"image_space": "resized", "cameras": ["left", "side"], "sigma_px": [3, 3]}}
    assert run(tmp_path, clip, sections) == 0
    for camera in ("left", "side"):
        assert sorted(p.name for p in (clip / f"preprocess/resize/{camera}").glob("*.png")) == ["0.png", "1.png"]
        assert cv2.imread(str(clip / f"preprocess/resize/{camera}/0.png")).shape == (60, 80, 3)
        calibration = read_resized_calibration(clip, camera)
        assert (calibration.width, calibration.height) == (80, 60)
        assert calibration.K[0, 0] == pytest.approx(factory.FOCAL_PX * 80 / factory.WIDTH)
    assert not (clip / "preprocess/resize/right").exists()
    rows = read_tips(clip)
    assert {r["camera"] for r in rows} == {"left", "side"} and all(r["status"] == "visible" for r in rows)
    for row in rows:
        k = ("PSM1", "PSM2").index(row["arm"])
        i = row["frame"]
        u, v = factory.expected_pixel((0.02 * np.cos(i) - 0.01 * k, 0.015 * np.sin(i), 0.12))
        expected = ((u + 0.5) * 80 / factory.WIDTH - 0.5, (v + 0.5) * 60 / factory.HEIGHT - 0.5)
        assert (row["u_px"], row["v_px"]) == pytest.approx(expected, abs=1e-3)  # tips.csv: 3 decimals
        attention = clip / f"preprocess/reproject/{row['camera']}/{row['arm']}/attention/{i}.png"
        assert cv2.imread(str(attention)).shape[:2] == (60, 80)  # the heatmap times the resized image


def test_bad_resize_settings_are_one_line_errors(tmp_path, capsys):
    clip = factory.make_clip(tmp_path, frames=1, stereo=False)
    assert run(tmp_path, clip, {"resize": {"cameras": ["right"]}}) == 1
    assert "no images of them" in capsys.readouterr().err
    assert run(tmp_path, clip, {"resize": {"scale": 0}}) == 1
    assert "resize.scale must be a positive number" in capsys.readouterr().err
    # a mono clip has no rectified images (the default image space of reproject runs rectify first)
    assert run(tmp_path, clip, {"reproject": {"cameras": ["left"]}}) == 1
    assert "the rectify stage needs the right camera images" in capsys.readouterr().err
