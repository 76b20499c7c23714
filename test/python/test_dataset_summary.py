"""dataset_summary: the paper's Table I from clips with known meta data, durations and phases."""
import csv
import json

import pytest

import clip_factory as factory
from surgsync import dataset_summary


def _set_meta(clip, **fields):
    meta = json.loads((clip / "meta_data.json").read_text())
    meta.update(fields)
    (clip / "meta_data.json").write_text(json.dumps(meta))


def test_table_counts_clips_frames_and_duration_per_grouping(tmp_path):
    a = factory.make_clip(tmp_path, frames=4)
    b = factory.make_clip(tmp_path, frames=6)
    _set_meta(a, user_id="1", operator_skill_level="Novice", case_type="Ex-vivo", task="suturing")
    _set_meta(b, user_id="2", operator_skill_level="Expert", case_type="Ex-vivo")  # task from its phases
    clips = dataset_summary.summarize_root(tmp_path)
    by_path = {c.path: c for c in clips}
    assert by_path[a].frames == 4 and by_path[b].frames == 6
    assert by_path[a].duration_s == pytest.approx(4 * factory.PERIOD_NS / 1e9)
    assert by_path[b].task == "peg_transfer"  # make_clip labels phase "3" on every frame but the first
    rows = {(r["grouping"], r["value"]): r for r in dataset_summary.table_rows(clips)}
    assert rows[("case_type", "Ex-vivo")]["clips"] == 2 and rows[("case_type", "Ex-vivo")]["users"] == 2
    assert rows[("skill_level", "Novice")]["frames"] == 4
    assert rows[("task", "suturing")]["clips"] == 1
    assert rows[("total", "all")]["frames"] == 10
    assert rows[("total", "all")]["duration_min"] == pytest.approx(10 * factory.PERIOD_NS / 1e9 / 60, abs=1e-3)


def test_cli_writes_csv_and_plot_and_errors_are_one_line(tmp_path, capsys):
    factory.make_clip(tmp_path, frames=3)
    assert dataset_summary.main([str(tmp_path)]) == 0
    out = tmp_path / "dataset_summary"
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert rows[-1]["grouping"] == "total" and rows[-1]["clips"] == "1"
    assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "total" in capsys.readouterr().out
    assert dataset_summary.main([str(tmp_path / "empty")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("dataset_summary: error:") and err.count("\n") == 1
