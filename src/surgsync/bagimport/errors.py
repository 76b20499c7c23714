"""The one error of the bag import: a one-line message, printed without a traceback."""


class BagImportError(Exception):
    """A bag cannot be converted as asked (no bag, no left camera, stream table not built...)."""
