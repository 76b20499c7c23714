"""Error types of the raw clip package: each message states the condition and, where one exists, the fix."""


class ClipError(Exception):
    """Base class: a clip could not be read or written as the raw clip format requires."""


class ClipFormatError(ClipError):
    """A value or file does not follow the raw clip format (bad key, NaN, stamp out of range...)."""


class ClipExistsError(ClipError):
    """A clip folder already exists; surgsync never overwrites a recording."""
