"""The annotation model without Qt: vocabulary, label edits with undo/redo, load/save rules."""
import hashlib
import json

import pytest

from annotate_clips import sensor_contact, write_clip
from conftest import REPO_ROOT, SHARED_DIR
from surgsync.annotate.document import AnnotationDocument, LabelError
from surgsync.annotate.labels import (CONTACT_TRACKS, GESTURE_TRACKS, PHASE_TRACK, STEP_TRACK, runs)
from surgsync.annotate.playback import Playback, frame_period_ns
from surgsync.annotate.settings import DEFAULTS_PATH
from surgsync.annotate.shortcuts import markdown_table
from surgsync.annotate.store import AnnotationStore
from surgsync.annotate.vocabulary import (DEFAULT_VOCABULARY_PATH, VocabularyError, load_vocabulary,
                                          parse_vocabulary)
from surgsync.clip import RawClip, validate_clip
from surgsync.params import load_defaults

VOCABULARY = load_vocabulary()
RELEASED = SHARED_DIR / "data" / "workflow_description.json"
# The released vocabulary's ids with a hash for each of its descriptions (not its words), shipped so
# that the check below runs everywhere, whether or not a copy of the released file is at hand.
RELEASED_IDS = REPO_ROOT / "test" / "data" / "released_workflow_ids.json"


def ids_of(doc):
    return {pid: (sorted(body.get("step", {})), sorted(body.get("gesture", {})))
            for pid, body in doc["phases"].items()}


def word_hash(text):
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def ids_without_words(released):
    """The fixture RELEASED_IDS holds, made from the released file."""
    return {pid: {"description_sha256": word_hash(body["description"]),
                  **{key: {item: word_hash(text) for item, text in body[key].items()}
                     for key in ("step", "gesture") if key in body}}
            for pid, body in released["phases"].items()}


def test_shipped_vocabulary_has_the_released_ids_in_its_own_words():
    fixture = json.loads(RELEASED_IDS.read_text())
    if RELEASED.exists():  # the fixture is what the released file gives (no skip where it is absent)
        released = json.loads(RELEASED.read_text())
        assert fixture["phases"] == ids_without_words(released), f"regenerate {RELEASED_IDS} (ids_without_words)"
        assert fixture["_task_routing"] == released["_task_routing"]
    shipped = json.loads(DEFAULT_VOCABULARY_PATH.read_text())
    assert ids_of(shipped) == ids_of(fixture)
    assert shipped["_task_routing"] == fixture["_task_routing"]
    for pid, body in fixture["phases"].items():
        assert word_hash(shipped["phases"][pid]["description"]) != body["description_sha256"], pid
        for key in ("step", "gesture"):
            for item, digest in body.get(key, {}).items():
                assert word_hash(shipped["phases"][pid][key][item]) != digest, (pid, key, item)


def test_vocabulary_keeps_leading_zeros_and_rejects_bad_shapes(tmp_path):
    assert "00" in VOCABULARY.steps_for("1") and "0" not in VOCABULARY.steps_for("1")
    assert VOCABULARY.task_of_phase("3") == "peg_transfer" and VOCABULARY.task_of_phase("0") is None
    with pytest.raises(VocabularyError, match="no non-empty 'phases'"):
        parse_vocabulary({"phase": {}})
    with pytest.raises(VocabularyError, match="'step' must map id strings"):
        parse_vocabulary({"phases": {"1": {"description": "x", "step": {"1": 3}}}})
    bad = tmp_path / "v.json"
    bad.write_text("{")
    with pytest.raises(VocabularyError, match="cannot read vocabulary"):
        load_vocabulary(bad)


def test_runs_are_maximal_and_inclusive():
    assert runs([None, None, "1", "1", "2"]) == [(0, 1, None), (2, 3, "1"), (4, 4, "2")]
    assert runs([]) == []


