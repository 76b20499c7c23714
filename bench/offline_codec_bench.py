#!/usr/bin/env python3
"""Benchmark of the raw logger's codec choices: encode time per frame and what survives kill -9.

Prints ms per frame for JPEG (cv2.imencode, what codec mjpeg uses), OpenCV's FFMPEG MJPG writer
and FFV1 at the given size, and, for each writer, how many frames cv2 reads back after the writing
process is killed with SIGKILL. A benchmark, not a test: figures depend on the machine and its load.

  python3 bench/offline_codec_bench.py [--width 1920 --height 1080 --frames 20]
"""
import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time

import cv2
import numpy as np


def test_image(width, height, shift):
    rng = np.random.default_rng(0)
    base = cv2.resize((rng.random((height // 8, width // 8, 3)) * 255).astype(np.uint8), (width, height))
    return np.roll(base, shift * 4, axis=1)


def count_frames(path):
    capture = cv2.VideoCapture(path, cv2.CAP_FFMPEG)
    count = 0
    while capture.read()[0]:
        count += 1
    return count


def write_until_killed(path, fourcc, width, height):
    """Child: writes frames forever, printing each count (the parent kills it)."""
    writer = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), 30, (width, height))
    for number in range(10**9):
        writer.write(test_image(width, height, number))
        print(number + 1, flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--width", type=int, default=1920)
    parser.add_argument("--height", type=int, default=1080)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--child", nargs=2, metavar=("PATH", "FOURCC"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        write_until_killed(args.child[0], args.child[1], args.width, args.height)
        return
    cv2.setNumThreads(1)  # the logger encodes one camera per thread
    frames = [test_image(args.width, args.height, i) for i in range(args.frames)]
    started = time.perf_counter()
    sizes = [len(cv2.imencode(".jpg", f, [cv2.IMWRITE_JPEG_QUALITY, 90])[1]) for f in frames]
    print(f"jpeg q90 (mjpeg codec): {(time.perf_counter() - started) / len(frames) * 1e3:.1f} ms/frame, "
          f"{np.mean(sizes) / 1e3:.0f} kB/frame")
    work = tempfile.mkdtemp(prefix="surgsync_codec_bench_")
    for extension, fourcc in (("avi", "MJPG"), ("mkv", "FFV1")):
        path = os.path.join(work, f"bench.{extension}")
        writer = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*fourcc), 30,
                                 (args.width, args.height))
        started = time.perf_counter()
        for frame in frames:
            writer.write(frame)
        writer.release()
        print(f"cv2 FFMPEG {fourcc} in {extension}: {(time.perf_counter() - started) / len(frames) * 1e3:.1f} "
              f"ms/frame, {os.path.getsize(path) / len(frames) / 1e3:.0f} kB/frame")
        killed_path = os.path.join(work, f"killed.{extension}")
        child = subprocess.Popen([sys.executable, __file__, "--width", str(args.width), "--height",
                                  str(args.height), "--child", killed_path, fourcc],
                                 stdout=subprocess.PIPE, text=True)
        written = 0
        for line in child.stdout:
            written = int(line)
            if written >= args.frames:
                break
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
        print(f"  after kill -9: {count_frames(killed_path)} of {written} written frames readable")


if __name__ == "__main__":
    main()
