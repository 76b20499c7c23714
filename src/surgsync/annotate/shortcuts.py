"""Every keyboard shortcut of the annotation window, in one table.

The window binds its actions from this table and the help overlay (and the table in docs/annotation.md) list it,
so a key cannot be bound without being documented. Keys use Qt's QKeySequence text form.
"""
from __future__ import annotations

from typing import NamedTuple, Tuple


class Shortcut(NamedTuple):
    action: str             # name of the window method that runs it
    keys: Tuple[str, ...]
    description: str
    group: str


SHORTCUTS = (
    Shortcut("play_pause", ("Space",), "play / pause", "playback"),
    Shortcut("speed_half", ("1",), "playback speed 0.5x", "playback"),
    Shortcut("speed_normal", ("2",), "playback speed 1x", "playback"),
    Shortcut("speed_double", ("3",), "playback speed 2x", "playback"),
    Shortcut("step_forward", ("Right",), "next frame", "playback"),
    Shortcut("step_back", ("Left",), "previous frame", "playback"),
    Shortcut("jump_forward", ("Ctrl+Right",), "10 frames forward", "playback"),
    Shortcut("jump_back", ("Ctrl+Left",), "10 frames back", "playback"),
    Shortcut("page_forward", ("PgDown",), "100 frames forward", "playback"),
    Shortcut("page_back", ("PgUp",), "100 frames back", "playback"),
    Shortcut("go_first", ("Home",), "first frame", "playback"),
    Shortcut("go_last", ("End",), "last frame", "playback"),
    Shortcut("go_to_frame", ("G",), "type a frame number to jump to", "playback"),
    Shortcut("extend_forward", ("Shift+Right",), "extend the selection forward", "selection"),
    Shortcut("extend_back", ("Shift+Left",), "extend the selection back", "selection"),
    Shortcut("mark_in", ("I",), "selection starts at the current frame", "selection"),
    Shortcut("mark_out", ("O",), "selection ends at the current frame", "selection"),
    Shortcut("clear_selection", ("Escape",), "clear the selection (labels then apply to the current frame)",
             "selection"),
    Shortcut("toggle_contact_psm1", ("Q",), "toggle PSM1 contact on the selection / frame", "labels"),
    Shortcut("toggle_contact_psm2", ("W",), "toggle PSM2 contact on the selection / frame", "labels"),
    Shortcut("label_phase", ("P",), "set the phase of the selection / frame", "labels"),
    Shortcut("label_step", ("S",), "set the step (ids of the phase there)", "labels"),
    Shortcut("label_gesture_psm1", ("A",), "set the PSM1 gesture (ids of the phase there)", "labels"),
    Shortcut("label_gesture_psm2", ("D",), "set the PSM2 gesture (ids of the phase there)", "labels"),
    Shortcut("add_failure", ("F",), "mark the selection as a failure range", "meta data"),
    Shortcut("add_recovery", ("R",), "mark the selection as a recovery range", "meta data"),
    Shortcut("remove_failure", ("Shift+F",), "remove the failure range at the cursor", "meta data"),
    Shortcut("remove_recovery", ("Shift+R",), "remove the recovery range at the cursor", "meta data"),
    Shortcut("undo", ("Ctrl+Z",), "undo", "editing"),
    Shortcut("redo", ("Ctrl+Shift+Z", "Ctrl+Y"), "redo", "editing"),
    Shortcut("save", ("Ctrl+S",), "save now (also autosaved)", "editing"),
    Shortcut("toggle_views", ("V",), "show / hide the right and side cameras", "view"),
    Shortcut("zoom_in", ("+", "="), "zoom the timelines in around the cursor", "view"),
    Shortcut("zoom_out", ("-",), "zoom the timelines out", "view"),
    Shortcut("toggle_help", ("F1", "H", "?"), "show / hide this help", "view"),
    Shortcut("quit", ("Ctrl+Q",), "save and quit", "view"),
)


def markdown_table() -> str:
    """The shortcuts as a Markdown table (what docs/annotation.md shows)."""
    lines = ["| keys | action |", "| --- | --- |"]
    for shortcut in SHORTCUTS:
        keys = " / ".join(f"`{k}`" for k in shortcut.keys)
        lines.append(f"| {keys} | {shortcut.description} |")
    return "\n".join(lines)