def test_steps_and_gestures_offered_are_those_of_the_phase_and_undo_restores():
    doc = AnnotationDocument(10, VOCABULARY)
    assert doc.valid_ids("step", 0, 3) == {}
    with pytest.raises(LabelError, match="label the phase"):
        doc.set_label(STEP_TRACK, 0, 3, "11")
    assert doc.set_label(PHASE_TRACK, 0, 5, "1")
    assert list(doc.valid_ids("step", 0, 5)) == list(VOCABULARY.steps_for("1"))
    doc.set_label(STEP_TRACK, 2, 4, "12")
    doc.set_label(GESTURE_TRACKS[0], 2, 3, "6")
    with pytest.raises(LabelError, match="not valid in phase '1'"):
        doc.set_label(STEP_TRACK, 0, 1, "31")
    # a new phase clears the steps/gestures it does not allow, in the same (undoable) edit
    doc.set_label(PHASE_TRACK, 3, 3, "3")
    assert doc.values(STEP_TRACK)[2:5] == ["12", None, "12"]
    assert doc.values(GESTURE_TRACKS[0])[2:4] == ["6", None]
    assert doc.valid_ids("step", 2, 3) == {}   # phases 1 and 3 share no step id
    assert doc.undo().startswith("phase 3")
    assert doc.values(STEP_TRACK)[2:5] == ["12", "12", "12"] and doc.value(GESTURE_TRACKS[0], 3) == "6"
    assert doc.redo().startswith("phase 3") and doc.value(STEP_TRACK, 3) is None
    assert not doc.set_label(PHASE_TRACK, 3, 3, "3")  # no change, no edit


def test_toggle_contact_over_a_range():
    doc = AnnotationDocument(6, VOCABULARY, values={"contact.PSM1": [0, 1, 1, 0, 0, 0]})
    doc.toggle_contact("PSM1", 1, 2)
    assert doc.values(CONTACT_TRACKS[0]) == [0, 0, 0, 0, 0, 0]
    doc.toggle_contact("PSM1", 0, 3)
    assert doc.values(CONTACT_TRACKS[0]) == [1, 1, 1, 1, 0, 0]
    doc.undo()
    doc.undo()
    assert doc.values(CONTACT_TRACKS[0]) == [0, 1, 1, 0, 0, 0] and not doc.can_undo


def test_meta_fields_take_released_vocabulary_and_ranges():
    doc = AnnotationDocument(50, VOCABULARY)
    doc.set_meta("operator_skill_level", "Expert")
    doc.set_meta("tool.PSM2", "Curved_Scissors")
    with pytest.raises(LabelError, match="not in the released vocabulary"):
        doc.set_meta("case_type", "Porcine")
    doc.add_meta_range("failure", 30, 20)
    doc.add_meta_range("recovery", 31, 40)
    assert doc.meta["failure"] == [[20, 30]] and doc.meta["tool"] == {"PSM1": None, "PSM2": "Curved_Scissors"}
    assert doc.remove_meta_range("failure", 25) and doc.meta["failure"] == []
    doc.undo()
    assert doc.meta["failure"] == [[20, 30]]


def test_save_writes_changed_frames_and_keeps_the_sensor_labels_once(tmp_path):
    clip = write_clip(tmp_path, frames=12)
    store = AnnotationStore.load(clip, VOCABULARY)
    assert store.problems == [] and not store.has_unsaved_changes
    store.document.toggle_contact("PSM1", 5, 6)        # sensor said contact, the annotator says none
    store.document.set_label(PHASE_TRACK, 0, 11, "3")
    store.document.set_label(STEP_TRACK, 0, 4, "31")
    written = store.save()
    assert written == {"contact_detection": 2, "phase": 12, "step": 5}
    raw = RawClip(clip)
    assert [raw.contact(i)["PSM1"] for i in range(12)] == [0] * 7 + [1, 1, 1, 0, 0]
    backup = clip / "annotation/contact_detection_sensor"
    assert sorted(int(p.stem) for p in backup.iterdir()) == list(range(12))
    assert all(json.loads((backup / f"{i}.json").read_text()) == sensor_contact(i) for i in range(12))
    assert validate_clip(clip) == []
    # a second correction leaves the sensor backup as it was
    store.document.toggle_contact("PSM2", 0, 0)
    assert store.save() == {"contact_detection": 1}
    assert json.loads((backup / "0.json").read_text()) == {"PSM1": 0, "PSM2": 0}
    assert store.save() == {}


def test_malformed_files_are_reported_read_only_and_left_untouched(tmp_path):
    clip = write_clip(tmp_path, frames=8)
    bad = clip / "annotation/phase/3.json"
    bad.write_text('{"phase": "None"}')
    (clip / "annotation/step/6.json").unlink()
    store = AnnotationStore.load(clip, VOCABULARY)
    text = "\n".join(str(p) for p in store.problems)
    assert "annotation/phase: 1 malformed (3.json:" in text and "'None'" in text
    assert "annotation/step: 1 missing (6.json is missing)" in text
    assert store.unreadable_kinds() == ["phase", "step"]
    with pytest.raises(LabelError, match="could not be read"):
        store.document.set_label(PHASE_TRACK, 0, 1, "1")
    store.document.toggle_contact("PSM2", 0, 1)
    assert store.save() == {"contact_detection": 2}
    assert bad.read_text() == '{"phase": "None"}' and not (clip / "annotation/step/6.json").exists()
    # started empty: the unreadable file is copied aside before the new labels replace it
    store.start_empty("phase")
    store.document.set_label(PHASE_TRACK, 0, 7, "2")
    assert store.save()["phase"] == 8
    assert json.loads(bad.read_text()) == {"phase": "2"}
    assert (clip / "annotation/unreadable/phase/3.json").read_text() == '{"phase": "None"}'


