"""export_lerobot: clips -> LeRobot dataset v3.0, read back with pyarrow and PyAV and checked against
the clips field by field and frame by frame (the expected values are read from the clip's own JSON
and PNG files here, not through the exporter's code)."""
import fractions
import json
import os
import pathlib
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest

import clip_factory as factory

try:
    import pyarrow.parquet as pq
except ImportError:
    # Under make test (scripts/common.sh exports SURGSYNC_VENV) the set-up must have made the venv: fail.
    if os.environ.get("SURGSYNC_VENV"):
        raise
    pytest.skip("pyarrow comes from the project venv: run make deps, then pytest with build/venv/bin/python3",
                allow_module_level=True)

av = pytest.importorskip("av", reason="PyAV is the Debian package python3-av (make deps)")

from surgsync.export import lerobot  # noqa: E402
from surgsync.export.lerobot import ExportOptions, export_lerobot  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[2]
FPS = 30  # clip_factory's PERIOD_NS is 1/30 s
#: The default (lossy) h264 preset, yuv420p, on the tinted noise texture (colour changing pixel to pixel:
#: the worst case for 4:2:0 chroma; measured 33-34 dB, 3.9-4.4 levels mean error): the bound every frame must meet.
H264_MIN_PSNR_DB = 30.0
H264_MAX_MEAN_ABS = 6.0
CART = {"position": ("x", "y", "z"), "orientation": ("qx", "qy", "qz", "qw")}
BLOCK = {"measured_js": ("arm", "measured_data"), "measured_cp": ("arm", "measured_data"),
         "setpoint_js": ("arm", "setpoint_data"), "setpoint_cp": ("arm", "setpoint_data"),
         "jaw_measured_js": ("jaw", "measured_data"), "jaw_setpoint_js": ("jaw", "setpoint_data")}


def _set_meta(clip, **fields):
    meta = json.loads((clip / "meta_data.json").read_text())
    meta.update(fields)
    (clip / "meta_data.json").write_text(json.dumps(meta))


def _expected_value(clip: pathlib.Path, frame: int, name: str) -> float:
    """The clip's value behind a feature name such as PSM1.measured_cp.position.x, from its JSON file."""
    arm, topic, component, *element = name.split(".")
    record = json.loads((clip / "kinematic" / arm / f"{frame}.json").read_text())[0]
    group, block = BLOCK[topic]
    source = record[group][block] if group == "jaw" else record["arm"][block][topic]
    values = source[component]
    if not element:
        return values[0]
    labels = CART.get(component) if topic.endswith("_cp") else None
    return values[labels.index(element[0]) if labels else int(element[0])]


def _tint(clip: pathlib.Path) -> None:
    """Give clip_factory's grey images colour (B, G, R scaled apart), so that channel order shows."""
    for path in clip.glob("image/*/*.png"):
        bgr = cv2.imread(str(path)).astype(np.float64)
        cv2.imwrite(str(path), np.clip(bgr * [0.3, 0.7, 1.0] + [40, 0, 10], 0, 255).astype(np.uint8))


def _clip_rgb(clip: pathlib.Path, camera: str, frame: int) -> np.ndarray:
    return cv2.cvtColor(cv2.imread(str(clip / "image" / camera / f"{frame}.png")), cv2.COLOR_BGR2RGB)


def _decode(path: pathlib.Path):
    """(pts as an exact Fraction of a second, RGB array) of every frame of an MP4, in decode order."""
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        return [(fractions.Fraction(f.pts) * stream.time_base, f.to_ndarray(format="rgb24"))
                for f in container.decode(stream)]


def _read(out: pathlib.Path):
    info = json.loads((out / "meta/info.json").read_text())
    episodes = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    return info, episodes


def _data_rows(out: pathlib.Path, info, episode):
    path = out / info["data_path"].format(chunk_index=episode["data/chunk_index"],
                                          file_index=episode["data/file_index"])
    rows = pq.read_table(path).to_pylist()
    return [r for r in rows if r["episode_index"] == episode["episode_index"]]


