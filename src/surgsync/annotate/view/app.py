"""Entry point of annotate.py: options, vocabulary and clip checks, then the Qt event loop.

Everything that can fail on bad input is checked before Qt starts, so that it ends in one line on
stderr and exit status 2 (Qt itself aborts with a core dump when it finds no display).
"""
from __future__ import annotations

import os
import signal
import sys
from typing import Optional, Sequence

from surgsync.clip import schema
from surgsync.clip.errors import ClipError
from surgsync.params import ParamError

from ..settings import parse_settings
from ..store import AnnotationStore
from ..vocabulary import VocabularyError, load_vocabulary

SIGNAL_POLL_MS = 200


def display_problem(environ=os.environ) -> Optional[str]:
    """Why Qt could not open a window here, or None."""
    if environ.get("QT_QPA_PLATFORM") or environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return None
    return "no display: run it in a desktop session, over ssh -X, or with QT_QPA_PLATFORM=offscreen"


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        settings = parse_settings(argv)
        vocabulary = load_vocabulary(settings.vocabulary)
        store = AnnotationStore.load(settings.clip, vocabulary)
        problem = display_problem()
        if problem:
            raise ClipError(problem)
        from PyQt5 import QtWidgets

        from .window import AnnotationWindow
    except (ParamError, VocabularyError, ClipError) as err:
        print(f"annotate.py: {err}", file=sys.stderr)
        return 2
    except ImportError as err:
        print(f"annotate.py: PyQt5 is missing ({err}); install python3-pyqt5", file=sys.stderr)
        return 2
    if store.clip.in_progress:
        print(f"annotate.py: warning: {store.clip.path} is still being recorded or was cut short "
              f"({schema.IN_PROGRESS_MARKER} is present); frames written after opening are not shown",
              file=sys.stderr)
    for problem in store.problems:
        print(f"annotate.py: {problem} (shown read-only until started empty)", file=sys.stderr)
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([sys.argv[0]])
    window = AnnotationWindow(store, settings)
    close_on_signals(window)
    window.show()
    return app.exec_()


def close_on_signals(window) -> None:
    """Ctrl-C or a SIGTERM closes the window the normal way, so that the labels are saved.

    Python runs signal handlers only between bytecodes, and Qt's loop is C++: a short timer
    hands control back to Python regularly."""
    from PyQt5 import QtCore

    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, lambda *_: window.close())
    timer = QtCore.QTimer(window)
    timer.timeout.connect(lambda: None)
    timer.start(SIGNAL_POLL_MS)
