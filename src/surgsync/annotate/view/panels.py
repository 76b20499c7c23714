"""The annotation window's panels: the transport bar under the frame and the side panel with the
labels at the cursor, the meta data fields and the vocabulary. They hold widgets and draw state;
the window connects their signals to its actions."""
from __future__ import annotations

import html
import pathlib
from typing import Any, Callable, Dict, Mapping, Optional, Tuple

from PyQt5 import QtCore, QtWidgets

from ..document import META_FIELDS, meta_get
from ..labels import CONTACT_TRACKS, GESTURE, GESTURE_TRACKS, META_KIND, PHASE, PHASE_TRACK, STEP, STEP_TRACK
from ..playback import SPEEDS


class TransportBar(QtWidgets.QWidget):
    """Play/pause, speed, the frame number field, the scrubber and the position readout."""

    def __init__(self, frame_count: int, parent=None):
        super().__init__(parent)
        row = QtWidgets.QHBoxLayout(self)
        row.setContentsMargins(0, 0, 0, 0)   # laid out as a row of the window's column, not a box
        self.play_button = QtWidgets.QPushButton("Play")
        self.speed_combo = QtWidgets.QComboBox()
        for speed in SPEEDS:
            self.speed_combo.addItem(f"{speed:g}x", speed)
        self.speed_combo.setCurrentIndex(SPEEDS.index(1.0))
        self.frame_spin = QtWidgets.QSpinBox()
        self.frame_spin.setRange(0, frame_count - 1)
        self.frame_spin.setKeyboardTracking(False)
        self.scrubber = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.scrubber.setRange(0, frame_count - 1)
        self.position_label = QtWidgets.QLabel()
        self.position_label.setMinimumWidth(260)
        # Keys belong to the window's shortcuts: only a click focuses these.
        for widget in (self.play_button, self.speed_combo, self.frame_spin):
            widget.setFocusPolicy(QtCore.Qt.ClickFocus)
        self.scrubber.setFocusPolicy(QtCore.Qt.NoFocus)
        row.addWidget(self.play_button)
        row.addWidget(self.speed_combo)
        row.addWidget(QtWidgets.QLabel("frame"))
        row.addWidget(self.frame_spin)
        row.addWidget(self.scrubber, 1)
        row.addWidget(self.position_label)

    def show_frame(self, frame: int) -> None:
        """Move scrubber and frame field to ``frame`` without their change signals (no seek loop)."""
        for widget in (self.scrubber, self.frame_spin):
            widget.blockSignals(True)
            widget.setValue(frame)
            widget.blockSignals(False)

    def show_position(self, frame: int, frame_count: int, time_s: float, speed: float) -> None:
        self.position_label.setText(f"{frame} / {frame_count - 1}   t = {time_s:.2f} s   {speed:g}x")


