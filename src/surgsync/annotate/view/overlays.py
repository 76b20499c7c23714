"""Widgets drawn over the window: the label picker and the keyboard help."""
from __future__ import annotations

import html
from typing import List, Optional, Sequence, Tuple

from PyQt5 import QtCore, QtWidgets

from ..shortcuts import SHORTCUTS

NONE_ITEM_TEXT = "(none) clear the label"


class LabelPicker(QtWidgets.QFrame):
    """Pick an id by typing it (exact ids win: "0" is not "00") or with the arrows; Enter applies.

    Only the ids given to ``open`` are offered: the window passes those valid for the phase."""

    picked = QtCore.pyqtSignal(object)   # the id (str), or None to clear
    cancelled = QtCore.pyqtSignal()

    def __init__(self, parent: QtWidgets.QWidget):
        super().__init__(parent)
        self.setFrameShape(QtWidgets.QFrame.StyledPanel)
        self.setAutoFillBackground(True)
        self.title = QtWidgets.QLabel()
        self.title.setWordWrap(True)
        self.line_edit = QtWidgets.QLineEdit()
        self.line_edit.setPlaceholderText("type an id, Enter to apply, Esc to cancel")
        self.list = QtWidgets.QListWidget()
        self.list.setFocusPolicy(QtCore.Qt.NoFocus)
        layout = QtWidgets.QVBoxLayout(self)
        for widget in (self.title, self.line_edit, self.list):
            layout.addWidget(widget)
        self._options: List[Tuple[Optional[str], str]] = []
        self.line_edit.textChanged.connect(self._filter)
        self.line_edit.installEventFilter(self)
        self.list.itemActivated.connect(lambda item: self._finish(item.data(QtCore.Qt.UserRole)))
        self.hide()

    def open(self, title: str, options: Sequence[Tuple[str, str]]) -> None:
        """Offer "(none)" and ``options`` (id, description), in that order."""
        self.title.setText(title)
        self._options = [(None, NONE_ITEM_TEXT)] + [(i, f"{i}  {t}") for i, t in options]
        self.line_edit.clear()
        self._filter("")
        parent = self.parentWidget()
        width = min(560, parent.width() - 20)
        self.setGeometry(10, 10, width, min(parent.height() - 20, 380))
        self.show()
        self.raise_()
        self.line_edit.setFocus()

    def offered_ids(self) -> List[Optional[str]]:
        return [i for i, _ in self._options]

    def _filter(self, text: str) -> None:
        self.list.clear()
        for label, shown in self._options:
            if not text or (label is not None and label.startswith(text)):
                item = QtWidgets.QListWidgetItem(shown)
                item.setData(QtCore.Qt.UserRole, label)
                self.list.addItem(item)
        exact = [r for r in range(self.list.count()) if self.list.item(r).data(QtCore.Qt.UserRole) == text]
        self.list.setCurrentRow(exact[0] if exact else 0)

    def eventFilter(self, watched, event) -> bool:
        if watched is self.line_edit and event.type() == QtCore.QEvent.KeyPress:
            key = event.key()
            if key in (QtCore.Qt.Key_Return, QtCore.Qt.Key_Enter):
                item = self.list.currentItem()
                if item is not None:
                    self._finish(item.data(QtCore.Qt.UserRole))
                return True
            if key == QtCore.Qt.Key_Escape:
                self.hide()
                self.cancelled.emit()
                return True
            if key in (QtCore.Qt.Key_Up, QtCore.Qt.Key_Down):
                step = -1 if key == QtCore.Qt.Key_Up else 1
                self.list.setCurrentRow(max(0, min(self.list.count() - 1, self.list.currentRow() + step)))
                return True
        return super().eventFilter(watched, event)

    def _finish(self, label: Optional[str]) -> None:
        self.hide()
        self.picked.emit(label)


LEFT_COLUMN_GROUPS = ("playback", "selection")


def _shortcut_rows(groups_wanted) -> str:
    rows, group = [], None
    for shortcut in SHORTCUTS:
        if (shortcut.group in LEFT_COLUMN_GROUPS) != groups_wanted:
            continue
        if shortcut.group != group:
            group = shortcut.group
            rows.append(f"<tr><td colspan=2><b>{html.escape(group)}</b></td></tr>")
        keys = " / ".join(f"<code>{html.escape(k)}</code>" for k in shortcut.keys)
        rows.append(f"<tr><td>{keys}&nbsp;&nbsp;</td><td>{html.escape(shortcut.description)}</td></tr>")
    return f"<table>{''.join(rows)}</table>"


def help_html() -> str:
    """The shortcut table in two columns (playback and selection left, the rest right)."""
    return ("<h3>Keyboard shortcuts</h3>"
            f"<table><tr><td valign=top>{_shortcut_rows(True)}</td><td width=24></td>"
            f"<td valign=top>{_shortcut_rows(False)}</td></tr></table>"
            "<p>Labels apply to the selection, or to the current frame when nothing is selected. "
            "Press F1, H, ? or Esc to close.</p>")


class HelpOverlay(QtWidgets.QFrame):
    """The shortcut table over the whole window; any of its toggle keys or Esc closes it."""

    def __init__(self, parent: QtWidgets.QWidget):
        super().__init__(parent)
        self.setFrameShape(QtWidgets.QFrame.StyledPanel)
        self.setAutoFillBackground(True)
        self.setFocusPolicy(QtCore.Qt.StrongFocus)
        self.text = QtWidgets.QLabel(help_html())
        self.text.setTextFormat(QtCore.Qt.RichText)
        layout = QtWidgets.QVBoxLayout(self)
        layout.addWidget(self.text)
        self.hide()

    def toggle(self) -> None:
        if self.isVisible():
            self.hide()
            return
        self.setGeometry(self.parentWidget().rect().adjusted(30, 30, -30, -30))
        self.show()
        self.raise_()
        self.setFocus()

    def keyPressEvent(self, event) -> None:
        if event.key() in (QtCore.Qt.Key_Escape, QtCore.Qt.Key_F1, QtCore.Qt.Key_H, QtCore.Qt.Key_Question):
            self.hide()
            event.accept()
            return
        super().keyPressEvent(event)
