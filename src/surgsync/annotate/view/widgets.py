"""The annotation window's own widgets: the frame view and the banner of unreadable annotation files."""
from __future__ import annotations

from typing import Callable, Dict, Optional

from PyQt5 import QtCore, QtGui, QtWidgets

from ..store import AnnotationStore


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
