"""Sync audit: the residual lag between a clip's images and its kinematics, from ordinary tool motion.

``rosrun surgsync sync_audit.py <clip>`` (``surgsync.audit.cli``). No hardware, no time code: the
tool as the kinematics place it in each image is compared with the tool as the image shows it.

Definition. For a camera, lag L = image header stamp - true capture time, measured in the clock of
the kinematic stamps (if those were themselves late by d, the audit reports L - d). Positive: the
images are stamped later than they were captured, i.e. the capture chain's latency was not removed.

Method, per camera (modules in brackets):

1. Kinematics [tool_path]. Per frame and PSM the tool tip in the left camera frame is computed by the
   reproject stage's own code (``surgsync.process.reproject``: hand-eye file, ``pose_topic``,
   ``tip_offset_m``, ECM motion, then the camera model with its distortion), configured from
   config/process.yaml (``--config`` overrides). The tip moves linearly between the frames' kinematic
   samples (at their own stamps), so its pixel q(t) is known at any time t, not only at frames.
2. Coarse search [track.consistency_cost]. For each candidate lag L (every 10 ms over
   -max..+max, default 1000 ms) the patches centred on q(s_i - L) (s_i: stamp of frame i) are
   stacked. At the right lag the tool sits at the same place in every patch and the stack's mean
   patch explains most of its variance; at a wrong lag the tool wanders and the mean is a blur.
   The cost is the unexplained fraction; it ignores a constant hand-eye offset.
3. Template and tracking [track]. The per-pixel median of the colour stack at the coarse lag is the
   tool's appearance; it is found in every frame by normalized cross-correlation (grey) near
   q(s_i - L) and aligned to sub-pixel by Lucas-Kanade on all colour channels under a similarity
   warp (shift, rotation, scale, so that a shaft pivoting about the tip or a change of depth does
   not read as a shift).
4. Fit [estimate]. L minimizes sum_i |m_i - q(s_i - L) - A_i theta|^2 over the tracked positions m_i,
   theta fitted per PSM at every L: an image offset (the template's anchor) plus a constant 3-D
   translation of the hand-eye registration through the tip's pixel Jacobian (A_i = [I | J_i];
   ``registration="offset"``: A_i = I). On a 0.5 ms grid around the coarse lag, refined by a
   parabola; the template is re-stacked at the fitted lag and the fit repeated; frames with
   residuals beyond 4 robust standard deviations are dropped.
5. Confidence [estimate]. 95 % interval from a moving-block bootstrap over frames (1 s blocks, so
   that errors correlated over neighbouring frames are resampled together); the same draws serve
   every camera, so side - left and right - left get paired intervals.

Not identifiable (no number, and the reason): fewer than ``min_frames`` (frame, tool) pairs in view
or tracked; the projected tool's image velocity varies by less than ``min_motion_px_s`` RMS (a tool
at rest, or moving at constant velocity, cannot tell a lag from a hand-eye offset: the lag shows only
where the tool changes speed or direction); a flat or twice-matching coarse cost (repetitive
motion); a best lag at the edge of the search range; a 95 % interval wider than ``max_ci_ms``.

Assumptions: the lag is constant over the clip (a drifting clock gives its average); the hand-eye
registration is off by at most a few millimetres (a constant translation is modelled; larger errors
widen the interval, and the tool must stay inside the patch); the tool tip region
keeps its appearance up to rotation and scale and is not hidden for most of the clip; the
endoscope's own motion is described by the ECM kinematics when it moves (``ecm_motion: relative``)
or it stays still; two tools whose projections come closer than a patch are left out in those
frames. ``--correct`` (``retime``) writes a re-timed copy; it never edits the clip.
"""
from .errors import SyncAuditError
from .estimate import AuditSettings, CameraLag
from .retime import write_retimed
from .run import AuditResult, audit_clip

__all__ = ["AuditResult", "AuditSettings", "CameraLag", "SyncAuditError", "audit_clip", "write_retimed"]
