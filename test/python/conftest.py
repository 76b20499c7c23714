"""pytest configuration: the Python library is importable from the source tree without a build."""
import pathlib
import sys

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED_DIR = REPO_ROOT.parent / "shared"
sys.path.insert(0, str(REPO_ROOT / "src"))