def _video_frames(out, info, episode, key):
    path = out / info["video_path"].format(video_key=key, chunk_index=episode[f"videos/{key}/chunk_index"],
                                           file_index=episode[f"videos/{key}/file_index"])
    start = fractions.Fraction(episode[f"videos/{key}/from_timestamp"]).limit_denominator(10**6)
    end = fractions.Fraction(episode[f"videos/{key}/to_timestamp"]).limit_denominator(10**6)
    return [(t - start, rgb) for t, rgb in _decode(path) if start <= t < end]


def _psnr_db(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse)


def test_lossless_clip_reads_back_row_by_row_and_bit_exact(tmp_path):
    clip = factory.make_clip(tmp_path / "root", frames=6, side=True)
    _tint(clip)
    _set_meta(clip, task="suturing")
    out = tmp_path / "lerobot"
    summary = export_lerobot([clip], out, ExportOptions(video_codec="lossless"))
    assert (summary.episodes, summary.frames, summary.fps) == (1, 6, FPS)
    info, episodes = _read(out)
    assert info["codebase_version"] == "v3.0" and info["fps"] == FPS
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (1, 6, 1)
    assert info["chunks_size"] == 1000 and info["splits"] == {"train": "0:1"}
    assert info["data_files_size_in_mb"] == 100 and info["video_files_size_in_mb"] == 200
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] == "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
    features = info["features"]
    for key in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
        assert features[key] == {"dtype": "float32" if key == "timestamp" else "int64", "shape": [1], "names": None}
    state_names, action_names = features["observation.state"]["names"], features["action"]["names"]
    # ECM 4 joints + 7 pose; PSM1, PSM2 6 joints + 7 pose + jaw each.
    assert features["observation.state"]["shape"] == [len(state_names)] == [11 + 14 + 14]
    assert state_names[:5] == ["ECM.measured_js.position.0", "ECM.measured_js.position.1",
                               "ECM.measured_js.position.2", "ECM.measured_js.position.3",
                               "ECM.measured_cp.position.x"]
    assert "PSM2.jaw_measured_js.position" in state_names and "PSM1.jaw_setpoint_js.position" in action_names
    assert all("setpoint_" in n for n in action_names) and all("measured_" in n for n in state_names)
    for camera in ("left", "right", "side"):
        video = features[f"observation.images.{camera}"]
        assert video["dtype"] == "video" and video["shape"] == [factory.HEIGHT, factory.WIDTH, 3]
        assert video["names"] == ["height", "width", "channels"]
        assert video["info"]["video.codec"] == "h264" and video["info"]["video.pix_fmt"] == "gbrp"
        assert video["info"]["video.fps"] == FPS and video["info"]["video.width"] == factory.WIDTH

    rows = _data_rows(out, info, episodes[0])
    assert len(rows) == 6
    stamps = [json.loads((clip / "time_syn" / f"{i}.json").read_text())["image_left_stamp"] for i in range(6)]
    for i, row in enumerate(rows):
        assert (row["frame_index"], row["index"], row["episode_index"], row["task_index"]) == (i, i, 0, 0)
        assert row["timestamp"] == pytest.approx(i / FPS, abs=1e-6)
        assert row["left_stamp_ns"] == stamps[i]["sec"] * 10**9 + stamps[i]["nsec"]
        assert row["observation.state"] == pytest.approx(
            [_expected_value(clip, i, n) for n in state_names], rel=1e-6, abs=1e-7)  # float32
        assert row["action"] == pytest.approx([_expected_value(clip, i, n) for n in action_names], rel=1e-6, abs=1e-7)
        contact = json.loads((clip / "annotation/contact_detection" / f"{i}.json").read_text())
        assert row["contact"] == [contact.get("PSM1", 0), contact.get("PSM2", 0)] == [i % 2, 0]
    tasks = pq.read_table(out / "meta/tasks.parquet").to_pylist()
    assert tasks == [{"task_index": 0, "task": "suturing"}]
    assert episodes[0]["tasks"] == ["suturing"] and episodes[0]["length"] == 6
    for camera, folder in (("left", "left"), ("right", "right"), ("side", "side")):
        frames = _decode(out / f"videos/observation.images.{camera}/chunk-000/file-000.mp4")
        assert [t for t, _ in frames] == [fractions.Fraction(i, FPS) for i in range(6)]
        for i, (_, rgb) in enumerate(frames):
            assert np.array_equal(rgb, _clip_rgb(clip, folder, i)), f"{camera} frame {i} differs"


