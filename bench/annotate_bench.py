#!/usr/bin/env python3
"""How the annotation tool copes with a long clip: prints timings, asserts nothing.

    python3 bench/annotate_bench.py [--frames 10000] [--keep DIR]

Writes a clip of --frames frames (small images, kinematics, sensor contact) with ClipWriter, then
measures, offscreen: loading the labels, opening the window, a seek (decoded frame on screen,
timelines repainted), a full-width timeline repaint, labelling the whole clip, the save that
follows (the part that blocks the window, and the writing done in the background), an autosave
check with nothing changed, the background jaw read; and the prefetch throughput on 1080p PNGs.
"""
import argparse
import os
import pathlib
import random
import statistics
import sys
import tempfile
import time

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "src"))
sys.path.insert(0, str(REPO_ROOT / "test" / "python"))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402


def timed(what, function, repeat=1):
    samples = []
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        samples.append(time.perf_counter() - start)
    shown = f"{statistics.median(samples) * 1e3:9.1f} ms" + (f" (median of {repeat})" if repeat > 1 else "")
    print(f"{what:<52}{shown}")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10000)
    parser.add_argument("--keep", type=pathlib.Path, default=None, help="write the clip here and keep it")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="annotate_bench_") as scratch:
        return run(args, pathlib.Path(scratch))


def run(args, scratch: pathlib.Path) -> int:
    from PyQt5 import QtGui, QtWidgets

    from annotate_clips import write_clip
    from surgsync.annotate.labels import PHASE_TRACK
    from surgsync.annotate.prefetch import FrameDecoder, FramePrefetcher
    from surgsync.annotate.settings import parse_settings
    from surgsync.annotate.store import AnnotationStore
    from surgsync.annotate.view.window import AnnotationWindow
    from surgsync.annotate.vocabulary import load_vocabulary
    from surgsync.clip import ClipWriter, RawClip

    root = args.keep or scratch
    start = time.perf_counter()
    clip = write_clip(root, frames=args.frames)
    print(f"clip of {args.frames} frames written in {time.perf_counter() - start:.1f} s: {clip}")
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(["annotate_bench"])
    vocabulary = load_vocabulary()
    store = timed("load labels + meta data", lambda: AnnotationStore.load(clip, vocabulary))
    settings = parse_settings([str(clip), "--autosave-interval-s", "0"])
    window = timed("open the window (no frame decoded up front)", lambda: AnnotationWindow(store, settings))
    opened = time.perf_counter()
    window.resize(1400, 900)
    window.show()
    window.wait_for_frame()
    rng = random.Random(1)

    def seek_random():
        window.seek(rng.randrange(args.frames))
        window.wait_for_frame()
        window.timeline.repaint()

    timed("seek to a random frame, jaw series still loading", seek_random, repeat=20)
    window.series.wait()
    print(f"{'jaw series of both PSMs read in the background':<52}{(time.perf_counter() - opened) * 1e3:9.1f} ms "
          "after opening")
    timed("seek to a random frame until it is on screen", seek_random, repeat=50)
    image = QtGui.QImage(window.timeline.size(), QtGui.QImage.Format_RGB32)
    timed("repaint all timelines (whole clip visible)", lambda: window.timeline.render(image), repeat=20)
    timed("label the phase of every frame (one undoable edit)",
          lambda: window.document.set_label(PHASE_TRACK, 0, args.frames - 1, "1"))
    timed("repaint all timelines after the edit", lambda: window.timeline.render(image))
    timed("undo it", window.document.undo)
    timed("redo it", window.document.redo)
    plan = timed("save, part in the window's thread (what to write)", store.prepare_save)
    timed(f"save, background thread (writes {args.frames} phase files)", plan.write)
    store.commit(plan)
    timed("autosave check with nothing changed", lambda: store.has_unsaved_changes)
    window.shutdown()

    # Prefetch throughput on full-HD PNGs (what a real clip has), 1 and 2 threads.
    hd_root = scratch / "hd"
    frames_hd = 48
    with ClipWriter(hd_root / "online_hd" / "0") as writer:
        noise = np.random.default_rng(0).integers(0, 255, (1080, 1920, 3), dtype=np.uint8)
        for i in range(frames_hd):
            writer.write_image("left", i, np.roll(noise, 8 * i, axis=1))
            (writer.path / "time_syn" / f"{i}.json").write_text("{}")
    hd_clip = RawClip(hd_root / "online_hd" / "0")
    for threads in (1, 2):
        prefetcher = FramePrefetcher(FrameDecoder(hd_clip, ["left"], 540), frames_hd, ahead=frames_hd - 1,
                                     threads=threads)
        start = time.perf_counter()
        prefetcher.set_cursor(0)
        while len(prefetcher.cached_frames()) < frames_hd:
            time.sleep(0.005)
        elapsed = time.perf_counter() - start
        prefetcher.close()
        print(f"{f'prefetch 1080p PNG -> 540p display, {threads} thread(s)':<52}{frames_hd / elapsed:9.1f} frames/s")
    del app
    return 0


if __name__ == "__main__":
    sys.exit(main())
