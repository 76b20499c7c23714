"""Errors of the benchmark harness; messages say what is wrong and how to fix it."""


class BenchError(Exception):
    """A benchmark run could not be done (a process failed to start, an output is missing)."""


class BenchConfigError(BenchError):
    """The scenario file or a command-line choice is invalid."""
