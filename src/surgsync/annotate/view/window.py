"""The annotation window: frames, transport bar, timelines, label/metadata panel, shortcuts."""
from __future__ import annotations

import html
import pathlib
import threading
import time
from typing import Callable, Dict, Optional, Tuple

from PyQt5 import QtCore, QtGui, QtWidgets

from surgsync.clip import schema
from surgsync.clip.errors import ClipError

from ..document import META_FIELDS, LabelError, meta_get
from ..labels import (ARMS, CONTACT_TRACKS, GESTURE, GESTURE_TRACKS, META_KIND, PHASE, PHASE_TRACK, STEP,
                      STEP_TRACK, Track, file_of_track)
from ..playback import SPEEDS, Playback, frame_period_ns
from ..prefetch import FrameDecoder, FramePrefetcher, SeriesLoader
from ..settings import AnnotateSettings
from ..shortcuts import SHORTCUTS
from ..store import AnnotationStore
from ..vocabulary import VocabularyError, load_vocabulary
from .overlays import HelpOverlay, LabelPicker
from .timeline import TimelineWidget

JUMP_FRAMES = 10
PAGE_FRAMES = 100
STATUS_TIMEOUT_MS = 8000
JAW_REFRESH_MS = 400


class FrameView(QtWidgets.QWidget):
    """Paints the decoded RGB frame scaled to fit, aspect kept; a note while a frame decodes."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._array = None
        self._image: Optional[QtGui.QImage] = None
        self.note = ""
        self.setSizePolicy(QtWidgets.QSizePolicy.Expanding, QtWidgets.QSizePolicy.Expanding)
        self.setMinimumSize(320, 180)

    def set_frame(self, rgb) -> None:
        self._array = rgb   # QImage borrows the buffer: keep the array alive with it
        height, width = rgb.shape[:2]
        self._image = QtGui.QImage(rgb.data, width, height, 3 * width, QtGui.QImage.Format_RGB888)
        self.note = ""
        self.update()

    def set_note(self, note: str) -> None:
        self.note = note
        self.update()

    def paintEvent(self, event) -> None:
        painter = QtGui.QPainter(self)
        painter.fillRect(self.rect(), QtGui.QColor("#202020"))
        if self._image is not None:
            scaled = QtCore.QSize(self._image.width(), self._image.height())
            scaled.scale(self.size(), QtCore.Qt.KeepAspectRatio)
            target = QtCore.QRect(QtCore.QPoint(0, 0), scaled)
            target.moveCenter(self.rect().center())
            painter.setRenderHint(QtGui.QPainter.SmoothPixmapTransform)
            painter.drawImage(target, self._image)
        if self.note:
            painter.setPen(QtGui.QColor("#ffd060"))
            painter.drawText(self.rect().adjusted(8, 8, -8, -8), QtCore.Qt.AlignTop | QtCore.Qt.AlignLeft, self.note)
        painter.end()


class ProblemBanner(QtWidgets.QFrame):
    """What could not be read, each with a button that starts those labels empty."""

    def __init__(self, store: AnnotationStore, on_start_empty: Callable[[str], None], parent=None):
        super().__init__(parent)
        self.setStyleSheet("ProblemBanner { background: #fff1d6; border: 1px solid #d09030; }")
        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(8, 4, 8, 4)
        self.buttons: Dict[str, QtWidgets.QPushButton] = {}
        self.labels: Dict[str, QtWidgets.QLabel] = {}
        for problem in store.problems:
            row = QtWidgets.QHBoxLayout()
            label = QtWidgets.QLabel(f"{problem} — shown read-only; these files will not be written.")
            label.setWordWrap(True)
            button = QtWidgets.QPushButton(f"Start {problem.folder} labels empty")
            button.setFocusPolicy(QtCore.Qt.NoFocus)
            button.clicked.connect(lambda _=False, kind=problem.kind: on_start_empty(kind))
            row.addWidget(label, 1)
            row.addWidget(button)
            layout.addLayout(row)
            self.buttons[problem.kind] = button
            self.labels[problem.kind] = label
        self.setVisible(bool(store.problems))

    def mark_started_empty(self, kind: str, text: str) -> None:
        self.buttons[kind].hide()
        self.labels[kind].setText(text)


class AnnotationWindow(QtWidgets.QMainWindow):
    """One clip open for annotation; every frequent action has a shortcut (see shortcuts.py)."""

    frameDecoded = QtCore.pyqtSignal(int)
    saveFinished = QtCore.pyqtSignal(object, str)   # the SavePlan, and an error message ("" when written)

    def __init__(self, store: AnnotationStore, settings: AnnotateSettings, parent=None):
        super().__init__(parent)
        self.store = store
        self.document = store.document
        self.settings = settings
        clip = store.clip
        self.playback = Playback(self.document.frame_count, frame_period_ns(clip))
        self.mark_start: Optional[int] = None
        self.mark_end: Optional[int] = None
        self.available_streams = clip.streams() or ["left"]
        self.streams = list(self.available_streams) if settings.all_cameras else ["left"]
        self.prefetcher: Optional[FramePrefetcher] = None
        self.series = SeriesLoader(clip, schema.CONTACT_ARMS, self.document.frame_count)
        self._pending_track: Optional[Track] = None
        self._save_thread: Optional[threading.Thread] = None
        self._build_widgets()
        self._bind_shortcuts()
        self.frameDecoded.connect(self._on_frame_decoded)
        self.saveFinished.connect(self._on_save_finished)
        self.document.subscribe(self._on_document_changed)
        self._restart_prefetch()
        self.play_timer = QtCore.QTimer(self)
        self.play_timer.setTimerType(QtCore.Qt.PreciseTimer)
        self.play_timer.timeout.connect(self._on_play_tick)
        self.play_timer.setInterval(self.playback.interval_ms())
        self.autosave_timer = QtCore.QTimer(self)
        self.autosave_timer.timeout.connect(self.autosave)
        if settings.autosave_interval_s > 0:
            self.autosave_timer.start(int(settings.autosave_interval_s * 1000))
        self.jaw_timer = QtCore.QTimer(self)
        self.jaw_timer.timeout.connect(self._on_jaw_progress)
        self.jaw_timer.start(JAW_REFRESH_MS)
        self.seek(0)
        self._refresh_meta_widgets()
        self._refresh_vocabulary_label()
        self._refresh_title()
        self.resize(1280, 860)

    # --- construction ----------------------------------------------------------------------------
    def _build_widgets(self) -> None:
        central = QtWidgets.QWidget()
        layout = QtWidgets.QVBoxLayout(central)
        layout.setContentsMargins(6, 6, 6, 6)
        self.banner = ProblemBanner(self.store, self.start_empty)
        self.frame_view = FrameView()
        layout.addWidget(self.banner)
        layout.addWidget(self.frame_view, 1)

        transport = QtWidgets.QHBoxLayout()
        self.play_button = QtWidgets.QPushButton("Play")
        self.play_button.clicked.connect(self.play_pause)
        self.speed_combo = QtWidgets.QComboBox()
        for speed in SPEEDS:
            self.speed_combo.addItem(f"{speed:g}x", speed)
        self.speed_combo.setCurrentIndex(SPEEDS.index(1.0))
        self.speed_combo.activated.connect(lambda i: self._set_speed(SPEEDS[i]))
        self.frame_spin = QtWidgets.QSpinBox()
        self.frame_spin.setRange(0, self.document.frame_count - 1)
        self.frame_spin.setKeyboardTracking(False)
        self.frame_spin.editingFinished.connect(self._on_frame_entered)
        self.scrubber = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.scrubber.setRange(0, self.document.frame_count - 1)
        self.scrubber.valueChanged.connect(self._on_scrub)
        self.position_label = QtWidgets.QLabel()
        self.position_label.setMinimumWidth(260)
        for widget in (self.play_button, self.speed_combo, self.frame_spin):
            widget.setFocusPolicy(QtCore.Qt.ClickFocus)
        self.scrubber.setFocusPolicy(QtCore.Qt.NoFocus)
        transport.addWidget(self.play_button)
        transport.addWidget(self.speed_combo)
        transport.addWidget(QtWidgets.QLabel("frame"))
        transport.addWidget(self.frame_spin)
        transport.addWidget(self.scrubber, 1)
        transport.addWidget(self.position_label)
        layout.addLayout(transport)

        self.timeline = TimelineWidget(self.document, self.series.series)
        self.timeline.frameRequested.connect(self.seek)
        self.timeline.rangeSelected.connect(self._on_range_selected)
        layout.addWidget(self.timeline)
        central.setFocusPolicy(QtCore.Qt.StrongFocus)
        self.setCentralWidget(central)
        self.centralWidget().setFocus()

        self.setStatusBar(QtWidgets.QStatusBar())
        self._build_side_panel()
        self.picker = LabelPicker(self.centralWidget())
        self.picker.picked.connect(self._on_label_picked)
        self.picker.cancelled.connect(self._return_focus)
        self.help = HelpOverlay(self.centralWidget())

    def _build_side_panel(self) -> None:
        panel = QtWidgets.QWidget()
        column = QtWidgets.QVBoxLayout(panel)
        self.cursor_info = QtWidgets.QLabel()
        self.cursor_info.setTextFormat(QtCore.Qt.RichText)
        self.cursor_info.setWordWrap(True)
        self.cursor_info.setAlignment(QtCore.Qt.AlignTop)
        column.addWidget(self.cursor_info, 1)
        meta_box = QtWidgets.QGroupBox("meta_data.json")
        form = QtWidgets.QFormLayout(meta_box)
        self.meta_widgets: Dict[str, QtWidgets.QWidget] = {}
        for field, allowed in META_FIELDS.items():
            if allowed is None:
                widget = QtWidgets.QLineEdit()
                widget.editingFinished.connect(lambda f=field, w=widget: self._on_meta_edited(f, w.text()))
            else:
                widget = QtWidgets.QComboBox()
                widget.addItem("(none)", None)
                for value in allowed:
                    widget.addItem(value, value)
                widget.activated.connect(lambda i, f=field, w=widget: self._on_meta_edited(f, w.itemData(i)))
            widget.setFocusPolicy(QtCore.Qt.ClickFocus)
            self.meta_widgets[field] = widget
            form.addRow(field.replace("operator_", "").replace("_", " "), widget)
        self.ranges_label = QtWidgets.QLabel()
        self.ranges_label.setWordWrap(True)
        form.addRow("failure / recovery", self.ranges_label)
        column.addWidget(meta_box)
        vocabulary_row = QtWidgets.QHBoxLayout()
        self.vocabulary_label = QtWidgets.QLabel()
        self.vocabulary_label.setWordWrap(True)
        choose = QtWidgets.QPushButton("Vocabulary...")
        choose.setFocusPolicy(QtCore.Qt.NoFocus)
        choose.clicked.connect(self._choose_vocabulary)
        vocabulary_row.addWidget(self.vocabulary_label, 1)
        vocabulary_row.addWidget(choose)
        column.addLayout(vocabulary_row)
        column.addWidget(QtWidgets.QLabel("F1: keyboard shortcuts"))
        dock = QtWidgets.QDockWidget("labels at the cursor", self)
        dock.setFeatures(QtWidgets.QDockWidget.NoDockWidgetFeatures)
        dock.setWidget(panel)
        dock.setMinimumWidth(300)
        dock.setMaximumWidth(380)
        self.addDockWidget(QtCore.Qt.RightDockWidgetArea, dock)

    def _bind_shortcuts(self) -> None:
        self.shortcut_actions: Dict[str, QtWidgets.QAction] = {}
        for shortcut in SHORTCUTS:
            action = QtWidgets.QAction(shortcut.description, self)
            action.setShortcuts([QtGui.QKeySequence(k) for k in shortcut.keys])
            action.setShortcutContext(QtCore.Qt.WindowShortcut)
            action.triggered.connect(getattr(self, shortcut.action))
            self.addAction(action)
            self.shortcut_actions[shortcut.action] = action

    # --- frames and playback ---------------------------------------------------------------------
    def _restart_prefetch(self) -> None:
        if self.prefetcher is not None:
            self.prefetcher.close()
        decoder = FrameDecoder(self.store.clip, self.streams, self.settings.display_height_px)
        self.prefetcher = FramePrefetcher(decoder, self.document.frame_count,
                                          ahead=self.settings.prefetch_ahead_frames,
                                          threads=self.settings.prefetch_threads,
                                          on_ready=self.frameDecoded.emit,
                                          on_error=lambda frame, message: self.frameDecoded.emit(frame))

    @property
    def cursor(self) -> int:
        return self.playback.cursor

    def seek(self, frame: int) -> None:
        frame = self.playback.seek(frame)
        self.prefetcher.set_cursor(frame, 1)
        self._show_frame(frame)
        for widget, value in ((self.scrubber, frame), (self.frame_spin, frame)):
            widget.blockSignals(True)
            widget.setValue(value)
            widget.blockSignals(False)
        self.timeline.set_cursor(frame)
        self._refresh_selection()
        self._refresh_cursor_info()

    def _show_frame(self, frame: int) -> bool:
        image = self.prefetcher.get(frame)
        if image is not None:
            self.frame_view.set_frame(image)
            return True
        error = self.prefetcher.error(frame)
        self.frame_view.set_note(error or f"decoding frame {frame}...")
        return False

    def _on_frame_decoded(self, frame: int) -> None:
        if frame == self.cursor:
            self._show_frame(frame)

    def _on_play_tick(self) -> None:
        if self.playback.at_end():
            self.play_pause()
            return
        following = self.cursor + 1
        if self.prefetcher.get(following) is None and self.prefetcher.error(following) is None:
            return   # not decoded yet: hold this frame rather than skip one
        self.seek(following)

    def wait_for_frame(self, timeout_ms: int = 5000) -> bool:
        """Process events until the current frame is on screen (tests and the screenshot use it)."""
        deadline_s = time.monotonic() + timeout_ms / 1000.0
        while time.monotonic() < deadline_s:
            QtWidgets.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
            if self.prefetcher.get(self.cursor) is not None:
                self._show_frame(self.cursor)
                return True
        return False

    def play_pause(self) -> None:
        self.playback.playing = not self.playback.playing
        if self.playback.playing:
            if self.playback.at_end():
                self.seek(0)
            self.play_timer.start()
        else:
            self.play_timer.stop()
        self.play_button.setText("Pause" if self.playback.playing else "Play")

    def _set_speed(self, speed: float) -> None:
        self.playback.set_speed(speed)
        self.speed_combo.setCurrentIndex(SPEEDS.index(speed))
        self.play_timer.setInterval(self.playback.interval_ms())   # a running timer keeps going
        self._refresh_cursor_info()

    def speed_half(self) -> None:
        self._set_speed(0.5)

    def speed_normal(self) -> None:
        self._set_speed(1.0)

    def speed_double(self) -> None:
        self._set_speed(2.0)

    def step_forward(self) -> None:
        self.seek(self.cursor + 1)

    def step_back(self) -> None:
        self.seek(self.cursor - 1)

    def jump_forward(self) -> None:
        self.seek(self.cursor + JUMP_FRAMES)

    def jump_back(self) -> None:
        self.seek(self.cursor - JUMP_FRAMES)

    def page_forward(self) -> None:
        self.seek(self.cursor + PAGE_FRAMES)

    def page_back(self) -> None:
        self.seek(self.cursor - PAGE_FRAMES)

    def go_first(self) -> None:
        self.seek(0)

    def go_last(self) -> None:
        self.seek(self.document.frame_count - 1)

    def go_to_frame(self) -> None:
        self.frame_spin.setFocus()
        self.frame_spin.selectAll()

    def _on_frame_entered(self) -> None:
        self.seek(self.frame_spin.value())
        self._return_focus()

    def _on_scrub(self, value: int) -> None:
        self.seek(value)

    # --- selection -------------------------------------------------------------------------------
    def span(self) -> Tuple[int, int]:
        """The frames a label goes to: the selection, or the current frame."""
        if self.mark_start is None:
            return self.cursor, self.cursor
        end = self.mark_end if self.mark_end is not None else self.cursor
        return min(self.mark_start, end), max(self.mark_start, end)

    def _refresh_selection(self) -> None:
        self.timeline.set_selection(self.span() if self.mark_start is not None else None)

    def mark_in(self) -> None:
        self.mark_start, self.mark_end = self.cursor, None
        self._refresh_selection()

    def mark_out(self) -> None:
        if self.mark_start is None:
            self.mark_start = self.cursor
        self.mark_end = self.cursor
        self._refresh_selection()
        self._refresh_cursor_info()

    def _extend(self, frames: int) -> None:
        if self.mark_start is None:
            self.mark_start = self.cursor
        self.seek(self.cursor + frames)
        self.mark_end = self.cursor
        self._refresh_selection()
        self._refresh_cursor_info()

    def extend_forward(self) -> None:
        self._extend(1)

    def extend_back(self) -> None:
        self._extend(-1)

    def clear_selection(self) -> None:
        for overlay in (self.picker, self.help):   # Esc closes an open overlay first
            if overlay.isVisible():
                overlay.hide()
                self._pending_track = None
                self._return_focus()
                return
        self.mark_start = self.mark_end = None
        self._refresh_selection()
        self._refresh_cursor_info()

    def _on_range_selected(self, start: int, end: int) -> None:
        self.mark_start, self.mark_end = start, end
        self.seek(end)

    # --- labelling -------------------------------------------------------------------------------
    def _edit(self, action: Callable[[], bool]) -> None:
        try:
            if not action():
                self.statusBar().showMessage("nothing changed", STATUS_TIMEOUT_MS)
        except LabelError as err:
            self.statusBar().showMessage(str(err), STATUS_TIMEOUT_MS)
            QtWidgets.QApplication.beep()

    def toggle_contact_psm1(self) -> None:
        self._edit(lambda: self.document.toggle_contact(ARMS[0], *self.span()))

    def toggle_contact_psm2(self) -> None:
        self._edit(lambda: self.document.toggle_contact(ARMS[1], *self.span()))

    def _open_picker(self, track: Track) -> None:
        start, end = self.span()
        if not self.document.is_editable(file_of_track(track).kind):
            self.statusBar().showMessage(f"the {file_of_track(track).folder} files could not be read: start them "
                                         "empty (banner above) to label them", STATUS_TIMEOUT_MS)
            return
        options = self.document.valid_ids(track.kind, start, end)
        where = f"frame {start}" if start == end else f"frames {start}..{end}"
        if not options:
            phases = self.document.phases_in(start, end)
            reason = (f"label the phase of {where} first" if None in phases else
                      f"phase {', '.join(phases)} defines no {track.kind} ids valid on all of {where}")
            self.statusBar().showMessage(reason, STATUS_TIMEOUT_MS)
            return
        self._pending_track = track
        self.picker.open(f"<b>{track.name}</b> for {where}", list(options.items()))

    def label_phase(self) -> None:
        self._open_picker(PHASE_TRACK)

    def label_step(self) -> None:
        self._open_picker(STEP_TRACK)

    def label_gesture_psm1(self) -> None:
        self._open_picker(GESTURE_TRACKS[0])

    def label_gesture_psm2(self) -> None:
        self._open_picker(GESTURE_TRACKS[1])

    def _on_label_picked(self, label: Optional[str]) -> None:
        track, self._pending_track = self._pending_track, None
        self._return_focus()
        if track is not None:
            self._edit(lambda: self.document.set_label(track, *self.span(), label))

    # --- meta data -------------------------------------------------------------------------------
    def _on_meta_edited(self, field: str, value) -> None:
        if value != self._meta_value(field):
            self._edit(lambda: self.document.set_meta(field, value))
        self._refresh_meta_widgets()
        self._return_focus()

    def _meta_value(self, field: str):
        return meta_get(self.document.meta, field)

    def add_failure(self) -> None:
        self._edit(lambda: self.document.add_meta_range("failure", *self.span()))

    def add_recovery(self) -> None:
        self._edit(lambda: self.document.add_meta_range("recovery", *self.span()))

    def remove_failure(self) -> None:
        self._edit(lambda: self.document.remove_meta_range("failure", self.cursor))

    def remove_recovery(self) -> None:
        self._edit(lambda: self.document.remove_meta_range("recovery", self.cursor))

    def _refresh_meta_widgets(self) -> None:
        editable = self.document.is_editable(META_KIND)
        for field, widget in self.meta_widgets.items():
            value = self._meta_value(field)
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
                 for start, end in self.document.meta.get(key) or []]
        self.ranges_label.setText(", ".join(parts) if parts else "none (F / R mark the selection)")

    # --- undo, save ------------------------------------------------------------------------------
    def undo(self) -> None:
        text = self.document.undo()
        self.statusBar().showMessage(f"undone: {text}" if text else "nothing to undo", STATUS_TIMEOUT_MS)

    def redo(self) -> None:
        text = self.document.redo()
        self.statusBar().showMessage(f"redone: {text}" if text else "nothing to redo", STATUS_TIMEOUT_MS)

    def save(self) -> None:
        """Write the changed labels in a background thread (the window stays usable meanwhile)."""
        if self._save_thread is not None:
            self.statusBar().showMessage("a save is still running", STATUS_TIMEOUT_MS)
            return
        try:
            plan = self.store.prepare_save()
        except ClipError as err:
            self.statusBar().showMessage(f"cannot save: {err}")
            return
        if plan.empty:
            self.statusBar().showMessage("nothing to save", STATUS_TIMEOUT_MS)
            return
        self.statusBar().showMessage(f"saving {sum(plan.written.values())} files...")
        self._save_thread = threading.Thread(target=self._write_plan, args=(plan,), name="annotate-save")
        self._save_thread.start()

    def _write_plan(self, plan) -> None:
        try:
            plan.write()
        except (OSError, ClipError, ValueError) as err:
            self.saveFinished.emit(plan, str(err))
            return
        self.saveFinished.emit(plan, "")

    def _on_save_finished(self, plan, error: str) -> None:
        self._save_thread.join()
        self._save_thread = None
        if error:
            self.statusBar().showMessage(f"saving failed: {error}")
            return
        self.store.commit(plan)
        summary = ", ".join(f"{kind} {count}" for kind, count in plan.written.items())
        self.statusBar().showMessage(f"saved ({summary} files)", STATUS_TIMEOUT_MS)
        self._refresh_title()

    def wait_for_save(self, timeout_s: float = 30.0) -> bool:
        """Process events until a running save has finished (closing, tests)."""
        deadline_s = time.monotonic() + timeout_s
        while self._save_thread is not None and time.monotonic() < deadline_s:
            QtWidgets.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
        return self._save_thread is None

    def save_now(self) -> bool:
        """Save in this thread and wait for it (closing the window)."""
        if not self.wait_for_save():
            return False
        try:
            self.store.save()
        except (OSError, ClipError, ValueError) as err:
            self.statusBar().showMessage(f"saving failed: {err}")
            return False
        self._refresh_title()
        return True

    def autosave(self) -> None:
        if self._save_thread is None and self.store.has_unsaved_changes:
            self.save()

    def start_empty(self, kind: str) -> None:
        self.store.start_empty(kind)
        self.banner.mark_started_empty(kind, f"{kind}: the labels that could not be read start empty; the "
                                              "unreadable files are kept in annotation/unreadable/ at the next save.")
        self.timeline.update()
        self._refresh_meta_widgets()
        self._refresh_cursor_info()
        self._refresh_title()

    # --- vocabulary ------------------------------------------------------------------------------
    def _choose_vocabulary(self) -> None:
        path, _ = QtWidgets.QFileDialog.getOpenFileName(
            self, "Workflow vocabulary (workflow_description.json shape)", str(self.store.clip.path), "JSON (*.json)")
        if path:
            self.use_vocabulary(path)

    def use_vocabulary(self, path) -> bool:
        """Offer the ids of another vocabulary file from now on; labels already made stay as they are."""
        try:
            self.document.vocabulary = load_vocabulary(path)
        except VocabularyError as err:
            self.statusBar().showMessage(str(err), STATUS_TIMEOUT_MS)
            return False
        self._refresh_vocabulary_label()
        self._refresh_cursor_info()
        self.statusBar().showMessage(f"vocabulary {path}: {len(self.document.vocabulary.phases)} phases",
                                     STATUS_TIMEOUT_MS)
        return True

    def _refresh_vocabulary_label(self) -> None:
        self.vocabulary_label.setText(f"vocabulary: {pathlib.Path(self.document.vocabulary.source).name}")
        self.vocabulary_label.setToolTip(self.document.vocabulary.source)

    # --- view ------------------------------------------------------------------------------------
    def toggle_views(self) -> None:
        self.streams = ["left"] if len(self.streams) > 1 else list(self.available_streams)
        self._restart_prefetch()
        self.seek(self.cursor)

    def zoom_in(self) -> None:
        self.timeline.zoom(0.5)

    def zoom_out(self) -> None:
        self.timeline.zoom(2.0)

    def toggle_help(self) -> None:
        self.help.toggle()
        if not self.help.isVisible():
            self._return_focus()

    def quit(self) -> None:
        self.close()

    def _return_focus(self) -> None:
        self.centralWidget().setFocus()

    def _on_document_changed(self, changed) -> None:
        if META_KIND in changed:
            self._refresh_meta_widgets()
        self._refresh_cursor_info()
        self._refresh_title()

    def _on_jaw_progress(self) -> None:
        self.timeline.update()
        if self.series.done:
            self.jaw_timer.stop()
            if self.series.unreadable:
                self.statusBar().showMessage(f"{self.series.unreadable} kinematic files could not be read "
                                             "(gaps in the jaw timeline)", STATUS_TIMEOUT_MS)
        self._refresh_cursor_info()

    def _refresh_title(self) -> None:
        unsaved = " *" if self.store.has_unsaved_changes else ""
        self.setWindowTitle(f"surgsync annotate — {self.store.clip.path}{unsaved}")

    def _refresh_cursor_info(self) -> None:
        frame, doc, vocabulary = self.cursor, self.document, self.document.vocabulary
        phase = doc.value(PHASE_TRACK, frame)

        def line(name: str, value, text: str) -> str:
            shown = "—" if value is None else html.escape(str(value))
            meaning = f"<br><span style='color:#555'>{html.escape(text)}</span>" if text else ""
            return f"<p style='margin:0 0 4px 0'><b>{html.escape(name)}</b>&nbsp; {shown}{meaning}</p>"

        rows = [line(f"contact {t.arm}", doc.value(t, frame), "") for t in CONTACT_TRACKS]
        task = vocabulary.task_of_phase(phase)
        rows.append(line("phase", phase, (vocabulary.describe(PHASE, phase) + (f" (task {task})" if task else ""))
                         if phase else ""))
        step = doc.value(STEP_TRACK, frame)
        rows.append(line("step", step, vocabulary.describe(STEP, step, phase) if step else ""))
        for track in GESTURE_TRACKS:
            gesture = doc.value(track, frame)
            rows.append(line(track.name, gesture, vocabulary.describe(GESTURE, gesture, phase) if gesture else ""))
        for arm, series in self.series.series.items():
            value = series[frame]
            rows.append(line(f"jaw {arm}", f"{value:.3f} rad" if value == value else None, ""))
        start, end = self.span()
        selection = f"{start}..{end} ({end - start + 1} frames)" if self.mark_start is not None else "none"
        self.cursor_info.setText("".join(rows) + f"<p><b>selection</b>&nbsp; {selection}</p>")
        self.position_label.setText(f"{frame} / {doc.frame_count - 1}   t = {self.playback.time_s(frame):.2f} s   "
                                    f"{self.playback.speed:g}x")

    # --- lifecycle -------------------------------------------------------------------------------
    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        if self.help.isVisible():
            self.help.setGeometry(self.centralWidget().rect().adjusted(30, 30, -30, -30))

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        self.play_timer.stop()
        if (self.store.has_unsaved_changes or self._save_thread is not None) and not self.save_now():
            answer = QtWidgets.QMessageBox.question(
                self, "surgsync annotate", "Saving failed (see the status bar). Quit without saving?")
            if answer != QtWidgets.QMessageBox.Yes:
                event.ignore()
                return
        self.shutdown()
        event.accept()

    def shutdown(self) -> None:
        """Stop the background threads (also called by tests that never show a close event)."""
        for timer in (self.play_timer, self.autosave_timer, self.jaw_timer):
            timer.stop()
        self.wait_for_save()
        self.prefetcher.close()
        self.series.close()