def test_default_h264_frames_are_in_order_and_within_tolerance(tmp_path):
    clip = factory.make_clip(tmp_path / "root", frames=8, window_step_px=(9, 5))
    _tint(clip)
    out = tmp_path / "lerobot"
    assert lerobot.main([str(clip), "--out", str(out)]) == 0
    info, episodes = _read(out)
    assert info["features"]["observation.images.left"]["info"]["video.pix_fmt"] == "yuv420p"
    frames = _video_frames(out, info, episodes[0], "observation.images.left")
    assert [t for t, _ in frames] == [fractions.Fraction(i, FPS) for i in range(8)]
    sources = [_clip_rgb(clip, "left", i) for i in range(8)]
    for i, (_, rgb) in enumerate(frames):
        assert _psnr_db(rgb, sources[i]) >= H264_MIN_PSNR_DB
        assert np.abs(rgb.astype(int) - sources[i]).mean() <= H264_MAX_MEAN_ABS
        # Order: each decoded frame is nearer its own clip image than any other (the view moves).
        assert int(np.argmax([_psnr_db(rgb, s) for s in sources])) == i


def _three_clips(root):
    a = factory.make_clip(root, frames=3)
    b = factory.make_clip(root, frames=5, dataset="offline_test")
    c = factory.make_clip(root, frames=4)
    _set_meta(a, task="suturing")
    _set_meta(c, task="suturing")
    for clip in (a, b, c):
        _tint(clip)
    return [a, c, b]  # data-root order: online_test/0, online_test/1, offline_test/0 sorts first


def test_data_root_gives_one_episode_per_clip_with_consistent_indexes(tmp_path):
    clips = _three_clips(tmp_path / "root")
    out = tmp_path / "lerobot"
    export_lerobot([tmp_path / "root"], out, ExportOptions(video_codec="lossless"))
    info, episodes = _read(out)
    by_clip = {pathlib.Path(e["surgsync/clip"]): e for e in episodes}
    assert [pathlib.Path(e["surgsync/clip"]) for e in episodes] == [clips[2], clips[0], clips[1]]
    assert (info["total_episodes"], info["total_frames"]) == (3, 12)
    tasks = {t["task_index"]: t["task"] for t in pq.read_table(out / "meta/tasks.parquet").to_pylist()}
    assert sorted(tasks.values()) == ["peg_transfer", "suturing"]  # b's task from its phase labels
    start = 0
    for k, episode in enumerate(episodes):
        clip = pathlib.Path(episode["surgsync/clip"])
        length = len(list((clip / "time_syn").iterdir()))
        assert episode["episode_index"] == k and episode["length"] == length
        assert (episode["dataset_from_index"], episode["dataset_to_index"]) == (start, start + length)
        rows = _data_rows(out, info, episode)
        assert [r["index"] for r in rows] == list(range(start, start + length))
        assert [r["frame_index"] for r in rows] == list(range(length))
        assert {tasks[r["task_index"]] for r in rows} == set(episode["tasks"])
        for camera in ("left", "right"):
            key = f"observation.images.{camera}"
            assert episode[f"videos/{key}/from_timestamp"] == pytest.approx(start / FPS)
            assert episode[f"videos/{key}/to_timestamp"] == pytest.approx((start + length) / FPS)
            frames = _video_frames(out, info, episode, key)
            assert [t for t, _ in frames] == [fractions.Fraction(i, FPS) for i in range(length)]
            assert all(np.array_equal(rgb, _clip_rgb(clip, camera, i)) for i, (_, rgb) in enumerate(frames))
        start += length
    assert by_clip[clips[0]]["tasks"] == ["suturing"]


