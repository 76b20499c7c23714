"""gscam's parameters, validated, and the full pipeline description they give.

Like gscam, the pipeline comes from the ``gscam_config`` parameter or, when that is not set, the
``GSCAM_CONFIG`` environment variable; surgsync appends the appsink whose caps select the
output encoding, so a description that works with gscam works here unchanged.
"""
from __future__ import annotations

import dataclasses
from typing import Mapping, Optional

SINK_NAME = "surgsync_sink"

#: image_encoding -> appsink caps and bytes per pixel (None: compressed). gscam accepts rgb8, mono8
#: and jpeg; bgr8 is surgsync's addition (the recorders' convention, no conversion downstream).
ENCODINGS = {
    "rgb8": ("video/x-raw,format=RGB", 3),
    "bgr8": ("video/x-raw,format=BGR", 3),
    "mono8": ("video/x-raw,format=GRAY8", 1),
    "jpeg": ("image/jpeg", None),
}


class CameraConfigError(ValueError):
    """A camera parameter that cannot work; the message says which and how to fix it."""


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    gscam_config: str
    config_source: str            # "param" or "env": where the pipeline came from (logged)
    camera_name: str
    camera_info_url: str
    frame_id: str
    sync_sink: bool
    use_gst_timestamps: bool
    image_encoding: str
    preroll: bool
    reopen_on_eof: bool
    no_frame_warn_s: float
    start_timeout_s: float
    max_queued_frames: int

    @classmethod
    def from_params(cls, params: Mapping, env: Mapping[str, str]) -> "CameraConfig":
        config: Optional[str] = params.get("gscam_config") or None
        source = "param"
        if config is None:
            config, source = env.get("GSCAM_CONFIG") or None, "env"
        if config is None:
            raise CameraConfigError("no pipeline: set ~gscam_config or the GSCAM_CONFIG environment "
                                    "variable, e.g. 'v4l2src device=/dev/video0 ! videoconvert'")
        config = config.strip().rstrip("!").strip()
        if "appsink" in config:
            raise CameraConfigError("~gscam_config must not contain an appsink: the node adds its own")
        encoding = str(params["image_encoding"])
        if encoding not in ENCODINGS:
            raise CameraConfigError(f"~image_encoding {encoding!r} is not one of {', '.join(ENCODINGS)}")
        for name in ("no_frame_warn_s", "start_timeout_s"):
            if float(params[name]) <= 0:
                raise CameraConfigError(f"~{name} must be positive, got {params[name]}")
        if int(params["max_queued_frames"]) < 1:
            raise CameraConfigError(f"~max_queued_frames must be at least 1, got {params['max_queued_frames']}")
        return cls(gscam_config=config, config_source=source, camera_name=str(params["camera_name"]),
                   camera_info_url=str(params["camera_info_url"]), frame_id=str(params["frame_id"]),
                   sync_sink=bool(params["sync_sink"]), use_gst_timestamps=bool(params["use_gst_timestamps"]),
                   image_encoding=encoding, preroll=bool(params["preroll"]),
                   reopen_on_eof=bool(params["reopen_on_eof"]),
                   no_frame_warn_s=float(params["no_frame_warn_s"]),
                   start_timeout_s=float(params["start_timeout_s"]),
                   max_queued_frames=int(params["max_queued_frames"]))

    @property
    def bytes_per_pixel(self) -> Optional[int]:
        return ENCODINGS[self.image_encoding][1]

    def pipeline_description(self) -> str:
        """The user's pipeline followed by the appsink. ``drop``: when the node falls behind, the
        oldest frames go rather than memory filling up (the node counts the gaps in sequence)."""
        caps = ENCODINGS[self.image_encoding][0]
        sync = "true" if self.sync_sink else "false"
        return (f"{self.gscam_config} ! appsink name={SINK_NAME} caps=\"{caps}\" sync={sync} "
                f"max-buffers={self.max_queued_frames} drop=true emit-signals=false")
