"""Saving the annotation window's labels: the files are written in a background thread so the
window stays usable; what to write is decided in the window's thread (store.prepare_save)."""
from __future__ import annotations

import threading
import time
from typing import Callable, Optional

from PyQt5 import QtCore, QtWidgets

from surgsync.clip.errors import ClipError

from ..store import AnnotationStore


class BackgroundSaver(QtCore.QObject):
    """One save at a time; ``show_message(text, timeout_ms)`` reports (0: until replaced),
    ``on_saved`` runs in the window's thread once the files are written."""

    finished = QtCore.pyqtSignal(object, str)   # the SavePlan, and an error message ("" when written)

    def __init__(self, store: AnnotationStore, show_message: Callable[[str, int], None],
                 on_saved: Callable[[], None], status_timeout_ms: int, parent=None):
        super().__init__(parent)
        self.store = store
        self._show = show_message
        self._on_saved = on_saved
        self._timeout_ms = status_timeout_ms
        self._thread: Optional[threading.Thread] = None
        # Queued to this object's (the window's) thread: the store is only touched there.
        self.finished.connect(self._on_finished)

    @property
    def running(self) -> bool:
        return self._thread is not None

    def save(self) -> None:
        """Write the changed labels in a background thread."""
        if self._thread is not None:
            self._show("a save is still running", self._timeout_ms)
            return
        try:
            plan = self.store.prepare_save()
        except ClipError as err:
            self._show(f"cannot save: {err}", 0)
            return
        if plan.empty:
            self._show("nothing to save", self._timeout_ms)
            return
        self._show(f"saving {sum(plan.written.values())} files...", 0)
        self._thread = threading.Thread(target=self._write_plan, args=(plan,), name="annotate-save")
        self._thread.start()

    def _write_plan(self, plan) -> None:
        try:
            plan.write()
        except (OSError, ClipError, ValueError) as err:
            self.finished.emit(plan, str(err))
            return
        self.finished.emit(plan, "")

    def _on_finished(self, plan, error: str) -> None:
        self._thread.join()
        self._thread = None
        if error:
            self._show(f"saving failed: {error}", 0)
            return
        self.store.commit(plan)
        summary = ", ".join(f"{kind} {count}" for kind, count in plan.written.items())
        self._show(f"saved ({summary} files)", self._timeout_ms)
        self._on_saved()

    def wait(self, timeout_s: float = 30.0) -> bool:
        """Process events until a running save has finished (closing, tests)."""
        deadline_s = time.monotonic() + timeout_s
        while self._thread is not None and time.monotonic() < deadline_s:
            QtWidgets.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 50)
        return self._thread is None

    def save_now(self) -> bool:
        """Save in this thread and wait for it (closing the window)."""
        if not self.wait():
            return False
        try:
            self.store.save()
        except (OSError, ClipError, ValueError) as err:
            self._show(f"saving failed: {err}", 0)
            return False
        self._on_saved()
        return True

    def autosave(self) -> None:
        if self._thread is None and self.store.has_unsaved_changes:
            self.save()