def _expected_stats(values: np.ndarray):
    values = values.astype(np.float64).reshape(len(values), -1)
    return {"min": values.min(0), "max": values.max(0), "mean": values.mean(0), "std": values.std(0),
            "q50": np.quantile(values, 0.5, axis=0), "count": [len(values)]}


def test_stats_match_the_data_and_the_clip_images(tmp_path):
    clips = _three_clips(tmp_path / "root")
    out = tmp_path / "lerobot"
    export_lerobot([tmp_path / "root"], out, ExportOptions(video_codec="lossless"))
    stats = json.loads((out / "meta/stats.json").read_text())
    info, episodes = _read(out)
    table = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    for key in ("observation.state", "action", "contact", "timestamp", "index", "left_stamp_ns"):
        assert set(stats[key]) == {"min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"}
        for stat, value in _expected_stats(np.asarray(table[key])).items():
            assert np.allclose(stats[key][stat], value, rtol=1e-6, atol=1e-9), (key, stat)
    # Per episode: the same statistics of the episode's own rows.
    for episode in episodes:
        rows = np.asarray([r["observation.state"] for r in _data_rows(out, info, episode)])
        assert np.allclose(episode["stats/observation.state/mean"], rows.mean(0))
        assert episode["stats/observation.state/count"] == [len(rows)]
    # Images: per RGB channel over every pixel of every frame of every clip, in [0, 1], shape (3, 1, 1).
    pixels = np.concatenate([_clip_rgb(c, "left", i).reshape(-1, 3) for c in [clips[2], clips[0], clips[1]]
                             for i in range(len(list((c / "time_syn").iterdir())))]).astype(np.float64) / 255
    left = stats["observation.images.left"]
    assert np.array(left["mean"]).shape == (3, 1, 1) and left["count"] == [12]
    assert np.allclose(np.ravel(left["mean"]), pixels.mean(0))
    assert np.ravel(left["mean"])[0] > np.ravel(left["mean"])[2] + 0.1  # R above B: RGB order, as LeRobot
    assert np.allclose(np.ravel(left["std"]), pixels.std(0))
    assert np.allclose(np.ravel(left["min"]), pixels.min(0)) and np.allclose(np.ravel(left["max"]), pixels.max(0))
    assert np.allclose(np.ravel(left["q50"]), np.quantile(pixels, 0.5, axis=0, method="inverted_cdf"))


def test_small_file_limits_roll_over_files_and_chunks(tmp_path):
    clips = _three_clips(tmp_path / "root")
    out = tmp_path / "lerobot"
    assert lerobot.main([str(tmp_path / "root"), "--out", str(out), "--video-codec", "lossless",
                         "--data-file-size-mb", "0", "--video-file-size-mb", "0", "--chunks-size", "2"]) == 0
    info, episodes = _read(out)
    assert info["chunks_size"] == 2
    slots = [(e["data/chunk_index"], e["data/file_index"]) for e in episodes]
    assert slots == [(0, 0), (0, 1), (1, 0)]
    assert [(e["videos/observation.images.left/chunk_index"], e["videos/observation.images.left/file_index"])
            for e in episodes] == slots
    assert (out / "data/chunk-001/file-000.parquet").is_file()
    for episode, clip in zip(episodes, [clips[2], clips[0], clips[1]]):
        assert episode["videos/observation.images.left/from_timestamp"] == 0.0
        rows = _data_rows(out, info, episode)
        assert [r["index"] for r in rows] == list(range(episode["dataset_from_index"], episode["dataset_to_index"]))
        frames = _video_frames(out, info, episode, "observation.images.right")
        assert len(frames) == len(rows)
        assert all(np.array_equal(rgb, _clip_rgb(clip, "right", i)) for i, (_, rgb) in enumerate(frames))


