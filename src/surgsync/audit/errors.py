"""Error type of the sync audit; each message is one line naming the condition and the fix."""
from ..clip.errors import ClipError


class SyncAuditError(ClipError):
    """A clip cannot be audited or re-timed (not a clip, no calibration or hand-eye file, ...)."""
