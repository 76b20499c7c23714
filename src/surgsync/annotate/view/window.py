"""The annotation window: frames, transport bar, timelines, label/metadata panel, shortcuts.

The window holds the actions (each shortcut of shortcuts.py names one of its methods) and the
state they act on; its widgets are in widgets.py (frame view, problem banner), panels.py (transport
bar, side panel), timeline.py and overlays.py.
"""
from __future__ import annotations

import time
from typing import Callable, Dict, Optional, Tuple

from PyQt5 import QtCore, QtGui, QtWidgets

from surgsync.clip import schema

from ..document import LabelError, meta_get
from ..labels import ARMS, GESTURE_TRACKS, META_KIND, PHASE_TRACK, STEP_TRACK, Track, file_of_track
from ..playback import SPEEDS, Playback, frame_period_ns
from ..prefetch import FrameDecoder, FramePrefetcher, SeriesLoader
from ..settings import AnnotateSettings
from ..shortcuts import SHORTCUTS
from ..store import AnnotationStore
from ..vocabulary import VocabularyError, load_vocabulary
from .overlays import HelpOverlay, LabelPicker
from .panels import LabelPanel, TransportBar
from .saving import BackgroundSaver
from .timeline import TimelineWidget
from .widgets import FrameView, ProblemBanner

JUMP_FRAMES = 10
PAGE_FRAMES = 100
STATUS_TIMEOUT_MS = 8000
JAW_REFRESH_MS = 400


class AnnotationWindow(QtWidgets.QMainWindow):
    """One clip open for annotation; every frequent action has a shortcut (see shortcuts.py)."""

    frameDecoded = QtCore.pyqtSignal(int)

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
        self.saver = BackgroundSaver(store, self._show_status, self._refresh_title, STATUS_TIMEOUT_MS, self)
        self._build_widgets()
        self._bind_shortcuts()
        self.frameDecoded.connect(self._on_frame_decoded)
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
        self.label_panel.show_meta(self.document)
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

        self.transport = TransportBar(self.document.frame_count)
        # The transport's widgets, by the names the actions and tests use.
        self.play_button, self.speed_combo = self.transport.play_button, self.transport.speed_combo
        self.frame_spin, self.scrubber = self.transport.frame_spin, self.transport.scrubber
        self.position_label = self.transport.position_label
        self.play_button.clicked.connect(self.play_pause)
        self.speed_combo.activated.connect(lambda i: self._set_speed(SPEEDS[i]))
        self.frame_spin.editingFinished.connect(self._on_frame_entered)
        self.scrubber.valueChanged.connect(self._on_scrub)
        layout.addWidget(self.transport)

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
        self.label_panel = LabelPanel(self._on_meta_edited, self._choose_vocabulary)
        self.cursor_info, self.meta_widgets = self.label_panel.cursor_info, self.label_panel.meta_widgets
        self.ranges_label, self.vocabulary_label = self.label_panel.ranges_label, self.label_panel.vocabulary_label
        dock = QtWidgets.QDockWidget("labels at the cursor", self)
        dock.setFeatures(QtWidgets.QDockWidget.NoDockWidgetFeatures)
        dock.setWidget(self.label_panel)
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
        self.transport.show_frame(frame)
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
        if value != meta_get(self.document.meta, field):
            self._edit(lambda: self.document.set_meta(field, value))
        self.label_panel.show_meta(self.document)
        self._return_focus()

    def add_failure(self) -> None:
        self._edit(lambda: self.document.add_meta_range("failure", *self.span()))

    def add_recovery(self) -> None:
        self._edit(lambda: self.document.add_meta_range("recovery", *self.span()))

    def remove_failure(self) -> None:
        self._edit(lambda: self.document.remove_meta_range("failure", self.cursor))

    def remove_recovery(self) -> None:
        self._edit(lambda: self.document.remove_meta_range("recovery", self.cursor))

    # --- undo, save ------------------------------------------------------------------------------
    def undo(self) -> None:
        text = self.document.undo()
        self.statusBar().showMessage(f"undone: {text}" if text else "nothing to undo", STATUS_TIMEOUT_MS)

    def redo(self) -> None:
        text = self.document.redo()
        self.statusBar().showMessage(f"redone: {text}" if text else "nothing to redo", STATUS_TIMEOUT_MS)

    def _show_status(self, text: str, timeout_ms: int = 0) -> None:
        self.statusBar().showMessage(text, timeout_ms)

    def save(self) -> None:
        """Write the changed labels in a background thread (the window stays usable meanwhile)."""
        self.saver.save()

    def wait_for_save(self, timeout_s: float = 30.0) -> bool:
        """Process events until a running save has finished (closing, tests)."""
        return self.saver.wait(timeout_s)

    def save_now(self) -> bool:
        """Save in this thread and wait for it (closing the window)."""
        return self.saver.save_now()

    def autosave(self) -> None:
        self.saver.autosave()

    def start_empty(self, kind: str) -> None:
        self.store.start_empty(kind)
        self.banner.mark_started_empty(kind, f"{kind}: the labels that could not be read start empty; the "
                                              "unreadable files are kept in annotation/unreadable/ at the next save.")
        self.timeline.update()
        self.label_panel.show_meta(self.document)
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
        self.label_panel.show_vocabulary(self.document.vocabulary.source)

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
            self.label_panel.show_meta(self.document)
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
        frame = self.cursor
        self.label_panel.show_cursor(self.document, self.series.series, frame,
                                     self.span() if self.mark_start is not None else None)
        self.transport.show_position(frame, self.document.frame_count, self.playback.time_s(frame),
                                     self.playback.speed)

    # --- lifecycle -------------------------------------------------------------------------------
    def resizeEvent(self, event) -> None:
        super().resizeEvent(event)
        if self.help.isVisible():
            self.help.setGeometry(self.centralWidget().rect().adjusted(30, 30, -30, -30))

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        self.play_timer.stop()
        if (self.store.has_unsaved_changes or self.saver.running) and not self.save_now():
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