def test_fields_no_clip_has_are_dropped_and_gaps_are_nan(tmp_path, capsys):
    clip = factory.make_clip(tmp_path / "root", frames=4)
    for i in range(4):  # released offline clips have no setpoint_cp: here PSM1's never, PSM2's once not
        for arm in ("PSM1",) + (("PSM2",) if i == 2 else ()):
            path = clip / "kinematic" / arm / f"{i}.json"
            record = json.loads(path.read_text())
            del record[0]["arm"]["setpoint_data"]["setpoint_cp"]
            path.write_text(json.dumps(record))
    out = tmp_path / "lerobot"
    assert lerobot.main([str(clip), "--out", str(out), "--cameras", "left"]) == 0
    err = capsys.readouterr().err
    assert "no clip has PSM1 setpoint_cp.position" in err and "PSM2 setpoint_cp.position is absent in 1 of 4" in err
    info, episodes = _read(out)
    names = info["features"]["action"]["names"]
    assert not any(n.startswith("PSM1.setpoint_cp") for n in names)
    assert "observation.images.right" not in info["features"]
    rows = _data_rows(out, info, episodes[0])
    gap = [k for k, n in enumerate(names) if n.startswith("PSM2.setpoint_cp")]
    assert all(np.isnan(rows[2]["action"][k]) for k in gap)
    assert not np.isnan([rows[i]["action"][k] for i in (0, 1, 3) for k in gap]).any()
    mean = json.loads((out / "meta/stats.json").read_text())["action"]["mean"]
    assert np.isfinite(mean).all()  # NaN gaps are left out of the statistics


def test_fps_from_the_clips_or_given(tmp_path):
    factory.make_clip(tmp_path / "root", frames=3)
    factory.make_clip(tmp_path / "root", frames=3, period_ns=[50_000_000] * 2)  # 20 Hz
    out = tmp_path / "lerobot"
    with pytest.raises(lerobot.ClipError, match="different rates: 20 Hz .* 30 Hz"):
        export_lerobot([tmp_path / "root"], out)
    export_lerobot([tmp_path / "root"], out, ExportOptions(fps=25, cameras=["left"]))
    info, episodes = _read(out)
    assert info["fps"] == 25 and episodes[1]["videos/observation.images.left/from_timestamp"] == pytest.approx(3 / 25)
    rows = _data_rows(out, info, episodes[1])
    assert [r["timestamp"] for r in rows] == pytest.approx([0, 1 / 25, 2 / 25])


@pytest.mark.parametrize("case", ["missing", "not_a_clip_dataset", "broken_json", "empty_root", "out_not_empty",
                                  "out_inside_clip"])
