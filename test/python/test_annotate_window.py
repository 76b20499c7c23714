"""The annotation window driven through its real widgets, offscreen, by keyboard and mouse."""
import json
import os
import re
import time

import pytest

os.environ["QT_QPA_PLATFORM"] = "offscreen"
from PyQt5 import QtCore, QtWidgets  # noqa: E402
from PyQt5.QtTest import QTest  # noqa: E402

from annotate_clips import jaw_rad, sensor_contact, write_clip  # noqa: E402
from surgsync.annotate.labels import STEP_TRACK  # noqa: E402
from surgsync.annotate.settings import parse_settings  # noqa: E402
from surgsync.annotate.shortcuts import SHORTCUTS  # noqa: E402
from surgsync.annotate.store import AnnotationStore  # noqa: E402
from surgsync.annotate.view.overlays import NONE_ITEM_TEXT  # noqa: E402
from surgsync.annotate.view.window import AnnotationWindow  # noqa: E402
from surgsync.annotate.vocabulary import load_vocabulary  # noqa: E402
from surgsync.clip import validate_clip  # noqa: E402

Qt = QtCore.Qt
VOCABULARY = load_vocabulary()
UNPADDED = re.compile(r"^(0|[1-9][0-9]*)\.json$")


@pytest.fixture(scope="module")
def app():
    return QtWidgets.QApplication.instance() or QtWidgets.QApplication(["test_annotate_window"])


@pytest.fixture
def open_window(app):
    windows = []

    def opener(clip, *options):
        settings = parse_settings([str(clip), "--autosave-interval-s", "0", "--prefetch-threads", "1", *options])
        window = AnnotationWindow(AnnotationStore.load(clip, VOCABULARY), settings)
        window.show()
        QtWidgets.QApplication.setActiveWindow(window)
        window.activateWindow()
        app.processEvents()
        windows.append(window)
        return window

    yield opener
    for window in windows:
        window.shutdown()
        window.deleteLater()
    app.processEvents()


def press(window, key, modifier=Qt.NoModifier, times=1):
    for _ in range(times):
        target = QtWidgets.QApplication.focusWidget() or window
        QTest.keyClick(target, key, modifier)


def type_text(window, text):
    QTest.keyClicks(QtWidgets.QApplication.focusWidget() or window, text)


def go_to(window, frame):
    press(window, Qt.Key_G)
    assert QtWidgets.QApplication.focusWidget() is window.frame_spin.lineEdit() or window.frame_spin.hasFocus()
    type_text(window, str(frame))
    press(window, Qt.Key_Return)
    assert window.cursor == frame


def select(window, start, end):
    go_to(window, start)
    press(window, Qt.Key_I)
    go_to(window, end)
    press(window, Qt.Key_O)
    assert window.span() == (start, end)


def pick(window, key, typed):
    """Open a label picker with ``key``; return the ids it offers, then type ``typed`` and Enter."""
    press(window, key)
    assert window.picker.isVisible()
    offered = window.picker.offered_ids()
    type_text(window, typed)
    press(window, Qt.Key_Return)
    assert not window.picker.isVisible()
    return offered


def save(window):
    press(window, Qt.Key_S, Qt.ControlModifier)
    assert window.wait_for_save()


def read(clip, folder):
    folder = clip / folder
    names = sorted(p.name for p in folder.iterdir())
    assert all(UNPADDED.match(n) for n in names), names
    return {int(n.split(".")[0]): json.loads((folder / n).read_text()) for n in names}


