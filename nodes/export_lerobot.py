#!/usr/bin/env python3
"""rosrun surgsync export_lerobot.py <clip or data_root>... --out DIR [--overwrite] [--video-codec ...]

Clips as a LeRobot dataset v3.0, one episode per clip (docs/lerobot_export.md). Logic:
surgsync.export.lerobot. pyarrow comes from PyPI into the project venv (make deps): where the
python running this lacks it, the script runs itself again with the venv's python.
"""
import os
import pathlib
import sys


def _venv_python():
    """The project venv's python: $SURGSYNC_VENV, else build/venv of the package this file is in."""
    venv = os.environ.get("SURGSYNC_VENV") or pathlib.Path(__file__).resolve().parents[1] / "build" / "venv"
    return pathlib.Path(venv) / "bin" / "python3"


try:
    import pyarrow  # noqa: F401
except ImportError:
    python = _venv_python()
    if python.is_file() and not os.environ.get("SURGSYNC_EXPORT_REEXEC"):
        os.environ["SURGSYNC_EXPORT_REEXEC"] = "1"  # once: a venv without pyarrow must not loop
        os.execv(str(python), [str(python), str(pathlib.Path(__file__).resolve())] + sys.argv[1:])
    sys.exit(f"export_lerobot: error: pyarrow is not installed (looked in {python}): run `make deps` "
             "in the surgsync source folder (scripts/install_venv.sh makes that venv)")

from surgsync.export.lerobot import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
