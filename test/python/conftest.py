"""pytest configuration: the Python library is importable from the source tree without a build."""
import os
import pathlib
import sys

import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED_DIR = REPO_ROOT.parent / "shared"
sys.path.insert(0, str(REPO_ROOT / "src"))
# Set (to anything) where the catkin workspace is deliberately not built (a Python-only checkout):
# the tests that run its binaries then skip, saying so, instead of failing.
NO_WORKSPACE_ENV = "SURGSYNC_NO_WORKSPACE"


def workspace_dir() -> pathlib.Path:
    """The workspace under test: $SURGSYNC_WS (set by make test), else the default build/ws."""
    return pathlib.Path(os.environ.get("SURGSYNC_WS") or REPO_ROOT / "build" / "ws")


def workspace_binary(name: str) -> pathlib.Path:
    """devel/lib/surgsync/<name> of the workspace under test. A missing binary fails the test (a
    cross-language test that skips would pass unseen whenever the build is broken), unless
    $SURGSYNC_NO_WORKSPACE says there is no workspace here."""
    binary = workspace_dir() / "devel" / "lib" / "surgsync" / name
    if binary.is_file():
        return binary
    message = f"{binary} is not built: run `make build` (make test builds it first)"
    if os.environ.get(NO_WORKSPACE_ENV):
        pytest.skip(f"{message}; skipped because {NO_WORKSPACE_ENV} is set")
    pytest.fail(f"{message}, or set {NO_WORKSPACE_ENV}=1 where the workspace is not built on purpose")
