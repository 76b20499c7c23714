"""docs/contact_and_cameras.md (its contact section) documents every parameter of the contact bridge
and camera node with the default that config/*.yaml really has, and every launch arg of the camera
launch files."""
import pathlib
import re
import xml.etree.ElementTree as ET

import pytest
import yaml

from surgsync import params

REPO = pathlib.Path(__file__).resolve().parents[2]
DOC = (REPO / "docs" / "contact_and_cameras.md").read_text()
SECTION = DOC[DOC.index("<!-- section:contact -->"):DOC.index("<!-- /section:contact -->")]


def table_rows(section):
    """First cell -> second cell of every markdown table row (cells with `code` unwrapped)."""
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.lstrip().startswith("|") and len(cells) >= 2:
            rows[cells[0]] = cells[1]
    return rows


@pytest.mark.parametrize("config", ["contact_bridge.yaml", "gst_camera.yaml"])
def test_every_parameter_with_its_default(config):
    rows = table_rows(SECTION)
    for name, default in params.load_defaults(REPO / "config" / config).items():
        cell = rows.get(f"`{name}`")
        assert cell is not None, f"docs/contact_and_cameras.md lacks parameter {name} of {config}"
        assert yaml.safe_load(cell.strip("`")) == default, f"{name}: docs/contact_and_cameras.md says {cell}, {config} has {default!r}"


def test_every_camera_launch_arg_is_documented():
    documented = set(re.findall(r"`([a-z_]+)`", SECTION))
    for launch in ("endoscope.launch", "side_usb.launch"):
        root = ET.parse(REPO / "launch/camera" / launch).getroot()
        missing = [a.get("name") for a in root.iter("arg") if a.get("name") not in documented]
        assert not missing, f"{launch}: args {missing} not in docs/contact_and_cameras.md"
