"""Which streams a bag holds, chosen by the recorders' one stream table.

The table lives in C++ (src/recorder/stream_table.cpp); the ``stream_table`` tool prints it for a
selection as the raw logger's meta/streams.json manifest, so the topics, file names and clip keys
here are the logger's own and no Python copy of the table exists.
"""
from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess
from typing import Dict, List, Optional, Sequence, Tuple

from .errors import BagImportError

REPO = pathlib.Path(__file__).resolve().parents[3]
TOOL = "stream_table"
TOOL_ENV = "SURGSYNC_STREAM_TABLE"
TOOL_TIMEOUT_S = 30


def find_tool() -> str:
    """The stream_table executable: $SURGSYNC_STREAM_TABLE, the catkin workspace, else the
    repository's build folder (tests run from a checkout)."""
    if os.environ.get(TOOL_ENV):
        return os.environ[TOOL_ENV]
    try:
        from catkin.find_in_workspaces import find_in_workspaces
        found = find_in_workspaces(["libexec"], "surgsync", TOOL, first_matching_workspace_only=True)
    except ImportError:
        found = []
    if found:
        return found[0]
    local = REPO / "build" / "ws" / "devel" / "lib" / "surgsync" / TOOL
    if local.is_file():
        return str(local)
    raise BagImportError(f"the {TOOL} executable (the recorders' stream table) was not found: build surgsync "
                         f"first (bash scripts/build.sh) or set {TOOL_ENV}")


@dataclasses.dataclass(frozen=True)
class Selection:
    """The recorders' StreamSelection (docs/recorder_common.md)."""

    arms: Tuple[str, ...]
    camera_ns: str = "/endoscope"
    mono: bool = False
    side_camera: bool = False
    side_ns: str = "/side"
    image_transport: str = "raw"
    side_image_transport: str = "raw"
    contact_arms: Tuple[str, ...] = ()


def stream_table(selection: Selection) -> dict:
    """{"known_arms": [...], "streams": [manifest entries]} for the selection (codec mjpeg)."""
    args = [find_tool(), "--arms", ",".join(selection.arms), "--camera-ns", selection.camera_ns,
            "--side-ns", selection.side_ns, "--image-transport", selection.image_transport,
            "--side-image-transport", selection.side_image_transport,
            "--contact-arms", ",".join(selection.contact_arms), "--codec", "mjpeg"]
    if selection.mono:
        args.append("--mono")
    if selection.side_camera:
        args.append("--side-camera")
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=TOOL_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as err:
        raise BagImportError(f"{args[0]} did not run: {err}") from err
    if done.returncode != 0:
        raise BagImportError(done.stderr.strip() or f"{args[0]} failed (exit {done.returncode})")
    return json.loads(done.stdout)


def known_arms() -> List[str]:
    return list(stream_table(Selection(arms=()))["known_arms"])


@dataclasses.dataclass
class Choice:
    manifest: dict  # meta/streams.json content
    notes: List[str]  # one line each: missing topics, what was assumed


def _camera_topics(entries: Sequence[dict]) -> Dict[str, str]:
    return {entry["id"]: entry["topic"] for entry in entries if entry["kind"] == "image"}


def choose_streams(bag_topics: Dict[str, str], camera_ns: str, side_ns: str, arms: Optional[Sequence[str]] = None,
                   image_transport: Optional[str] = None, side_image_transport: Optional[str] = None,
                   side_camera: Optional[bool] = None, mono: Optional[bool] = None,
                   contact: bool = True) -> Choice:
    """The selection that fits the bag's topics (topic -> type), None meaning "as the bag has it":
    transport of the left camera's topic, side camera and right camera when present, every arm
    with a topic, contact for every recorded PSM (the logger's default). Raises BagImportError
    when the bag has no left camera (the reference clock)."""
    every_arm = tuple(known_arms())
    probes = {transport: stream_table(Selection(arms=every_arm, camera_ns=camera_ns, side_camera=True, side_ns=side_ns,
                                                image_transport=transport, side_image_transport=transport,
                                                contact_arms=tuple(a for a in every_arm if a.startswith("PSM"))))
              for transport in ("raw", "compressed")}
    cameras = {transport: _camera_topics(table["streams"]) for transport, table in probes.items()}

    def present(camera: str, transport: Optional[str]) -> Optional[str]:
        for candidate in ([transport] if transport else ["raw", "compressed"]):
            if cameras[candidate][camera] in bag_topics:
                return candidate
        return None

    transport = present("left", image_transport)
    if transport is None:
        looked = " or ".join(cameras[t]["left"] for t in ([image_transport] if image_transport else cameras))
        images = sorted(t for t, kind in bag_topics.items() if kind.startswith("sensor_msgs/") and "Image" in kind)
        raise BagImportError(f"no left camera in the bag(s) (looked for {looked}; image topics there: "
                             f"{', '.join(images) or 'none'}): it is the reference clock, nothing can be "
                             "matched without it; set --camera-ns to the rig's namespace")
    notes: List[str] = []
    side_transport = present("side", side_image_transport)
    if side_camera is None:
        side_camera = side_transport is not None
    elif side_camera and side_transport is None:
        side_transport = side_image_transport or transport
    if mono is None:
        mono = cameras[transport]["right"] not in bag_topics
        if mono:
            notes.append(f"no right camera ({cameras[transport]['right']}) in the bag(s): converted as mono")
    if arms is None:
        arm_topics = {entry["arm"]: [] for entry in probes["raw"]["streams"] if entry["arm"]}
        for entry in probes["raw"]["streams"]:
            if entry["arm"] and entry["kind"] != "contact":
                arm_topics[entry["arm"]].append(entry["topic"])
        arms = [arm for arm in every_arm if any(topic in bag_topics for topic in arm_topics.get(arm, []))]
        if not arms:
            notes.append("no arm topic of the stream table in the bag(s): the raw log has cameras only")
    selection = Selection(arms=tuple(arms), camera_ns=camera_ns, mono=mono, side_camera=side_camera,
                          side_ns=side_ns, image_transport=transport,
                          side_image_transport=side_transport or transport,
                          contact_arms=tuple(a for a in arms if a.startswith("PSM")) if contact else ())
    table = stream_table(selection)
    manifest = {"format_version": table["format_version"], "streams": table["streams"]}
    for entry in manifest["streams"]:
        if entry["topic"] not in bag_topics:
            what = "required" if entry["required"] else "optional"
            notes.append(f"topic {entry['topic']} ({what} stream {entry['id']}) is not in the bag(s): "
                         "the raw log has no data for it")
        if entry["kind"] == "image" and entry["info_topic"] not in bag_topics:
            notes.append(f"no {entry['info_topic']} in the bag(s): no calibration for camera {entry['id']} "
                         "(give --calibration-dir)")
    return Choice(manifest=manifest, notes=notes)


def recorded_topics(manifest: dict) -> List[str]:
    """Every topic the manifest reads: stream topics and the cameras' camera_info."""
    topics = [entry["topic"] for entry in manifest["streams"]]
    topics += [entry["info_topic"] for entry in manifest["streams"] if entry["kind"] == "image"]
    return topics
