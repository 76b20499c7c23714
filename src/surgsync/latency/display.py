"""The probe's full-screen window: the host clock as a code (probe_code), repainted every display
frame, each frame showing the time at which it was painted (time.time_ns(), CLOCK_REALTIME: the
clock of ROS time and of the images' stamps on this host).

Two ways to repaint, chosen by ``create_code_window``:
- ``vsync`` (when an OpenGL context can be made): a QOpenGLWidget whose buffer swap waits for the
  display's vertical sync; the next paint is requested when a swap completes, so there is one
  paint per refresh and the median paint interval is the measured refresh period;
- ``timer`` (no OpenGL, e.g. QT_QPA_PLATFORM=offscreen): a plain QWidget repainted by a precise
  4 ms timer; unsynchronised, so a camera may catch a refresh that tears the code (rejected by its
  check); the refresh period is the screen's nominal one (QScreen.refreshRate).
Esc or Q closes the window (the node then reports what it has measured).
"""
from __future__ import annotations

import time
from collections import deque
from typing import Callable, Deque, List, Optional

from PyQt5 import QtCore, QtGui, QtWidgets

from .probe_code import screen_layout

TIMER_INTERVAL_MS = 4
MAX_PAINT_TIMES = 100_000
MIN_PAINTS_FOR_PERIOD = 10


class PaintLog:
    """The times painted (ns), oldest first (the last MAX_PAINT_TIMES)."""

    def __init__(self):
        self.painted_ns: Deque[int] = deque(maxlen=MAX_PAINT_TIMES)

    @property
    def first_paint_ns(self) -> Optional[int]:
        return self.painted_ns[0] if self.painted_ns else None

    def median_interval_ns(self) -> Optional[int]:
        if len(self.painted_ns) < MIN_PAINTS_FOR_PERIOD:
            return None
        times = list(self.painted_ns)[-1000:]
        intervals = sorted(b - a for a, b in zip(times, times[1:]))
        return intervals[len(intervals) // 2]


def _paint(widget: QtWidgets.QWidget, painter: QtGui.QPainter, t_ns: int, status: str) -> None:
    layout = screen_layout(max(1, widget.width()), max(1, widget.height()))
    painter.fillRect(0, 0, widget.width(), widget.height(), QtCore.Qt.white)
    black = QtGui.QColor(0, 0, 0)
    for x, y, w, h in layout.black_rects(t_ns):
        painter.fillRect(x, y, w, h, black)
    x, y, w, h = layout.text_rect
    if status and min(w, h) >= 12:
        font = painter.font()
        font.setPixelSize(max(10, min(24, h // 3, w // 12)))
        painter.setFont(font)
        painter.setPen(QtGui.QColor(90, 90, 90))
        painter.drawText(QtCore.QRect(x, y, w, h), QtCore.Qt.AlignCenter | QtCore.Qt.TextWordWrap, status)


class _CodeWindowMixin:
    """What both window kinds share: the paint log, the status line, the keys that close it."""
    mode = ""

    def _setup(self, on_close: Optional[Callable[[], None]]):
        self.paint_log = PaintLog()
        self.status = ""
        self._on_close = on_close
        self.setWindowTitle("surgsync latency probe")
        self.setCursor(QtCore.Qt.BlankCursor)

    def set_status(self, text: str) -> None:
        self.status = text

    def keyPressEvent(self, event):  # noqa: N802 (Qt's name)
        if event.key() in (QtCore.Qt.Key_Escape, QtCore.Qt.Key_Q):
            self.close()
        else:
            super().keyPressEvent(event)

    def closeEvent(self, event):  # noqa: N802
        if self._on_close is not None:
            self._on_close()
        super().closeEvent(event)

    def _paint_now(self, painter: QtGui.QPainter) -> None:
        t_ns = time.time_ns()  # the value shown: the time of this paint
        _paint(self, painter, t_ns, self.status)
        self.paint_log.painted_ns.append(t_ns)

    def refresh_period_ns(self) -> Optional[int]:
        """The display's refresh period: measured (vsync) or the screen's nominal one (timer)."""
        raise NotImplementedError


class VsyncCodeWindow(_CodeWindowMixin, QtWidgets.QOpenGLWidget):
    mode = "vsync"

    def __init__(self, on_close=None):
        super().__init__()
        self._setup(on_close)
        fmt = QtGui.QSurfaceFormat.defaultFormat()
        fmt.setSwapInterval(1)
        self.setFormat(fmt)
        self.setUpdateBehavior(QtWidgets.QOpenGLWidget.NoPartialUpdate)
        self.frameSwapped.connect(self._on_swapped)

    def paintGL(self):  # noqa: N802
        painter = QtGui.QPainter(self)
        self._paint_now(painter)
        painter.end()

    def _on_swapped(self):
        self.update()  # the next frame as soon as this one is on its way

    def refresh_period_ns(self):
        return self.paint_log.median_interval_ns()


class TimerCodeWindow(_CodeWindowMixin, QtWidgets.QWidget):
    mode = "timer"

    def __init__(self, on_close=None):
        super().__init__()
        self._setup(on_close)
        self.setAttribute(QtCore.Qt.WA_OpaquePaintEvent)
        self._timer = QtCore.QTimer(self)
        self._timer.setTimerType(QtCore.Qt.PreciseTimer)
        self._timer.timeout.connect(self.update)
        self._timer.start(TIMER_INTERVAL_MS)

    def paintEvent(self, _event):  # noqa: N802
        painter = QtGui.QPainter(self)
        self._paint_now(painter)
        painter.end()

    def refresh_period_ns(self):
        screen = self.screen() if hasattr(self, "screen") else QtWidgets.QApplication.primaryScreen()
        rate_hz = screen.refreshRate() if screen is not None else 0.0
        return int(round(1e9 / rate_hz)) if rate_hz > 1.0 else None


def opengl_available() -> bool:
    context = QtGui.QOpenGLContext()
    return bool(context.create())


def create_code_window(*, use_opengl: Optional[bool] = None, on_close=None):
    """A code window (not shown yet): vsync when OpenGL works (or use_opengl=True), else timer."""
    if use_opengl is None:
        use_opengl = opengl_available()
    return VsyncCodeWindow(on_close) if use_opengl else TimerCodeWindow(on_close)


def show_on_screen(window: QtWidgets.QWidget, screen_index: Optional[int], fullscreen: bool,
                   size: Optional[List[int]] = None) -> None:
    """Show the window full-screen (or windowed, of size) on the given screen (None: primary)."""
    screens = QtWidgets.QApplication.screens()
    if screen_index is not None and not 0 <= screen_index < len(screens):
        raise ValueError(f"screen {screen_index} does not exist: this display has {len(screens)} "
                         f"(0..{len(screens) - 1})")
    screen = screens[screen_index] if screen_index is not None else QtWidgets.QApplication.primaryScreen()
    geometry = screen.geometry()
    if size:
        window.resize(int(size[0]), int(size[1]))
    window.move(geometry.topLeft())
    if fullscreen:
        window.showFullScreen()
    else:
        window.show()
