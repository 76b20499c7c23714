"""Seconds per 1080p frame pair of the flow stage's RAFT backend on CPU (docs/toolbox.md quotes it).

    flock /tmp/surgsync_heavy.lock env PYTHONPATH=src python3 bench/raft_cpu_1080p.py [--models small,large]

Random-initialization weights (the time does not depend on the weight values), saved to a temporary
file and loaded through surgsync.process.learned.RaftBackend exactly as the stage does; one warm-up
call at 128 x 128, then one timed call per model on a textured 1920 x 1080 pair. Prints one line per
model: model, iterations, torch threads, seconds, peak resident memory of the process (MiB).
"""
import argparse
import resource
import sys
import tempfile
import time

import numpy as np


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--models", default="small,large")
    parser.add_argument("--iterations", type=int, default=12, help="flow updates (config default 12)")
    parser.add_argument("--size", default="1920x1080", help="WIDTHxHEIGHT")
    args = parser.parse_args(argv)
    import torch
    from torchvision.models import optical_flow
    from surgsync.process.learned import RaftBackend
    width, height = (int(v) for v in args.size.split("x"))
    rng = np.random.default_rng(0)
    scene = rng.integers(0, 256, (height + 8, width + 8, 3), dtype=np.uint8)
    first, second = scene[:height, :width], scene[4:height + 4, 3:width + 3]
    for model in args.models.split(","):
        with tempfile.NamedTemporaryFile(suffix=".pth") as weights:
            torch.manual_seed(0)
            torch.save(getattr(optical_flow, f"raft_{model}")(weights=None, progress=False).state_dict(), weights.name)
            backend = RaftBackend({"model": model, "weights": weights.name, "iterations": args.iterations,
                                   "device": "cpu"})
        backend(first[:128, :128], second[:128, :128])  # warm-up: first-call allocations
        start = time.perf_counter()
        result = backend(first, second)
        seconds = time.perf_counter() - start
        peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"raft_{model} {width}x{height} iterations={args.iterations} torch_threads={torch.get_num_threads()} "
              f"seconds={seconds:.1f} peak_rss_mib={peak_mib:.0f} finite={bool(np.isfinite(result).all())}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
