#!/usr/bin/env python3
"""Screenshot of the annotation window on a clip, rendered offscreen: docs/images/annotate.png.

    python3 scripts/annotate_screenshot.py <clip> [--out docs/images/annotate.png] [--frame N]

Unless --no-demo-labels is given, a few ranges are labelled in memory (the editing model and the
window's key actions) so that the timelines show something; nothing is saved (autosave is off and the clip is never
written), so the clip on disk is left exactly as it was.
"""
import argparse
import os
import pathlib
import sys

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "src"))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def demo_labels(window, vocabulary) -> None:
    """Phase, steps, a gesture, a contact correction and a failure range, as a user would key them."""
    from surgsync.annotate.labels import GESTURE_TRACKS, PHASE_TRACK, STEP_TRACK

    last = window.document.frame_count - 1
    phase = next(iter(p for p, body in vocabulary.phases.items() if body.gestures), None) or "1"
    steps = list(vocabulary.steps_for(phase))
    gestures = list(vocabulary.gestures_for(phase))
    window.document.set_label(PHASE_TRACK, 0, last, phase)
    bounds = [round(last * k / 4) for k in range(5)]
    for number, (start, end) in enumerate(zip(bounds, bounds[1:])):
        window.document.set_label(STEP_TRACK, start, end, steps[(number + 2) % len(steps)])
        if gestures:
            window.document.set_label(GESTURE_TRACKS[0], start, end, gestures[number % len(gestures)])
            window.document.set_label(GESTURE_TRACKS[1], start, (start + end) // 2,
                                      gestures[(number + 3) % len(gestures)])
    window.seek(round(last * 0.3))
    window.mark_in()
    window.seek(round(last * 0.36))
    window.mark_out()
    window.toggle_contact_psm2()
    window.add_failure()
    window.seek(round(last * 0.55))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("clip", type=pathlib.Path)
    parser.add_argument("--out", type=pathlib.Path, default=REPO_ROOT / "docs/images/annotate.png")
    parser.add_argument("--frame", type=int, default=None, help="frame to show (default: where the demo ends)")
    parser.add_argument("--no-demo-labels", action="store_true", help="show the clip's labels as they are")
    parser.add_argument("--size", default="1400x900", help="window size WxH")
    args = parser.parse_args(argv)

    from PyQt5 import QtWidgets

    from surgsync.annotate.settings import parse_settings
    from surgsync.annotate.store import AnnotationStore
    from surgsync.annotate.view.window import AnnotationWindow
    from surgsync.annotate.vocabulary import load_vocabulary
    from surgsync.clip.errors import ClipError

    settings = parse_settings([str(args.clip), "--autosave-interval-s", "0"])
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(["annotate_screenshot"])
    vocabulary = load_vocabulary(settings.vocabulary)
    try:
        store = AnnotationStore.load(settings.clip, vocabulary)
    except ClipError as err:
        print(f"annotate_screenshot.py: {err}", file=sys.stderr)
        return 2
    window = AnnotationWindow(store, settings)
    width, height = (int(v) for v in args.size.split("x"))
    window.resize(width, height)
    window.show()
    if not args.no_demo_labels:
        demo_labels(window, vocabulary)
    if args.frame is not None:
        window.seek(args.frame)
    window.series.wait(60.0)
    window._on_jaw_progress()
    if not window.wait_for_frame(10_000):
        print(f"annotate_screenshot.py: frame {window.cursor} could not be decoded", file=sys.stderr)
    app.processEvents()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    ok = window.grab().save(str(args.out))
    window.shutdown()   # no close(): closing would save the demo labels into the clip
    if not ok:
        print(f"annotate_screenshot.py: cannot write {args.out}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