def test_keyboard_labelling_undo_and_save_write_valid_files(tmp_path, open_window):
    clip = write_clip(tmp_path, frames=30)
    window = open_window(clip)
    assert window.wait_for_frame()
    press(window, Qt.Key_Right, times=2)
    assert window.cursor == 2

    select(window, 0, 29)
    offered = pick(window, Qt.Key_P, "3")
    assert offered == [None] + list(VOCABULARY.phases)
    select(window, 15, 29)
    pick(window, Qt.Key_P, "1")
    press(window, Qt.Key_Escape)

    select(window, 0, 4)
    offered = pick(window, Qt.Key_S, "31")
    assert offered == [None] + list(VOCABULARY.steps_for("3"))
    select(window, 15, 20)
    offered = pick(window, Qt.Key_S, "0")            # "0" is not an id of phase 1: the first match, "00"
    assert "00" in offered and "31" not in offered
    offered = pick(window, Qt.Key_A, "2")             # exact id "2", not "2x"
    assert offered == [None] + list(VOCABULARY.gestures_for("1"))
    press(window, Qt.Key_Q)                             # PSM1 contact on 15..20 (the sensor said none)

    select(window, 3, 16)                               # spans phases 3 and 1: no common step id
    press(window, Qt.Key_S)
    assert not window.picker.isVisible() and "no step ids" in window.statusBar().currentMessage()
    press(window, Qt.Key_Escape)

    go_to(window, 7)                                    # sensor: PSM1 in contact on 5..9
    press(window, Qt.Key_Q)
    assert window.document.value(window.timeline.rows[0].track, 7) == 0
    press(window, Qt.Key_W)
    press(window, Qt.Key_Z, Qt.ControlModifier)
    press(window, Qt.Key_Z, Qt.ControlModifier | Qt.ShiftModifier)
    press(window, Qt.Key_Z, Qt.ControlModifier)         # PSM2 correction undone, PSM1 kept

    select(window, 22, 25)
    press(window, Qt.Key_F)
    skill = window.meta_widgets["operator_skill_level"]
    skill.setCurrentIndex(skill.findData("Expert"))
    skill.activated.emit(skill.currentIndex())
    save(window)
    assert "saved" in window.statusBar().currentMessage()

    phases = read(clip, "annotation/phase")
    steps = read(clip, "annotation/step")
    gestures = read(clip, "annotation/gesture")
    contact = read(clip, "annotation/contact_detection")
    assert [phases[i]["phase"] for i in range(30)] == ["3"] * 15 + ["1"] * 15
    assert [steps[i]["step"] for i in range(30)] == ["31"] * 5 + [None] * 10 + ["00"] * 6 + [None] * 9
    for i in range(30):
        assert steps[i]["step"] is None or steps[i]["step"] in VOCABULARY.steps_for(phases[i]["phase"])
    assert sorted(gestures) == list(range(15, 21))
    assert all(g == {"gesture": {"PSM1": "2", "PSM2": None}} for g in gestures.values())
    assert all(set(c) == {"PSM1", "PSM2"} and all(v in (0, 1) for v in c.values()) for c in contact.values())
    assert [contact[i]["PSM1"] for i in range(30)] == [int(5 <= i <= 9 and i != 7 or 15 <= i <= 20)
                                                       for i in range(30)]
    assert all(contact[i]["PSM2"] == 0 for i in range(30))
    assert read(clip, "annotation/contact_detection_sensor") == {i: sensor_contact(i) for i in range(30)}
    meta = json.loads((clip / "meta_data.json").read_text())
    assert meta["failure"] == [[22, 25]] and meta["operator_skill_level"] == "Expert" and meta["user_id"] == "7"
    assert meta["task"] == "peg_transfer"   # keys of surgsync's own are kept
    assert validate_clip(clip) == []
    assert not window.store.has_unsaved_changes and not window.windowTitle().endswith("*")


def test_malformed_file_is_reported_and_left_untouched(tmp_path, open_window):
    clip = write_clip(tmp_path, frames=10)
    broken = clip / "annotation/step/4.json"
    broken.write_text('{"step": ')
    window = open_window(clip)
    assert window.banner.isVisible()
    assert "annotation/step: 1 malformed (4.json:" in window.banner.labels["step"].text()
    select(window, 0, 9)
    pick(window, Qt.Key_P, "2")
    press(window, Qt.Key_S)
    assert not window.picker.isVisible() and "could not be read" in window.statusBar().currentMessage()
    save(window)
    assert broken.read_text() == '{"step": '
    assert json.loads((clip / "annotation/step/0.json").read_text()) == {"step": None}
    assert all(p["phase"] == "2" for p in read(clip, "annotation/phase").values())

    QTest.mouseClick(window.banner.buttons["step"], Qt.LeftButton)
    assert window.banner.buttons["step"].isHidden()
    pick(window, Qt.Key_S, "23")
    save(window)
    assert read(clip, "annotation/step") == {i: {"step": "23"} for i in range(10)}
    assert (clip / "annotation/unreadable/step/4.json").read_text() == '{"step": '
    assert validate_clip(clip) == []


def test_playback_speed_pause_and_timelines(tmp_path, open_window, app):
    clip = write_clip(tmp_path, frames=40)
    window = open_window(clip)
    press(window, Qt.Key_3)
    assert window.playback.speed == 2.0 and window.play_timer.interval() == 17
    press(window, Qt.Key_Space)
    deadline = time.monotonic() + 20.0
    while window.cursor < 5 and time.monotonic() < deadline:
        app.processEvents(QtCore.QEventLoop.AllEvents, 20)
    press(window, Qt.Key_Space)
    stopped_at = window.cursor
    assert stopped_at >= 5 and not window.playback.playing
    QTest.qWait(100)
    assert window.cursor == stopped_at
    press(window, Qt.Key_1)
    assert window.playback.speed == 0.5

    assert window.series.wait(20.0)
    assert [round(window.series.series["PSM2"][i], 9) for i in range(40)] == \
        [round(jaw_rad("PSM2", i), 9) for i in range(40)]
    # clicking on the timeline moves the cursor to the frame under the mouse
    timeline = window.timeline
    x = int(timeline.x_of(30.5))
    QTest.mouseClick(timeline, Qt.LeftButton, Qt.NoModifier, QtCore.QPoint(x, 10))
    assert window.cursor == 30
    QTest.mouseClick(timeline, Qt.LeftButton, Qt.ShiftModifier, QtCore.QPoint(int(timeline.x_of(10.5)), 10))
    assert window.span() == (10, 10)
    press(window, Qt.Key_End)
    assert window.cursor == 39 and window.scrubber.value() == 39


