"""Error types of the post-collection toolbox; each message is one line naming the condition and the fix."""
from ..clip.errors import ClipError


class ProcessError(ClipError):
    """A stage could not run on a clip (bad configuration, unsupported backend...)."""


class ConfigError(ProcessError):
    """The process configuration has an unknown key or an invalid value."""


class StageInputError(ProcessError):
    """A clip lacks what a stage needs (a hand-eye file, the right camera, a finished prerequisite)."""


class BackendUnavailableError(ProcessError):
    """An optional backend (learned depth, RAFT) lacks its library or its local weights file."""