class LabelPanel(QtWidgets.QWidget):
    """The labels at the cursor, the meta_data.json fields and the vocabulary in use."""

    def __init__(self, on_meta_edited: Callable[[str, Any], None], on_choose_vocabulary: Callable[[], None],
                 parent=None):
        super().__init__(parent)
        column = QtWidgets.QVBoxLayout(self)
        self.cursor_info = QtWidgets.QLabel()
        self.cursor_info.setTextFormat(QtCore.Qt.RichText)
        self.cursor_info.setWordWrap(True)
        self.cursor_info.setAlignment(QtCore.Qt.AlignTop)
        column.addWidget(self.cursor_info, 1)
        column.addWidget(self._build_meta_box(on_meta_edited))
        vocabulary_row = QtWidgets.QHBoxLayout()
        self.vocabulary_label = QtWidgets.QLabel()
        self.vocabulary_label.setWordWrap(True)
        choose = QtWidgets.QPushButton("Vocabulary...")
        choose.setFocusPolicy(QtCore.Qt.NoFocus)
        choose.clicked.connect(on_choose_vocabulary)
        vocabulary_row.addWidget(self.vocabulary_label, 1)
        vocabulary_row.addWidget(choose)
        column.addLayout(vocabulary_row)
        column.addWidget(QtWidgets.QLabel("F1: keyboard shortcuts"))

    def _build_meta_box(self, on_meta_edited: Callable[[str, Any], None]) -> QtWidgets.QGroupBox:
        meta_box = QtWidgets.QGroupBox("meta_data.json")
        form = QtWidgets.QFormLayout(meta_box)
        self.meta_widgets: Dict[str, QtWidgets.QWidget] = {}
        for field, allowed in META_FIELDS.items():
            if allowed is None:
                widget = QtWidgets.QLineEdit()
                widget.editingFinished.connect(lambda f=field, w=widget: on_meta_edited(f, w.text()))
            else:
                widget = QtWidgets.QComboBox()
                widget.addItem("(none)", None)
                for value in allowed:
                    widget.addItem(value, value)
                widget.activated.connect(lambda i, f=field, w=widget: on_meta_edited(f, w.itemData(i)))
            widget.setFocusPolicy(QtCore.Qt.ClickFocus)
            self.meta_widgets[field] = widget
            form.addRow(field.replace("operator_", "").replace("_", " "), widget)
        self.ranges_label = QtWidgets.QLabel()
        self.ranges_label.setWordWrap(True)
        form.addRow("failure / recovery", self.ranges_label)
        return meta_box

    def show_meta(self, document) -> None:
        """The document's meta data in the fields; disabled while meta_data.json could not be read."""
        editable = document.is_editable(META_KIND)
        for field, widget in self.meta_widgets.items():
            value = meta_get(document.meta, field)
            widget.blockSignals(True)
            if isinstance(widget, QtWidgets.QLineEdit):
                widget.setText("" if value is None else str(value))
            else:
                index = widget.findData(value)
                if index < 0:   # a value outside the vocabulary (read-only meta data): show it as is
                    widget.addItem(str(value), value)
                    index = widget.count() - 1
                widget.setCurrentIndex(index)
            widget.setEnabled(editable)
            widget.blockSignals(False)
        parts = [f"{key} {start}..{end}" for key in ("failure", "recovery")
                 for start, end in document.meta.get(key) or []]
        self.ranges_label.setText(", ".join(parts) if parts else "none (F / R mark the selection)")

    def show_vocabulary(self, source: str) -> None:
        self.vocabulary_label.setText(f"vocabulary: {pathlib.Path(source).name}")
        self.vocabulary_label.setToolTip(source)

    def show_cursor(self, document, jaw_series: Mapping[str, Any], frame: int,
                    selection: Optional[Tuple[int, int]]) -> None:
        self.cursor_info.setText(cursor_info_html(document, jaw_series, frame, selection))


def _info_line(name: str, value, text: str) -> str:
    shown = "—" if value is None else html.escape(str(value))
    meaning = f"<br><span style='color:#555'>{html.escape(text)}</span>" if text else ""
    return f"<p style='margin:0 0 4px 0'><b>{html.escape(name)}</b>&nbsp; {shown}{meaning}</p>"


def cursor_info_html(document, jaw_series: Mapping[str, Any], frame: int,
                     selection: Optional[Tuple[int, int]]) -> str:
    """Every label of ``frame`` with its meaning in the vocabulary, the jaw angles and the selection."""
    vocabulary = document.vocabulary
    phase = document.value(PHASE_TRACK, frame)
    rows = [_info_line(f"contact {t.arm}", document.value(t, frame), "") for t in CONTACT_TRACKS]
    task = vocabulary.task_of_phase(phase)
    rows.append(_info_line("phase", phase, (vocabulary.describe(PHASE, phase) + (f" (task {task})" if task else ""))
                           if phase else ""))
    step = document.value(STEP_TRACK, frame)
    rows.append(_info_line("step", step, vocabulary.describe(STEP, step, phase) if step else ""))
    for track in GESTURE_TRACKS:
        gesture = document.value(track, frame)
        rows.append(_info_line(track.name, gesture, vocabulary.describe(GESTURE, gesture, phase) if gesture else ""))
    for arm, series in jaw_series.items():
        value = series[frame]
        rows.append(_info_line(f"jaw {arm}", f"{value:.3f} rad" if value == value else None, ""))  # NaN: not read yet
    if selection is None:
        shown = "none"
    else:
        start, end = selection
        shown = f"{start}..{end} ({end - start + 1} frames)"
    return "".join(rows) + f"<p><b>selection</b>&nbsp; {shown}</p>"
