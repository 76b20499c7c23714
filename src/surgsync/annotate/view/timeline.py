"""Timelines under the image: contact and gesture per PSM, phase, step, jaw opening, failure/recovery.

One row per entry of ``rows_for``; every row shares the frame axis, so the cursor line and the
selection band cross all of them. Label rows are painted from cached runs (recomputed only for the
track that changed), so a 10,000-frame clip paints as fast as a short one.
"""
from __future__ import annotations

import math
import zlib
from typing import Dict, List, NamedTuple, Optional, Tuple

import numpy as np
from PyQt5 import QtCore, QtGui, QtWidgets

from ..document import AnnotationDocument
from ..labels import (CONTACT, CONTACT_TRACKS, GESTURE_TRACKS, META_KIND, PHASE_TRACK, STEP_TRACK, Track,
                      file_of_track, runs)

ROW_HEIGHT_PX = 18
HEADER_WIDTH_PX = 112
PALETTE = ("#4e79a7", "#f28e2b", "#59a14f", "#b07aa1", "#edc948", "#76b7b2", "#ff9da7", "#9c755f",
           "#86bc86", "#d37295", "#a0cbe8", "#8cd17d")
CONTACT_COLOUR = "#e15759"
FAILURE_COLOUR = "#d62728"
RECOVERY_COLOUR = "#2ca02c"
MIN_VISIBLE_FRAMES = 20


class Row(NamedTuple):
    title: str
    kind: str                   # "label", "contact", "jaw" or "ranges"
    track: Optional[Track] = None
    arm: Optional[str] = None


def rows_for(jaw_arms) -> List[Row]:
    rows = [Row(f"contact {t.arm}", "contact", t) for t in CONTACT_TRACKS]
    rows += [Row("phase", "label", PHASE_TRACK), Row("step", "label", STEP_TRACK)]
    rows += [Row(f"gesture {t.arm}", "label", t) for t in GESTURE_TRACKS]
    rows += [Row(f"jaw {arm}", "jaw", arm=arm) for arm in jaw_arms]
    rows.append(Row("fail / recov", "ranges"))
    return rows


def label_colour(label: str) -> QtGui.QColor:
    return QtGui.QColor(PALETTE[zlib.crc32(label.encode()) % len(PALETTE)])