def test_errors_are_one_line_without_traceback(tmp_path, capsys, case):
    root = tmp_path / "root"
    out = tmp_path / "lerobot"
    target = root
    if case == "missing":
        target = tmp_path / "nowhere"
    elif case == "not_a_clip_dataset":
        clip = factory.make_clip(root, frames=2)
        target = tmp_path / "elsewhere" / "0"
        shutil.copytree(clip, target)
    elif case == "broken_json":
        clip = factory.make_clip(root, frames=2)
        (clip / "kinematic/PSM1/1.json").write_text("[{")
    elif case == "empty_root":
        root.mkdir()
    elif case == "out_not_empty":
        factory.make_clip(root, frames=2)
        out.mkdir()
        (out / "keep.txt").write_text("mine")
    elif case == "out_inside_clip":
        out = factory.make_clip(root, frames=2) / "lerobot"
    assert lerobot.main([str(target), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("export_lerobot: error:")]
    assert len(lines) == 1 and "Traceback" not in err, err
    expected = {"missing": "does not exist", "not_a_clip_dataset": "must start with 'online' or 'offline'",
                "broken_json": "not valid JSON", "empty_root": "no clips under",
                "out_not_empty": "pass --overwrite", "out_inside_clip": "overlaps the clip"}[case]
    assert expected in lines[0]
    if case == "out_not_empty":  # nothing was touched; --overwrite then replaces it
        assert (out / "keep.txt").read_text() == "mine"
        assert lerobot.main([str(target), "--out", str(out), "--overwrite"]) == 0
        assert not (out / "keep.txt").exists() and (out / "meta/info.json").is_file()
    assert not list(tmp_path.glob(".lerobot.partial-*"))


@pytest.mark.skipif(not any(c in av.codecs_available for c in ("libsvtav1",)), reason="no SVT-AV1 encoder")
def test_av1_preset_decodes_every_frame(tmp_path):
    clip = factory.make_clip(tmp_path / "root", frames=4)
    out = tmp_path / "lerobot"
    export_lerobot([clip], out, ExportOptions(video_codec="av1", cameras=["left"]))
    info, episodes = _read(out)
    assert info["features"]["observation.images.left"]["info"]["video.codec"] == "av1"
    frames = _video_frames(out, info, episodes[0], "observation.images.left")
    assert [t for t, _ in frames] == [fractions.Fraction(i, FPS) for i in range(4)]
    assert min(_psnr_db(rgb, _clip_rgb(clip, "left", i)) for i, (_, rgb) in enumerate(frames)) >= 30


def test_node_finds_the_venv_or_says_how_to_make_it(tmp_path):
    clip = factory.make_clip(tmp_path / "root", frames=2)
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"))
    env.pop("SURGSYNC_EXPORT_REEXEC", None)
    node = [str(REPO / "nodes/export_lerobot.py"), str(clip), "--out", str(tmp_path / "lerobot")]
    system = subprocess.run(["/usr/bin/python3", "-c", "import pyarrow"], capture_output=True)
    venv = pathlib.Path(sys.prefix)
    if system.returncode == 0 or not (venv / "pyvenv.cfg").exists():
        pytest.skip("needs a system python without pyarrow and these tests run in the venv")
    missing = subprocess.run(["/usr/bin/python3"] + node, env=dict(env, SURGSYNC_VENV=str(tmp_path / "no_venv")),
                             capture_output=True, text=True)
    assert missing.returncode != 0 and "run `make deps`" in missing.stderr and "Traceback" not in missing.stderr
    found = subprocess.run(["/usr/bin/python3"] + node, env=dict(env, SURGSYNC_VENV=str(venv)),
                           capture_output=True, text=True)
    assert found.returncode == 0, found.stderr
    assert "wrote" in found.stdout and (tmp_path / "lerobot/meta/info.json").is_file()


LEROBOT_CHECK = r"""
import json, sys, numpy as np
from lerobot.datasets.lerobot_dataset import LeRobotDataset
ds = LeRobotDataset("local/surgsync", root=sys.argv[1])
out = {"len": len(ds), "episodes": ds.num_episodes, "fps": ds.fps, "items": []}
for i in range(len(ds)):
    item = ds[i]
    out["items"].append({"index": int(item["index"]), "episode_index": int(item["episode_index"]),
                         "task": item["task"], "state": item["observation.state"].tolist(),
                         "left": (item["observation.images.left"].numpy() * 255).round().astype(int).tolist()})
print(json.dumps(out))
"""


@pytest.mark.skipif(not os.environ.get("SURGSYNC_LEROBOT_PYTHON"),
                    reason="set SURGSYNC_LEROBOT_PYTHON to a python that has the lerobot package "
                           "(it pulls torch: not part of make deps)")
def test_lerobot_loads_the_export_with_its_own_dataset_class(tmp_path):
    clips = _three_clips(tmp_path / "root")
    out = tmp_path / "lerobot"
    export_lerobot([tmp_path / "root"], out, ExportOptions(video_codec="lossless"))
    result = subprocess.run([os.environ["SURGSYNC_LEROBOT_PYTHON"], "-c", LEROBOT_CHECK, str(out)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    loaded = json.loads(result.stdout.strip().splitlines()[-1])
    assert (loaded["len"], loaded["episodes"], loaded["fps"]) == (12, 3, FPS)
    table = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    order = [(clips[2], 5), (clips[0], 3), (clips[1], 4)]
    frames = [(clip, i) for clip, n in order for i in range(n)]
    for k, item in enumerate(loaded["items"]):
        assert item["index"] == k and item["state"] == pytest.approx(table["observation.state"][k])
        clip, i = frames[k]
        assert np.array_equal(np.asarray(item["left"]).transpose(1, 2, 0), _clip_rgb(clip, "left", i))