def test_help_overlay_lists_every_shortcut(tmp_path, open_window):
    window = open_window(write_clip(tmp_path, frames=3))
    press(window, Qt.Key_F1)
    assert window.help.isVisible()
    text = window.help.text.text()
    for shortcut in SHORTCUTS:
        assert shortcut.description in text
        assert all(key in text for key in shortcut.keys)
    press(window, Qt.Key_Escape)
    assert not window.help.isVisible()


def test_clearing_a_phase_with_the_picker_clears_its_steps(tmp_path, open_window):
    clip = write_clip(tmp_path, frames=6)
    window = open_window(clip)
    select(window, 0, 5)
    pick(window, Qt.Key_P, "4")
    pick(window, Qt.Key_S, "42")
    select(window, 2, 3)
    press(window, Qt.Key_P)
    assert window.picker.list.item(0).text() == NONE_ITEM_TEXT
    press(window, Qt.Key_Return)                  # the highlighted first entry: none
    assert window.document.values(STEP_TRACK) == ["42", "42", None, None, "42", "42"]
    press(window, Qt.Key_Z, Qt.ControlModifier)
    assert window.document.values(STEP_TRACK) == ["42"] * 6


def test_escape_cancels_the_picker_and_keeps_the_selection(tmp_path, open_window):
    window = open_window(write_clip(tmp_path, frames=8))
    select(window, 1, 6)
    press(window, Qt.Key_P)
    type_text(window, "2")
    press(window, Qt.Key_Escape)
    assert not window.picker.isVisible() and window.span() == (1, 6)
    assert window.document.values(window.timeline.rows[2].track) == [None] * 8
    press(window, Qt.Key_Escape)
    assert window.span() == (window.cursor, window.cursor) and window.mark_start is None


def test_offline_clip_with_every_camera_side_by_side(tmp_path, open_window):
    from annotate_clips import HEIGHT, WIDTH
    window = open_window(write_clip(tmp_path, frames=4, dataset="offline_sim"), "--all-cameras", "true")
    assert window.streams == ["left", "right"] and window.wait_for_frame()
    assert window.frame_view._array.shape == (HEIGHT, 2 * WIDTH, 3)
    press(window, Qt.Key_V)
    assert window.streams == ["left"] and window.wait_for_frame()
    assert window.frame_view._array.shape == (HEIGHT, WIDTH, 3)


def test_autosave_and_close_write_the_labels(tmp_path, open_window, app):
    clip = write_clip(tmp_path, frames=5)
    window = open_window(clip, "--autosave-interval-s", "0.2")
    press(window, Qt.Key_W)                                   # PSM2 contact on frame 0
    deadline = time.monotonic() + 20.0
    while window.store.has_unsaved_changes and time.monotonic() < deadline:
        app.processEvents(QtCore.QEventLoop.AllEvents, 50)
    assert json.loads((clip / "annotation/contact_detection/0.json").read_text()) == {"PSM1": 0, "PSM2": 1}
    press(window, Qt.Key_End)
    press(window, Qt.Key_R)                                   # recovery range on the last frame
    window.autosave_timer.stop()
    assert window.close()
    assert json.loads((clip / "meta_data.json").read_text())["recovery"] == [[4, 4]]


def test_another_vocabulary_file_changes_the_ids_offered(tmp_path, open_window):
    vocabulary = tmp_path / "lab_vocabulary.json"
    vocabulary.write_text(json.dumps({"phases": {"9": {"description": "knot practice",
                                                       "step": {"90": "tie"}, "gesture": {"7": "pull"}}}}))
    window = open_window(write_clip(tmp_path, frames=3))
    broken = tmp_path / "broken.json"
    broken.write_text('{"phases": []}')
    assert not window.use_vocabulary(broken) and "no non-empty 'phases'" in window.statusBar().currentMessage()
    assert window.use_vocabulary(vocabulary) and "lab_vocabulary.json" in window.vocabulary_label.text()
    assert pick(window, Qt.Key_P, "9") == [None, "9"]
    assert pick(window, Qt.Key_S, "90") == [None, "90"]
    assert window.document.value(STEP_TRACK, 0) == "90"