class TimelineWidget(QtWidgets.QWidget):
    """Click or drag to move the cursor; shift-drag selects a range; the wheel zooms."""

    frameRequested = QtCore.pyqtSignal(int)
    rangeSelected = QtCore.pyqtSignal(int, int)

    def __init__(self, document: AnnotationDocument, jaw_series: Dict[str, np.ndarray], parent=None):
        super().__init__(parent)
        self.document = document
        self.jaw_series = jaw_series
        self.rows = rows_for(list(jaw_series))
        self.cursor = 0
        self.selection: Optional[Tuple[int, int]] = None
        self.first_frame = 0
        self.visible_frames = document.frame_count
        self._runs: Dict[str, list] = {}
        self._drag_anchor: Optional[int] = None
        document.subscribe(self._on_document_changed)
        self.setMinimumHeight(ROW_HEIGHT_PX * len(self.rows) + 16)
        self.setSizePolicy(QtWidgets.QSizePolicy.Expanding, QtWidgets.QSizePolicy.Fixed)
        self.setFocusPolicy(QtCore.Qt.NoFocus)
        self.setMouseTracking(False)

    # --- state ---------------------------------------------------------------------------------
    def sizeHint(self) -> QtCore.QSize:
        return QtCore.QSize(800, ROW_HEIGHT_PX * len(self.rows) + 16)

    def _on_document_changed(self, changed) -> None:
        for name in changed:
            self._runs.pop(name, None)
        self.update()

    def track_runs(self, track: Track) -> list:
        if track.name not in self._runs:
            self._runs[track.name] = runs(self.document.values(track))
        return self._runs[track.name]

    def set_cursor(self, frame: int) -> None:
        self.cursor = frame
        last_visible = self.first_frame + self.visible_frames - 1
        if frame < self.first_frame or frame > last_visible:   # keep the cursor in view
            self.first_frame = max(0, min(frame - self.visible_frames // 2,
                                          self.document.frame_count - self.visible_frames))
        self.update()

    def set_selection(self, selection: Optional[Tuple[int, int]]) -> None:
        self.selection = selection
        self.update()

    def zoom(self, factor: float, around: Optional[int] = None) -> None:
        """factor < 1 zooms in; ``around`` stays at the same place on screen."""
        around = self.cursor if around is None else around
        count = self.document.frame_count
        visible = int(round(self.visible_frames * factor))
        visible = max(min(MIN_VISIBLE_FRAMES, count), min(count, visible))
        share = (around - self.first_frame) / max(1, self.visible_frames)
        self.visible_frames = visible
        self.first_frame = int(max(0, min(count - visible, round(around - share * visible))))
        self.update()

    # --- geometry ------------------------------------------------------------------------------
    def _plot_width(self) -> float:
        return max(1.0, self.width() - HEADER_WIDTH_PX - 4)

    def x_of(self, frame: float) -> float:
        return HEADER_WIDTH_PX + (frame - self.first_frame) / self.visible_frames * self._plot_width()

    def frame_at(self, x: float) -> int:
        frame = self.first_frame + (x - HEADER_WIDTH_PX) / self._plot_width() * self.visible_frames
        return max(0, min(self.document.frame_count - 1, int(math.floor(frame))))

    # --- mouse -----------------------------------------------------------------------------------
    def mousePressEvent(self, event: QtGui.QMouseEvent) -> None:
        frame = self.frame_at(event.x())
        if event.modifiers() & QtCore.Qt.ShiftModifier:
            self._drag_anchor = frame
            self.rangeSelected.emit(frame, frame)
        else:
            self._drag_anchor = None
            self.frameRequested.emit(frame)

    def mouseMoveEvent(self, event: QtGui.QMouseEvent) -> None:
        frame = self.frame_at(event.x())
        if self._drag_anchor is not None:
            self.rangeSelected.emit(self._drag_anchor, frame)
        else:
            self.frameRequested.emit(frame)

    def wheelEvent(self, event: QtGui.QWheelEvent) -> None:
        self.zoom(0.8 if event.angleDelta().y() > 0 else 1.25, self.frame_at(event.pos().x()))

    # --- painting --------------------------------------------------------------------------------
    def paintEvent(self, event) -> None:
        painter = QtGui.QPainter(self)
        painter.fillRect(self.rect(), self.palette().color(QtGui.QPalette.Base))
        font = painter.font()
        font.setPointSizeF(max(6.0, font.pointSizeF() * 0.85))
        painter.setFont(font)
        first, last = self.first_frame, self.first_frame + self.visible_frames - 1
        for number, row in enumerate(self.rows):
            top = 4 + number * ROW_HEIGHT_PX
            band = QtCore.QRectF(HEADER_WIDTH_PX, top + 1, self._plot_width(), ROW_HEIGHT_PX - 2)
            painter.fillRect(band, QtGui.QColor(0, 0, 0, 12 if number % 2 else 24))
            painter.setPen(self.palette().color(QtGui.QPalette.Text))
            painter.drawText(QtCore.QRectF(2, top, HEADER_WIDTH_PX - 6, ROW_HEIGHT_PX),
                             QtCore.Qt.AlignVCenter | QtCore.Qt.AlignRight, row.title)
            if row.kind in ("label", "contact"):
                self._paint_runs(painter, row, band, first, last)
            elif row.kind == "jaw":
                self._paint_jaw(painter, row.arm, band, first, last)
            else:
                self._paint_meta_ranges(painter, band)
        bottom = 4 + len(self.rows) * ROW_HEIGHT_PX
        if self.selection is not None:
            start, end = self.selection
            painter.fillRect(QtCore.QRectF(self.x_of(start), 2, max(2.0, self.x_of(end + 1) - self.x_of(start)),
                                           bottom - 2), QtGui.QColor(60, 120, 255, 60))
        x = self.x_of(self.cursor + 0.5)
        painter.setPen(QtGui.QPen(QtGui.QColor("#d00000"), 2))
        painter.drawLine(QtCore.QPointF(x, 0), QtCore.QPointF(x, bottom + 2))
        painter.end()

    def _span_rect(self, band: QtCore.QRectF, start: int, end: int) -> QtCore.QRectF:
        left = max(band.left(), self.x_of(start))
        right = min(band.right(), self.x_of(end + 1))
        return QtCore.QRectF(left, band.top(), max(1.0, right - left), band.height())

    def _paint_runs(self, painter: QtGui.QPainter, row: Row, band: QtCore.QRectF, first: int, last: int) -> None:
        for start, end, value in self.track_runs(row.track):
            if end < first or start > last or value in (None, 0):
                continue
            rect = self._span_rect(band, start, end)
            if row.kind == CONTACT:
                painter.fillRect(rect, QtGui.QColor(CONTACT_COLOUR))
                continue
            painter.fillRect(rect, label_colour(str(value)))
            if rect.width() > 4 + painter.fontMetrics().horizontalAdvance(str(value)):
                painter.setPen(QtGui.QColor("white"))
                painter.drawText(rect, QtCore.Qt.AlignCenter, str(value))
        if not self.document.is_editable(file_of_track(row.track).kind):
            painter.setPen(QtGui.QColor("#a00000"))
            painter.drawText(band, QtCore.Qt.AlignCenter, "could not be read (read-only)")

    def _paint_jaw(self, painter: QtGui.QPainter, arm: str, band: QtCore.QRectF, first: int, last: int) -> None:
        """One sample per pixel column, as polylines broken where frames have no jaw value."""
        values = self.jaw_series[arm][first:last + 1]
        finite = np.isfinite(values)
        if not finite.any():
            return
        picks = np.unique(np.linspace(0, len(values) - 1, num=min(max(1, int(band.width())), len(values))).astype(int))
        low, high = min(0.0, float(values[finite].min())), max(1e-3, float(values[finite].max()))
        xs = HEADER_WIDTH_PX + (picks + 0.5) / self.visible_frames * self._plot_width()
        ys = band.bottom() - (values[picks] - low) / (high - low) * band.height()
        painter.setPen(QtGui.QPen(QtGui.QColor("#1f5fa0"), 0))   # width 0: the raster engine's fast line
        valid = np.isfinite(ys)
        # split into runs of consecutive valid picks
        edges = np.flatnonzero(np.diff(np.concatenate(([0], valid.astype(np.int8), [0]))))
        for begin, end in zip(edges[::2], edges[1::2]):
            painter.drawPolyline(QtGui.QPolygonF([QtCore.QPointF(x, y) for x, y in zip(xs[begin:end], ys[begin:end])]))

    def _paint_meta_ranges(self, painter: QtGui.QPainter, band: QtCore.QRectF) -> None:
        half = band.height() / 2
        for key, colour, offset in (("failure", FAILURE_COLOUR, 0.0), ("recovery", RECOVERY_COLOUR, half)):
            for start, end in self.document.meta.get(key) or []:
                rect = self._span_rect(band, start, end)
                painter.fillRect(QtCore.QRectF(rect.left(), band.top() + offset, rect.width(), half),
                                 QtGui.QColor(colour))
        if not self.document.is_editable(META_KIND):
            painter.setPen(QtGui.QColor("#a00000"))
            painter.drawText(band, QtCore.Qt.AlignCenter, "meta_data.json could not be read (read-only)")