def test_missing_meta_data_is_a_problem_until_started_empty(tmp_path):
    clip = write_clip(tmp_path, frames=3)
    (clip / "meta_data.json").write_text('{"operator_skill_level": "Guru"}')
    store = AnnotationStore.load(clip, VOCABULARY)
    assert [str(p) for p in store.problems] == [
        "meta_data.json: skill level 'Guru' is not in the released vocabulary "
        "['Expert', 'Intermediate', 'Novice', 'Others']"]
    store.document.meta["case_type"] = "Clinical"  # what a buggy caller might do: still not written
    assert store.save() == {} and "Guru" in (clip / "meta_data.json").read_text()
    store.start_empty("meta_data")
    store.document.set_meta("case_type", "Clinical")
    assert store.save() == {"meta_data": 1}
    assert json.loads((clip / "meta_data.json").read_text())["case_type"] == "Clinical"


def test_playback_speed_and_clamping(tmp_path):
    clip = RawClip(write_clip(tmp_path, frames=5, images=False))
    period_ns = frame_period_ns(clip)
    assert period_ns == 33_333_333
    playback = Playback(len(clip), period_ns)
    assert playback.interval_ms() == 33
    playback.set_speed(2.0)
    assert playback.interval_ms() == 17
    playback.set_speed(0.5)
    assert playback.interval_ms() == 67
    assert playback.step(-3) == 0 and playback.step(99) == 4 and playback.at_end()
    with pytest.raises(ValueError):
        playback.set_speed(4.0)


def test_annotation_doc_lists_every_shortcut_and_option():
    doc = (REPO_ROOT / "docs" / "annotation.md").read_text()
    section = doc[doc.index("<!-- section:annotate -->"):doc.index("<!-- /section:annotate -->")]
    assert markdown_table() in section
    for name, default in load_defaults(DEFAULTS_PATH).items():
        assert f"| `--{name.replace('_', '-')}` | `{json.dumps(default)}` |" in section, name
    assert "](images/annotate.png)" in section  # the screenshot, relative to docs/
    assert (REPO_ROOT / "docs" / "images" / "annotate.png").is_file()


def test_missing_folder_and_null_records_are_reported(tmp_path):
    clip = write_clip(tmp_path, frames=4)
    for path in (clip / "annotation/step").iterdir():
        path.unlink()
    (clip / "annotation/step").rmdir()
    (clip / "annotation/contact_detection/2.json").write_text("null")
    store = AnnotationStore.load(clip, VOCABULARY)
    assert [str(p) for p in store.problems] == [
        "annotation/contact_detection: 1 malformed (2.json: must be an object {\"PSM1\": 0|1, \"PSM2\": 0|1})",
        "annotation/step: 4 missing (the folder annotation/step/ does not exist)"]
    store.start_empty("step")
    store.document.set_label(PHASE_TRACK, 0, 3, "4")   # phase labels were readable
    store.document.set_label(STEP_TRACK, 1, 1, "41")
    assert store.save() == {"phase": 4, "step": 4}
    assert [RawClip(clip).step(i) for i in range(4)] == [None, "41", None, None]
    assert (clip / "annotation/contact_detection/2.json").read_text() == "null"


def test_an_edit_made_while_a_save_is_written_is_saved_next_time(tmp_path):
    clip = write_clip(tmp_path, frames=6)
    store = AnnotationStore.load(clip, VOCABULARY)
    store.document.set_label(PHASE_TRACK, 0, 5, "3")
    plan = store.prepare_save()
    store.document.set_label(PHASE_TRACK, 2, 3, "4")      # the user goes on while the plan is written
    plan.write()
    store.commit(plan)
    assert [RawClip(clip).phase(i) for i in range(6)] == ["3"] * 6
    assert store.has_unsaved_changes
    assert store.save() == {"phase": 2}
    assert [RawClip(clip).phase(i) for i in range(6)] == ["3", "3", "4", "4", "3", "3"]
