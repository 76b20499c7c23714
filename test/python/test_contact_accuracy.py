"""contact_accuracy: confusion figures on synthetic labels, both ways of giving the corrected
labels (GUI backup in one clip, or a corrected copy), and the CLI's output and errors."""
import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import pytest

from surgsync import contact_accuracy
from surgsync.clip.errors import ClipError, ClipFormatError

REPO = pathlib.Path(__file__).resolve().parents[2]
CLI = [sys.executable, str(REPO / "nodes/contact_accuracy.py")]
# The tool imports surgsync: from this source tree, whether or not a workspace is sourced.
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO / "src"), os.environ.get("PYTHONPATH", "")])}


def run_cli(*args):
    return subprocess.run(CLI + [str(a) for a in args], capture_output=True, text=True, timeout=60, env=ENV)

# frame:           0  1  2  3  4  5  6  7  8  9
SENSOR_PSM1 = [1, 1, 0, 0, 1, 0, 0, 0, 1, 1]
TRUTH_PSM1 = [1, 0, 0, 1, 1, 0, 0, 0, 1, 0]   # TP 0,4,8  FP 1,9  FN 3  TN 2,5,6,7
SENSOR_PSM2 = [0] * 10
TRUTH_PSM2 = [0] * 8 + [1, 1]                 # the sensor missed the only contact


def write_folder(folder, psm1, psm2, frames=None):
    folder.mkdir(parents=True)
    for i in frames if frames is not None else range(len(psm1)):
        (folder / f"{i}.json").write_text(json.dumps({"PSM1": psm1[i], "PSM2": psm2[i]}))


@pytest.fixture
def corrected_clip(tmp_path):
    clip = tmp_path / "online" / "0"
    write_folder(clip / contact_accuracy.CONTACT_FOLDER, TRUTH_PSM1, TRUTH_PSM2)
    write_folder(clip / "annotation/contact_detection_sensor", SENSOR_PSM1, SENSOR_PSM2)
    return clip


def test_confusion_figures():
    c = contact_accuracy.Confusion.of(SENSOR_PSM1, TRUTH_PSM1)
    assert c.matrix == {1: {1: 3, 0: 1}, 0: {1: 2, 0: 4}}
    assert c.accuracy == pytest.approx(0.7)
    assert (c.precision(1), c.recall(1)) == (pytest.approx(3 / 5), pytest.approx(3 / 4))
    assert (c.precision(0), c.recall(0)) == (pytest.approx(4 / 5), pytest.approx(4 / 6))
    assert (c.support(1), c.support(0)) == (4, 6)


def test_undefined_precision_is_none():
    c = contact_accuracy.Confusion.of(SENSOR_PSM2, TRUTH_PSM2)
    assert c.precision(1) is None and c.recall(1) == 0.0 and c.accuracy == pytest.approx(0.8)


def test_clip_with_gui_backup(corrected_clip):
    report = contact_accuracy.clip_accuracy(corrected_clip)
    assert report.per_psm["PSM1"].accuracy == pytest.approx(0.7)
    assert report.overall.total == 20
    assert report.overall.accuracy == pytest.approx((7 + 8) / 20)


def test_sensor_clip_and_corrected_copy(tmp_path):
    sensor, corrected = tmp_path / "online/1", tmp_path / "online/2"
    write_folder(sensor / contact_accuracy.CONTACT_FOLDER, SENSOR_PSM1, SENSOR_PSM2)
    write_folder(corrected / contact_accuracy.CONTACT_FOLDER, TRUTH_PSM1, TRUTH_PSM2, frames=range(9))
    report = contact_accuracy.clip_accuracy(sensor, corrected)
    assert report.frames_compared == {"PSM1": 9, "PSM2": 9}
    assert report.unmatched_frames["PSM1"] == [9]
    assert report.per_psm["PSM1"].matrix == {1: {1: 3, 0: 1}, 0: {1: 1, 0: 4}}


def test_errors(tmp_path, corrected_clip):
    with pytest.raises(ClipError, match="never corrected in the annotation GUI"):
        contact_accuracy.clip_accuracy(tmp_path)
    bad = corrected_clip / contact_accuracy.CONTACT_FOLDER / "3.json"
    bad.write_text('{"PSM1": null, "PSM2": 0}')
    with pytest.raises(ClipFormatError, match="3.json: PSM1 must be 0 or 1, got None"):
        contact_accuracy.clip_accuracy(corrected_clip)


def load_cli():
    spec = importlib.util.spec_from_file_location("contact_accuracy_cli", REPO / "nodes/contact_accuracy.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_cli_prints_the_report(corrected_clip, capsys):
    cli = load_cli()  # in-process: the exit-code test below runs it as a real process
    assert cli.main([str(corrected_clip)]) == 0
    out = capsys.readouterr().out
    assert "PSM1: accuracy 70.0 % over 10 frames" in out
    assert "contact     precision   60.0 %  recall   75.0 %  support 4" in out
    assert "all: accuracy 75.0 % over 20 frames" in out
    assert cli.main([str(corrected_clip), "--json", "--psms", "PSM2"]) == 0
    figures = json.loads(capsys.readouterr().out)
    assert figures["PSM2"]["classes"]["contact"] == {"precision": None, "recall": 0.0, "support": 2}
    assert figures["PSM2"]["confusion"]["corrected_1"] == {"sensor_1": 0, "sensor_0": 2}


def test_cli_error_is_one_line(tmp_path):
    result = run_cli(tmp_path / "none")
    assert result.returncode == 1
    assert result.stderr.strip().count("\n") == 0 and "contact_accuracy: error:" in result.stderr
